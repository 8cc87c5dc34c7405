# pg-store: init, import/export round trip through .npy and CSV, errors.
. tests/cli/_lib.sh
S=$T/s.db
expect_ok "help" "$BIN/pg-store" --help
grep -q "Usage: pg-store" "$T/out" && ok || bad "help text"
expect_fail "no args" "expected COMMAND STORE" "$BIN/pg-store"
expect_fail "unknown command" "unknown command 'frobnicate'" "$BIN/pg-store" frobnicate "$S"
expect_ok "init" "$BIN/pg-store" init "$S"
expect_eq "schema version" "$(sqlite3 "$S" 'PRAGMA user_version')" "$(ls schemas/[0-9]*.sql | wc -l | tr -d ' ')"
expect_ok "import" "$BIN/pg-store" import "$S" clipA positions tests/data/parity-ref/positions.npy
expect_eq "rows x cols" "$(sqlite3 "$S" "SELECT rows || 'x' || cols FROM feature WHERE name='positions'")" "600x78"
expect_ok "export npy" "$BIN/pg-store" export "$S" clipA positions -o "$T/p.npy"
expect_ok "re-import" "$BIN/pg-store" import "$S" clipB positions "$T/p.npy"
expect_eq "same data after npy round trip" \
  "$(sqlite3 "$S" "SELECT count(DISTINCT data_hash) FROM feature WHERE name='positions'")" "1"
expect_ok "export csv" "$BIN/pg-store" export "$S" clipA positions --csv -o "$T/p.csv"
expect_eq "csv lines" "$(wc -l < "$T/p.csv" | tr -d ' ')" "601"
expect_eq "csv header" "$(head -n 1 "$T/p.csv" | cut -d, -f1-2)" "c0,c1"
expect_ok "import with labels" "$BIN/pg-store" import "$S" clipC beats tests/data/parity-ref/beats.npy --labels frame
expect_eq "1-D import is one column" "$(sqlite3 "$S" "SELECT cols || labels FROM feature WHERE name='beats'")" '1["frame"]'
expect_fail "wrong label count" "2 labels given" "$BIN/pg-store" import "$S" clipC beats tests/data/parity-ref/beats.npy --labels a,b
expect_fail "missing clip" "no clip named 'nope'" "$BIN/pg-store" export "$S" nope positions
expect_fail "missing feature" "no feature 'mfcc'" "$BIN/pg-store" export "$S" clipA mfcc
expect_fail "not npy" "expected a .npy" "$BIN/pg-store" import "$S" clipA x tests/data/parity-inputs/parity_clip.tsv
before=$(sqlite3 "$S" "SELECT count(*) FROM feature")
expect_fail "missing npy" "cannot open" "$BIN/pg-store" import "$S" clipA x "$T/none.npy"
expect_eq "store unchanged after failed import" "$(sqlite3 "$S" "SELECT count(*) FROM feature")" "$before"
expect_ok "info" "$BIN/pg-store" info "$S"
grep -q "^feature	3$" "$T/out" && ok || bad "info counts: $(cat "$T/out")"
expect_ok "clips" "$BIN/pg-store" clips "$S"
expect_eq "clip count" "$(wc -l < "$T/out" | tr -d ' ')" "3"
echo "not a db at all, plain text repeated to make it longer than a header xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx" > "$T/bad.db"
expect_fail "foreign file" "not a phasegest store" "$BIN/pg-store" info "$T/bad.db"
sqlite3 "$S" "PRAGMA user_version = 77"
expect_fail "newer schema" "schema version 77, newer" "$BIN/pg-store" init "$S"
finish store
