# pg-text: vocabulary import once, words/phrases/glove per clip, skip-if-unchanged, errors.
. tests/cli/_lib.sh
S=$T/s.db
V=tests/data/parity-inputs/glove50.txt
P=tests/data/parity-inputs/parity_clip.tsv
q() { sqlite3 "$S" "$1"; }

expect_ok "help" "$BIN/pg-text" --help
grep -q "Usage: pg-text" "$T/out" && ok || bad "help text"
expect_fail "no store" "expected --store STORE and --vectors FILE" "$BIN/pg-text" --vectors "$V" "$P"
expect_fail "no files" "expected at least one TSV file or --import-only" "$BIN/pg-text" --store "$S" --vectors "$V"
expect_fail "import-only with files" "--import-only takes no TSV files" "$BIN/pg-text" --store "$S" --vectors "$V" --import-only "$P"
expect_fail "bad dim" "--dim: expected a whole number" "$BIN/pg-text" --store "$S" --vectors "$V" --dim 2.5 "$P"
expect_fail "bad fps" "--fps: expected a frame rate" "$BIN/pg-text" --store "$S" --vectors "$V" --fps 0 "$P"
expect_fail "clip with two files" "exactly one FILE, got 2" "$BIN/pg-text" --store "$S" --vectors "$V" --clip x "$P" "$P"
expect_fail "missing vectors" "cannot open" "$BIN/pg-text" --store "$S" --vectors "$T/none.txt" --import-only

# import once; a second import does not read the file again
expect_ok "import" "$BIN/pg-text" --store "$S" --vectors "$V" --import-only
grep -q "imported .*50 words x 50" "$T/err" && ok || bad "import message: $(cat "$T/err")"
expect_ok "import again" "$BIN/pg-text" --store "$S" --vectors "$V" --import-only
grep -q "already in the store" "$T/err" && ok || bad "second import: $(cat "$T/err")"
expect_eq "one vocabulary" "$(q "SELECT count(*) || ' ' || sum(words) FROM vocabulary")" "1 50"
expect_fail "dimension mismatch" "vectors have dimension 50, expected 300" "$BIN/pg-text" --store "$S" --vectors "$V" --dim 300 --import-only

# the parity clip
expect_ok "extract" "$BIN/pg-text" --store "$S" --vectors "$V" "$P"
expect_eq "glove feature" "$(q "SELECT rows || 'x' || cols || ' ' || stage FROM feature WHERE name='glove'")" "597x50 text"
expect_eq "labels" "$(q "SELECT json_extract(labels, '\$[0]') || json_extract(labels, '\$[49]') FROM feature WHERE name='glove'")" "e0e49"
expect_eq "words" "$(q "SELECT count(*) || ' ' || sum(known) FROM word")" "34 15"
expect_eq "a word row" "$(q "SELECT word || '|' || token || '|' || vocab_idx || '|' || start_frame || '|' || end_frame FROM word WHERE row = 19")" "um.|um|1|137|152"
expect_eq "phrases" "$(q "SELECT group_concat(start_s || '-' || end_s, ' ') FROM (SELECT * FROM phrase ORDER BY idx)")" \
  "0.0-1.45 2.4-7.86 9.305-10.005 10.519-11.019 16.04-16.36 18.84-19.89"
expect_eq "source" "$(q "SELECT kind FROM clip_source")" "tsv"
# stored float32 values equal the reference's float64 rounded to float32
expect_ok "import reference" "$BIN/pg-store" import "$S" refclip glove tests/data/parity-ref/glove.npy
expect_eq "glove equals (float)glove.npy" "$(q "SELECT count(DISTINCT data_hash) FROM feature WHERE name='glove'")" "1"

# unchanged: skipped; --force recomputes; a new vocabulary recomputes
expect_ok "again" "$BIN/pg-text" --store "$S" --vectors "$V" "$P"
grep -q "up to date, skipped" "$T/err" && ok || bad "skip: $(cat "$T/err")"
expect_ok "force" "$BIN/pg-text" --store "$S" --vectors "$V" --force "$P"
grep -q "34 words (15 known), 6 phrases, 597 frames" "$T/err" && ok || bad "force: $(cat "$T/err")"
printf '2 3\nthe 1 2 3\nit 4 5 6\n' > "$T/w2v.txt"
expect_ok "word2vec header" "$BIN/pg-text" --store "$S" --vectors "$T/w2v.txt" "$P"
expect_eq "recomputed with 3 dims" "$(q "SELECT cols FROM feature f JOIN clip c ON c.id = f.clip_id WHERE c.name='parity_clip' AND f.name='glove'")" "3"
expect_eq "known with the small vocabulary" "$(q "SELECT sum(known) FROM word")" "5"

# several files, one bad: the others go on, exit 1, the failure recorded
printf '0\t0.5\tYeah,\n0.5\t1\tdon'"'"'t\n1.5\t2\tNA\n' > "$T/good.tsv"
printf '0\t1\tok\n1\tx\tbad\n' > "$T/bad.tsv"
: > "$T/empty.tsv"
expect_fail "one bad file" "bad.tsv:2: expected the end time in seconds" \
  "$BIN/pg-text" --store "$S" --vectors "$V" --record-failure "$T/bad.tsv" "$T/good.tsv" "$T/empty.tsv"
expect_eq "good stored" "$(q "SELECT group_concat(token || ':' || missing, ' ') FROM (SELECT w.* FROM word w JOIN clip c ON c.id = w.clip_id WHERE c.name='good' ORDER BY row)")" "yeah:0 don:0 nan:1"
expect_eq "empty transcript: 0 frames" "$(q "SELECT rows FROM feature f JOIN clip c ON c.id = f.clip_id WHERE c.name='empty'")" "0"
expect_eq "failure recorded" "$(q "SELECT status FROM stage_run r JOIN clip c ON c.id = r.clip_id WHERE c.name='bad'")" "failed"
expect_eq "no rows for the bad clip" "$(q "SELECT count(*) FROM word w JOIN clip c ON c.id = w.clip_id WHERE c.name='bad'")" "0"
printf 'a 1 2\nb 1\n' > "$T/badvec.txt"
expect_fail "bad vector line" "badvec.txt:2: 1 values for 'b', expected 2" "$BIN/pg-text" --store "$S" --vectors "$T/badvec.txt" "$P"
finish text
