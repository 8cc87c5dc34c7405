/* pg_clipname: see pg_clipname.h. */
#include "dataset/pg_clipname.h"

#include <stdio.h>
#include <string.h>

int pg_clipname_from_path(pg_clipname *c, const char *path)
{
    memset(c, 0, sizeof *c);
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    const char *dot = strrchr(base, '.');
    size_t n = dot && dot != base ? (size_t)(dot - base) : strlen(base);
    if (n >= sizeof c->name)
        n = sizeof c->name - 1;
    memcpy(c->name, base, n);
    c->name[n] = '\0';

    static const char *const roles[] = {"main-agent", "interloctr"};
    static const char *const splits[] = {"trn", "val", "tst"};
    for (size_t r = 0; r < 2; r++) {
        size_t rl = strlen(roles[r]);
        if (n <= rl + 1 || c->name[n - rl - 1] != '_' || strcmp(c->name + n - rl, roles[r]) != 0)
            continue;
        for (size_t s = 0; s < 3; s++) {
            if (strncmp(c->name, splits[s], 3) != 0 || c->name[3] != '_')
                continue;
            size_t sl = n - rl - 1;
            if (sl >= sizeof c->session)
                return 0;
            memcpy(c->session, c->name, sl);
            c->session[sl] = '\0';
            snprintf(c->split, sizeof c->split, "%s", splits[s]);
            snprintf(c->role, sizeof c->role, "%s", roles[r]);
            return 1;
        }
    }
    return 0;
}
