/* pg_pae_opt: command-line values shared by the programs that run a
 * trained periodic autoencoder (pg-phases, pg-plot). */
#ifndef PG_PAE_OPT_H
#define PG_PAE_OPT_H

/* The usage message of a bad --weights (after "--"). */
#define PG_PAE_OPT_WEIGHTS_BAD "weights: expected final or best"

/* --weights: "final" (the last checkpoint) or "best" (the lowest validation
 * loss). 0 and *weights = arg, or -1 leaving it untouched. */
int pg_pae_opt_weights(const char *arg, const char **weights);

#endif
