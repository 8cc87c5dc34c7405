/* pg_beat_store: the audio stage's rows of a clip (schemas: tempo, beat,
 * silence), replaced as a whole inside pg-audio's write transaction. */
#ifndef PG_BEAT_STORE_H
#define PG_BEAT_STORE_H

#include "audio/pg_beat.h"
#include "audio/pg_silence.h"
#include "store/pg_store.h"

/* Replaces the clip's tempo row, beat rows and silence rows. Beats are
 * onset-envelope frames of `hop` samples, tracked as if at assumed_rate;
 * their times are at the file's true sample_rate. */
int pg_beat_store_put(pg_store *s, int64_t clip, const pg_beat_result *beats, int hop,
                      double assumed_rate, int sample_rate, const pg_silence *silence,
                      pg_err *err);

#endif
