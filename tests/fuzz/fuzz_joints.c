/* fuzz_joints: joints files (pg_motion_jointsets_parse, `pg-motion -j`) on
 * arbitrary bytes. */
#include "fuzz_target.h"
#include "motion/pg_motion.h"

#include <string.h>

FUZZ_TARGET(joints)
{
    pg_jointsets js;
    pg_err e = {0};
    if (pg_motion_jointsets_parse(&js, (const char *)data, size, "fuzz.joints", &e) != 0) {
        FUZZ_ASSERT(e.msg[0] != '\0');
        return 0;
    }
    const pg_jointset *sets[3] = {&js.positions, &js.rotations, &js.vq};
    for (int k = 0; k < 3; k++)
        for (size_t i = 0; i < sets[k]->n; i++)
            FUZZ_ASSERT(sets[k]->names[i] && sets[k]->names[i][0]);
    pg_motion_jointsets_free(&js);
    return 0;
}
