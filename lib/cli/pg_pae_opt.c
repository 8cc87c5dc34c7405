/* pg_pae_opt: see pg_pae_opt.h. */
#include "cli/pg_pae_opt.h"

#include <string.h>

int pg_pae_opt_weights(const char *arg, const char **weights)
{
    if (strcmp(arg, "final") && strcmp(arg, "best"))
        return -1;
    *weights = arg;
    return 0;
}
