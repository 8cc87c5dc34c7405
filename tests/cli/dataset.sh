# pg-dataset: normalisation statistics and .npz export on features imported
# from the parity fixtures.
. tests/cli/_lib.sh
S=$T/s.db
R=tests/data/parity-ref
A=trn_2023_v0_000_main-agent
B=trn_2023_v0_000_interloctr
for c in $A $B; do
  "$BIN/pg-store" import "$S" $c rot6d $R/ortho6d_fixed.npy 2>/dev/null || bad "import rot6d"
  "$BIN/pg-store" import "$S" $c velocities $R/velocities.npy 2>/dev/null || bad "import velocities"
  "$BIN/pg-store" import "$S" $c mfcc $R/mfcc.npy 2>/dev/null || bad "import mfcc"
  "$BIN/pg-store" import "$S" $c glove $R/glove.npy 2>/dev/null || bad "import glove"
done
expect_ok "help" "$BIN/pg-dataset" --help
expect_ok "stats" "$BIN/pg-dataset" stats --store "$S" --feature velocities --split trn
grep -q "2 clips, 1200 frames, 78 columns" "$T/err" && ok || bad "stats summary: $(cat "$T/err")"
expect_eq "stats row" "$(sqlite3 "$S" "SELECT cols, frames, clips, length(mean), length(std) FROM norm_stats")" "78|1200|2|312|312"
expect_ok "stats again" "$BIN/pg-dataset" stats --store "$S" --feature velocities --split trn
grep -q "up to date, skipped" "$T/err" && ok || bad "second stats run not skipped"
expect_ok "stats per role" "$BIN/pg-dataset" stats --store "$S" --feature velocities --split trn --role main-agent
expect_eq "two stats rows" "$(sqlite3 "$S" "SELECT count(*) FROM norm_stats")" "2"
expect_fail "stats of a missing feature" "has feature 'nope'" "$BIN/pg-dataset" stats --store "$S" --feature nope --split trn
expect_fail "bad split" "expected trn, val or tst" "$BIN/pg-dataset" stats --store "$S" --feature velocities --split xx
expect_ok "export" "$BIN/pg-dataset" export --store "$S" --split trn --out "$T/npz" --npy
[ -f "$T/npz/$A.npz" ] && [ -f "$T/npz/$B.npz" ] && ok || bad "npz files missing"
[ -f "$T/npz/$A/mfcc.npy" ] && [ -f "$T/npz/$A/rot6d.npy" ] && ok || bad "per-feature npy missing"
# Audio = mfcc (601) | glove (597) padded to 601 rows; Motion = rot6d | velocities.
expect_ok "read Audio back" "$BIN/pg-store" import "$S" check audio_back "$T/npz/$A.npz:Audio"
expect_eq "Audio shape" "$(sqlite3 "$S" "SELECT rows || 'x' || cols FROM feature WHERE name='audio_back'")" "601x76"
expect_ok "read Motion back" "$BIN/pg-store" import "$S" check motion_back "$T/npz/$A.npz:Motion"
expect_eq "Motion shape" "$(sqlite3 "$S" "SELECT rows || 'x' || cols FROM feature WHERE name='motion_back'")" "600x228"
expect_fail "no Phase group (optional feature absent)" "no array named 'Phase'" "$BIN/pg-store" import "$S" check p "$T/npz/$A.npz:Phase"
# Padding rows of glove are zero: the last row of Audio beyond mfcc's 26 columns.
"$BIN/pg-store" export "$S" check audio_back --csv -o "$T/a.csv"
expect_eq "zero padding" "$(tail -n 1 "$T/a.csv" | cut -d, -f27-30)" "0,0,0,0"
expect_fail "a required feature missing" "no feature 'positions'" "$BIN/pg-dataset" export --store "$S" --split trn --out "$T/x" --motion positions
finish dataset
