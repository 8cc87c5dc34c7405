/* pg_token: transcript word -> vocabulary lookup token (SPEC §4).
 *
 * Exactly the reference's Vocab.tokenize on Python strings (code points):
 * drop one trailing character of `: ? ; , ! .`; then, if the token is still
 * longer than 2 characters and its second-to-last character is an
 * apostrophe, drop the last two ("it's" -> "it", and so "don't" -> "don", a reference quirk kept); then
 * lower-case with Python 3.11's str.lower (Unicode 14 simple lowercase
 * mappings, U+0130 -> "i" U+0307, and final sigma — the last approximated
 * for Greek text by a "previous/next character is a letter" test).
 * A word pandas reads as missing has the token "nan". */
#ifndef PG_TOKEN_H
#define PG_TOKEN_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"

/* Returns a malloc'ed NUL-terminated token of `word` (len bytes, UTF-8; an
 * invalid byte is kept as it is). NULL with a message when out of memory. */
char *pg_token_new(const char *word, size_t len, pg_err *err);

/* Python's str.lower() of one code point when it maps to one code point
 * (everything but U+0130); cp itself when it has no lowercase mapping. */
uint32_t pg_token_lower_cp(uint32_t cp);

#endif
