# pg-moe and pg-generate on a small built-in dataset (3/1/2 sessions of 12 s):
# usage and input errors, missing features, training and its log, --update,
# resume after a hard kill equals an uninterrupted run, --init-from lineage,
# generation for tst sessions (re-imported by the project's own parser: 83
# joints, as many frames as the longest control feature has rows), and the
# learning checks of a short run of a small model:
#  - no collapse to the mean pose: generated hand speed variance over a tst
#    clip >= half the natural motion's (the val main-agent clip);
#  - it listens: correlation of generated hand speed with the speaker's
#    loudness (MFCC c0) is higher with the session's own speech than with
#    another session's (its mfcc and glove swapped in), by a stated margin.
. tests/cli/_lib.sh
. tests/cli/_kill_at_epoch.sh
S=$T/s.db
q() { sqlite3 "$S" "$1"; }
mid() { q "SELECT id FROM model WHERE name = '$1'"; }
diff_tensors() {
  q "SELECT count(*) FROM model_tensor a LEFT JOIN model_tensor b ON b.name = a.name
     AND b.model_id = $(mid "$2") WHERE a.model_id = $(mid "$1") AND (b.data IS NULL OR a.data != b.data)"
}

# ---- usage ----
expect_ok "moe help" "$BIN/pg-moe" --help
grep -q "Usage: pg-moe train" "$T/out" && ok || bad "moe help text"
expect_ok "generate help" "$BIN/pg-generate" --help
grep -q "Usage: pg-generate" "$T/out" && ok || bad "generate help text"
expect_exit "no command" 2 "expected a command" "$BIN/pg-moe"
expect_exit "unknown command" 2 "unknown command 'fly'" "$BIN/pg-moe" fly
expect_exit "train without a name" 2 "needs --store STORE and --name NAME" "$BIN/pg-moe" train --store "$S"
expect_exit "bad batch" 2 "--batch: expected 1..65536, got '0'" "$BIN/pg-moe" train --store "$S" --name m --batch 0
expect_exit "empty control item" 2 "--control: expected a comma-separated list" "$BIN/pg-moe" train --store "$S" --name m --control mfcc,,glove
expect_exit "control listed twice" 2 "feature 'mfcc' listed twice" "$BIN/pg-moe" train --store "$S" --name m --control mfcc,mfcc
expect_exit "resume and update" 2 "exclude each other" "$BIN/pg-moe" train --store "$S" --name m --resume --update
expect_exit "generate without a session" 2 "one of --session SESSION or --split SPLIT" "$BIN/pg-generate" --store "$S" --model m --out "$T/g"
expect_exit "generate with both" 2 "one of --session SESSION or --split SPLIT" "$BIN/pg-generate" --store "$S" --model m --out "$T/g" --split tst --session x
expect_exit "bad lambda" 2 "--lambda: expected a number in 0..1, got '2'" "$BIN/pg-generate" --store "$S" --model m --out "$T/g" --split tst --lambda 2

