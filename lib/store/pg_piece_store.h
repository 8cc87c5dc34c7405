/* pg_piece_store: the piece and block rows (schemas: piece, block) that
 * pg-blocks writes. A clip's pieces cut its own audio; its blocks are
 * stored against each motion clip they cut (the clip itself, its partner),
 * with the clip as their source, so a clip's rerun replaces both through
 * the source. Call inside the stage's write transaction. */
#ifndef PG_PIECE_STORE_H
#define PG_PIECE_STORE_H

#include "segment/pg_segment.h"
#include "store/pg_store.h"

/* Deletes the pieces of `clip` and every block whose source it is. */
int pg_piece_store_delete(pg_store *s, int64_t clip, pg_err *err);
/* Inserts g's pieces of `clip` as kind ("train", "infer"), numbered from 0;
 * a piece's audio clip is self_audio or other_audio by its speaker. */
int pg_piece_store_put_pieces(pg_store *s, int64_t clip, const char *kind, const pg_segments *g,
                              int64_t self_audio, int64_t other_audio, pg_err *err);
/* Inserts g's blocks, cutting motion_clip, as kind, with source clip `source`. */
int pg_piece_store_put_blocks(pg_store *s, int64_t motion_clip, const char *kind, int64_t source,
                              const pg_segments *g, pg_err *err);

#endif
