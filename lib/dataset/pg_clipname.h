/* pg_clipname: clip identity from a file path in the GENEA 2023 layout.
 *
 * "<root>/trn/main-agent/bvh/trn_2023_v0_002_main-agent.bvh" names clip
 * "trn_2023_v0_002_main-agent" of session "trn_2023_v0_002", split "trn",
 * role "main-agent". Files named otherwise become a clip named after their
 * stem with no session, split or role (the caller may set them). */
#ifndef PG_CLIPNAME_H
#define PG_CLIPNAME_H

typedef struct pg_clipname {
    char name[256];
    char session[128]; /* "" when the name is not GENEA-shaped */
    char split[16];
    char role[32];
} pg_clipname;

/* Returns 1 when the stem follows the GENEA naming, 0 otherwise. */
int pg_clipname_from_path(pg_clipname *c, const char *path);

#endif
