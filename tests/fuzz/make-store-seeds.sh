#!/bin/sh
# Rebuilds the seeds of the store fuzz target (tests/fuzz/corpus/store/) from
# the committed test inputs, deterministically: the same executables give the
# same bytes. Run from the repository root after `make`:
#
#   sh tests/fuzz/make-store-seeds.sh [BIN] [OUTDIR]   (build/bin, tests/fuzz/corpus/store)
#
# The store (page size 512, the smallest, so the seeds stay small): the tiny
# BVH through pg-motion with every joint, a 200-sample WAV through pg-audio,
# a 3-word transcript and a vocabulary through pg-text. The vocabulary is the
# first 5 GloVe 50d lines plus 2-value words (two vocabularies: 50 values fill
# a vocab_vector row with 2 vectors, so 5 words take 3 rows, the last one
# short; the 2-value one has 60 words, 55 to a row, so 2 rows; fuzz_store looks
# up 'the', 'a' and 'zzz' in each). Timestamps,
# paths and file times are replaced by constants, then the store is vacuumed
# into each seed:
#   seed_delete.store   rollback journal
#   seed_wal.store      WAL mode (header bytes 18-19 = 2), checkpointed
#   newer_schema.store  user_version 99 (a newer phasegest)
#   truncated.store     the first 8 KB of seed_delete.store
#   header_only.store   the 16-byte SQLite header string
#   text.store          a text file
set -eu
BIN=${1:-build/bin}
OUT=${2:-tests/fuzz/corpus/store}
case $BIN in /*) ;; *) BIN=$PWD/$BIN ;; esac
case $OUT in /*) ;; *) OUT=$PWD/$OUT ;; esac
ROOT=$PWD
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
mkdir -p "$OUT"
cp "$ROOT/tests/fuzz/corpus/bvh/tiny.bvh" "$W/tiny.bvh"
cp "$ROOT/tests/fuzz/corpus/audio/pcm16_mono.wav" "$W/pcm16_mono.wav"
printf '0.1\t0.4\tthe\n0.5\t0.9\tof\n1.2\t1.5\tzzz\n' > "$W/tiny.tsv"
head -n 5 "$ROOT/tests/data/samples/wordvec/glove.6B.50d.first50.txt" > "$W/v50.txt"
# 60 words of 2 values; 'the' and 'a' (which fuzz_store looks up) in the first
# and the second vocab_vector row
awk 'BEGIN { for (i = 0; i < 60; i++) printf "%s %g %g\n", i == 0 ? "the" : i == 56 ? "a" : "w" i, i / 8, -i / 16 }' > "$W/v2.txt"
printf '[positions]\n*\n[rotations]\n*\n[vq]\n*\n' > "$W/all.joints"
cd "$W"
export PG_QUIET=1
# an empty database of page size 512 (pg_store migrates it to the current schema)
sqlite3 s.db "PRAGMA page_size = 512; CREATE TABLE t (x); DROP TABLE t;"
"$BIN/pg-motion" --store s.db --joints-file all.joints tiny.bvh 2>/dev/null
"$BIN/pg-audio" --store s.db pcm16_mono.wav 2>/dev/null
"$BIN/pg-text" --store s.db --vectors v2.txt --import-only 2>/dev/null
"$BIN/pg-text" --store s.db --vectors v50.txt tiny.tsv 2>/dev/null
# constants for what differs between runs: every *_at column, file times
sql=$(sqlite3 s.db "SELECT 'UPDATE \"' || m.name || '\" SET \"' || c.name || '\" = ''2000-01-01T00:00:00.000Z'';'
  FROM sqlite_master m, pragma_table_info(m.name) c WHERE m.type = 'table' AND c.name LIKE '%\_at' ESCAPE '\'")
sqlite3 s.db "$sql UPDATE vocabulary SET mtime_ns = 0;"
rm -f "$OUT/seed_delete.store" "$OUT/seed_wal.store" "$OUT/newer_schema.store"
sqlite3 s.db "VACUUM INTO '$W/seed_delete.db'"
cp seed_delete.db newer.db
sqlite3 newer.db "PRAGMA user_version = 99"
cp seed_delete.db wal.db
sqlite3 wal.db "PRAGMA journal_mode = WAL" >/dev/null
test ! -e wal.db-wal
cp seed_delete.db "$OUT/seed_delete.store"
cp wal.db "$OUT/seed_wal.store"
cp newer.db "$OUT/newer_schema.store"
head -c 8192 seed_delete.db > "$OUT/truncated.store"
printf 'SQLite format 3\000' > "$OUT/header_only.store"
printf 'not a database\n' > "$OUT/text.store"
ls -l "$OUT" | awk 'NR > 1 { printf "%s %s\n", $5, $NF }' >&2