# ---- the store: features, phases, codes (short runs) ----
"$BIN/pg-gendata" --out "$T/data" --seed 3 --sessions 3,1,2 --seconds 12 -q 2>/dev/null || bad "gendata"
expect_ok "register" "$BIN/pg-register" --store "$S" "$T/data"
expect_ok "motion" "$BIN/pg-motion" --store "$S" "$T/data"/*/*/bvh/*.bvh
expect_ok "audio" "$BIN/pg-audio" --store "$S" "$T/data"/*/*/wav/*.wav
expect_ok "text" "$BIN/pg-text" --store "$S" --vectors "$T/data/glove.synth.50d.txt" "$T/data"/*/*/tsv/*.tsv
for s in $(q "SELECT DISTINCT session FROM clip ORDER BY 1"); do
  "$BIN/pg-blocks" --store "$S" --session "$s" 2>/dev/null || bad "blocks $s"
done
M="--batch 256 --hidden 128 --enc-width 32 --lr 1e-3 --threads 2 --log-every 0"
expect_exit "no phases yet" 1 "clip trn_2023_v0_000_main-agent has no feature 'phase' \\(run the phases stage" \
  "$BIN/pg-moe" train --store "$S" --name m $M --control mfcc,glove
expect_ok "pae" "$BIN/pg-pae" train --store "$S" --name pae --epochs 3 --lr 3e-3 --batch 256 --max-batches 2 --threads 1 --log-every 0
expect_ok "phases" "$BIN/pg-phases" --store "$S" --model pae
expect_exit "no codes yet" 1 "has no feature 'codes' \\(run the codes stage \\(pg-codes\\), or leave it out of --control" \
  "$BIN/pg-moe" train --store "$S" --name m $M
expect_ok "vqvae" "$BIN/pg-vqvae" train --store "$S" --name vq --epochs 2 --hidden 32 --codes 64 --dim 32 --batch 64 --threads 1 --log-every 0
expect_ok "codes" "$BIN/pg-codes" --store "$S" --model vq --all
expect_exit "a model of another kind" 1 "model 'pae' is a pae model, not a moe" \
  "$BIN/pg-moe" train --store "$S" --name pae $M --epochs 1

# ---- resume after a hard kill equals an uninterrupted run ----
R="$M --epochs 3 --max-batches 1 --val-split none"
expect_ok "uninterrupted" "$BIN/pg-moe" train --store "$S" --name full $R
kill_at_epoch "$S" cut 1 "$BIN/pg-moe" train --store "$S" --name cut $R
expect_eq "killed after epoch 1" "$(q "SELECT epoch, status FROM model WHERE name = 'cut'")" "1|training"
expect_ok "resume" "$BIN/pg-moe" train --store "$S" --name cut --resume
grep -q "resuming after epoch 1" "$T/err" && ok || bad "resume line: $(head -n 2 "$T/err")"
expect_eq "resumed tensors equal the uninterrupted run's" "$(diff_tensors full cut)" "0"
expect_eq "tensors of a checkpoint" "$(q "SELECT count(*) FROM model_tensor WHERE model_id = $(mid full)")" "101"
expect_eq "normalisation stored" "$(q "SELECT count(*) FROM model_tensor WHERE model_id = $(mid full) AND name LIKE 'norm/%'")" "6"
expect_ok "--update: up to date" "$BIN/pg-moe" train --store "$S" --name full $R --update
grep -q "up to date (3 epochs), skipped" "$T/err" && ok || bad "--update did not skip: $(cat "$T/err")"
expect_exit "same name without --update" 1 "a model named 'full' exists already" "$BIN/pg-moe" train --store "$S" --name full $R
expect_exit "resume with another lr" 2 "its lr is '0.001', the command line asks for '0.01'" \
  "$BIN/pg-moe" train --store "$S" --name full --resume --lr 1e-2
expect_ok "init-from" "$BIN/pg-moe" train --store "$S" --name child $R --epochs 1 --init-from full
expect_eq "lineage" "$(q "SELECT p.name FROM model c JOIN model p ON p.id = c.parent_id WHERE c.name = 'child'")" "full"
expect_exit "init-from another architecture" 1 "--init-from full: its architecture must match" \
  "$BIN/pg-moe" train --store "$S" --name child2 $R --epochs 1 --hidden 64 --init-from full

# ---- a short run, generation, re-import ----
expect_ok "train" "$BIN/pg-moe" train --store "$S" --name moe $M --epochs 8
grep -q "1077 training samples from 3 clips" "$T/err" && ok || bad "summary line: $(head -n 1 "$T/err")"
expect_eq "log rows" "$(q "SELECT count(*) FROM train_log WHERE model_id = $(mid moe) AND val_loss > 0")" "8"
v1=$(q "SELECT val_loss FROM train_log WHERE model_id = $(mid moe) AND epoch = 1")
v8=$(q "SELECT val_loss FROM train_log WHERE model_id = $(mid moe) AND epoch = 8")
[ "$(awk "BEGIN{print ($v8 < $v1)}")" = 1 ] && ok || bad "validation loss did not fall: $v1 -> $v8"
expect_exit "unknown model" 1 "--model: .*no model named 'ghost'" "$BIN/pg-generate" --store "$S" --model ghost --split tst --out "$T/g"
expect_exit "unknown session" 1 "no session 'tst_2023_v0_999' \\(no clip tst_2023_v0_999_main-agent\\)" \
  "$BIN/pg-generate" --store "$S" --model moe --session tst_2023_v0_999 --out "$T/g"
expect_exit "generate with a pae" 1 "model 'pae' is a pae model, not a moe" "$BIN/pg-generate" --store "$S" --model pae --split tst --out "$T/g"
expect_exit "missing template" 1 "nope.bvh" "$BIN/pg-generate" --store "$S" --model moe --split tst --out "$T/g" --template "$T/nope.bvh"
expect_ok "generate tst" "$BIN/pg-generate" --store "$S" --model moe --split tst --out "$T/gen"
grep -q "2 sessions, 722 frames" "$T/err" && ok || bad "generation summary: $(tail -n 1 "$T/err")"
rows=$(q "SELECT max(f.rows) FROM feature f JOIN clip c ON c.id = f.clip_id WHERE c.name = 'tst_2023_v0_000_main-agent' AND f.name IN ('mfcc', 'glove', 'codes')")
expect_ok "re-import" "$BIN/pg-bvh" "$T/gen/tst_2023_v0_000_main-agent.bvh"
grep -q "83 joints, 27 End Sites, 498 channels, $rows frames" "$T/out" && ok || bad "re-import: want 83 joints, $rows frames: $(head -n 1 "$T/out")"
expect_ok "generate smoothed, another template" "$BIN/pg-generate" --store "$S" --model moe --session tst_2023_v0_001 \
  --out "$T/gens" --smooth --template "$T/data/trn/main-agent/bvh/trn_2023_v0_000_main-agent.bvh"
expect_ok "re-import smoothed" "$BIN/pg-bvh" "$T/gens/tst_2023_v0_001_main-agent.bvh"

# ---- learning checks ----
hand_speed() { # velocities CSV -> |v right wrist| + |v left wrist| per frame
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "b_r_wrist.vx") r = i; if ($i == "b_l_wrist.vx") l = i }; next }
    { print sqrt($r^2 + $(r+1)^2 + $(r+2)^2) + sqrt($l^2 + $(l+1)^2 + $(l+2)^2) }' "$1"
}
variance() { awk '{ s += $1; q += $1 * $1; n++ } END { m = s / n; printf "%.6g", q / n - m * m }' "$1"; }
corr() { paste -d' ' "$1" "$2" | awk 'NF == 2 { n++; x += $1; y += $2; xx += $1*$1; yy += $2*$2; xy += $1*$2 }
  END { printf "%.4f", (n*xy - x*y) / sqrt((n*xx - x*x) * (n*yy - y*y)) }'; }
G=$T/g.db
"$BIN/pg-store" export "$S" val_2023_v0_000_main-agent velocities --csv -o "$T/nat.csv" 2>/dev/null || bad "export natural"
hand_speed "$T/nat.csv" > "$T/nat.txt"
vn=$(variance "$T/nat.txt")
for pair in "tst_2023_v0_000 tst_2023_v0_001" "tst_2023_v0_001 tst_2023_v0_000"; do
  set -- $pair; A=$1; O=$2
  cp "$S" "$T/swap.db"
  for f in mfcc glove; do
    "$BIN/pg-store" export "$S" ${O}_main-agent $f -o "$T/$f.npy" 2>/dev/null &&
    "$BIN/pg-store" import "$T/swap.db" ${A}_main-agent $f "$T/$f.npy" >/dev/null 2>&1 || bad "swap $f"
  done
  rm -rf "$T/other"
  "$BIN/pg-generate" --store "$T/swap.db" --model moe --session "$A" --out "$T/other" 2>/dev/null || bad "generate with other speech"
  for k in gen other; do
    "$BIN/pg-motion" --store "$G" --clip "${A}_$k" "$T/$k/${A}_main-agent.bvh" 2>/dev/null &&
    "$BIN/pg-store" export "$G" "${A}_$k" velocities --csv -o "$T/$k.csv" 2>/dev/null || bad "positions of $k"
    hand_speed "$T/$k.csv" > "$T/$k.txt"
  done
  "$BIN/pg-store" export "$S" ${A}_main-agent mfcc --csv -o "$T/loud.csv" 2>/dev/null || bad "export mfcc"
  awk -F, 'NR > 1 { print $1 }' "$T/loud.csv" > "$T/loud.txt"
  vg=$(variance "$T/gen.txt")
  ct=$(corr "$T/gen.txt" "$T/loud.txt"); co=$(corr "$T/other.txt" "$T/loud.txt")
  echo "moe learning check $A: hand speed variance generated $vg, natural $vn (ratio $(awk "BEGIN{printf \"%.2f\", $vg/$vn}"), bound 0.5); corr(hand speed, loudness) own speech $ct, speech of $O $co (margin $(awk "BEGIN{printf \"%.2f\", $ct - ($co)}"), bound 0.2)"
  [ "$(awk "BEGIN{print ($vg >= 0.5 * $vn)}")" = 1 ] && ok || bad "$A: generated hand speed variance $vg < half the natural $vn (collapse to the mean pose)"
  [ "$(awk "BEGIN{print ($ct >= $co + 0.2 && $ct > 0.1)}")" = 1 ] && ok || bad "$A: it does not listen: own speech $ct, other $co"
done
finish generate
