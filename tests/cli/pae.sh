# pg-pae on a small built-in dataset: usage and input errors, the learning
# check (validation error at least halves from the first epoch), resume after
# a hard kill equals an uninterrupted run, same seed and threads give the same
# losses, --update, --init-from lineage, the phases stage (shapes, labels,
# skip-if-unchanged, the phase advancing at the fitted frequency, unlike an
# untrained model's) and the SVG pictures.
. tests/cli/_lib.sh
. tests/cli/_kill_at_epoch.sh
S=$T/s.db
q() { sqlite3 "$S" "$1"; }
mid() { q "SELECT id FROM model WHERE name = '$1'"; }
# same_tensors A B: number of tensors of A whose bytes differ in B (or are missing)
diff_tensors() {
  q "SELECT count(*) FROM model_tensor a LEFT JOIN model_tensor b ON b.name = a.name
     AND b.model_id = $(mid "$2") WHERE a.model_id = $(mid "$1") AND (b.data IS NULL OR a.data != b.data)"
}

expect_ok "help" "$BIN/pg-pae" --help
grep -q "Usage: pg-pae train" "$T/out" && ok || bad "help text"
expect_exit "no command" 2 "expected a command" "$BIN/pg-pae"
expect_exit "unknown command" 2 "unknown command 'fly'" "$BIN/pg-pae" fly
expect_exit "train without a name" 2 "needs --store STORE and --name NAME" "$BIN/pg-pae" train --store "$S"
expect_exit "bad epochs" 2 "--epochs: expected 1..1000000, got '0'" "$BIN/pg-pae" train --store "$S" --name m --epochs 0
expect_exit "bad phase mode" 2 "--phase-mode: expected reference or deepphase" "$BIN/pg-pae" train --store "$S" --name m --phase-mode x
expect_exit "even window" 2 "needs an odd count" "$BIN/pg-pae" train --store "$S" --name m --window 1.9
expect_exit "resume and update" 2 "exclude each other" "$BIN/pg-pae" train --store "$S" --name m --resume --update
expect_exit "early stopping without validation" 2 "needs a validation split" "$BIN/pg-pae" train --store "$S" --name m --val-split none --early-stopping 5
expect_exit "phases without a model" 2 "needs --store STORE and --model NAME" "$BIN/pg-phases" --store "$S"
expect_exit "plot needs one picture" 2 "one of --loss or --clip" "$BIN/pg-plot" --store "$S" --model m -o "$T/x.svg"

"$BIN/pg-gendata" --out "$T/data" --seed 3 --sessions 2,1,1 --seconds 10 -q 2>/dev/null || bad "gendata"
expect_ok "register" "$BIN/pg-register" --store "$S" "$T/data"
expect_exit "no velocities yet" 1 "no clip of split trn has feature 'velocities' \\(run the motion stage first\\)" \
  "$BIN/pg-pae" train --store "$S" --name m
expect_ok "motion" "$BIN/pg-motion" --store "$S" "$T/data"/*/*/bvh/*.bvh
expect_exit "resume of a run that never started" 1 "no model named 'ghost' to resume" \
  "$BIN/pg-pae" train --store "$S" --name ghost --resume
expect_exit "phases of an unknown model" 1 "no model named 'ghost'" "$BIN/pg-phases" --store "$S" --model ghost
expect_exit "init from an unknown model" 1 "--init-from: .*no model named 'ghost'" \
  "$BIN/pg-pae" train --store "$S" --name m --init-from ghost

# ---- learning check: 6 epochs of batch 512 at lr 3e-3 (one cosine period) ----
L="--epochs 6 --lr 3e-3 --restart-period 6 --threads 1 --log-every 0"
expect_ok "train" "$BIN/pg-pae" train --store "$S" --name pae $L
grep -q "epoch 6/6: train loss" "$T/err" && ok || bad "epoch lines: $(tail -n 3 "$T/err")"
grep -q "1200 training windows from 4 clips" "$T/err" && ok || bad "summary line: $(head -n 1 "$T/err")"
expect_eq "model row" "$(q "SELECT kind, epoch, status, parent_id IS NULL FROM model WHERE name = 'pae'")" "pae|6|done|1"
expect_eq "log rows" "$(q "SELECT count(*) FROM train_log WHERE model_id = $(mid pae) AND val_loss > 0 AND lr > 0")" "6"
v1=$(q "SELECT val_loss FROM train_log WHERE model_id = $(mid pae) AND epoch = 1")
v6=$(q "SELECT val_loss FROM train_log WHERE model_id = $(mid pae) AND epoch = 6")
echo "pae learning check: validation MSE epoch 1 $v1, epoch 6 $v6 (ratio $(awk "BEGIN{printf \"%.3f\", $v6/$v1}"), bound 0.5)"
[ "$(awk "BEGIN{print ($v6 <= 0.5 * $v1)}")" = 1 ] && ok || bad "validation loss did not halve: $v1 -> $v6"
expect_eq "tensors of a checkpoint" "$(q "SELECT count(*) FROM model_tensor WHERE model_id = $(mid pae)")" "56"
expect_ok "again with --update: up to date" "$BIN/pg-pae" train --store "$S" --name pae $L --update
grep -q "up to date (6 epochs), skipped" "$T/err" && ok || bad "--update did not skip: $(cat "$T/err")"
expect_exit "same name without --update" 1 "a model named 'pae' exists already" "$BIN/pg-pae" train --store "$S" --name pae $L
expect_exit "resume a finished run" 0 "completed 6 epochs; nothing to do" "$BIN/pg-pae" train --store "$S" --name pae --resume
expect_exit "resume with another lr" 2 "its lr is '0.003', the command line asks for '0.01'" \
  "$BIN/pg-pae" train --store "$S" --name pae --resume --lr 1e-2

# ---- phases ----
expect_ok "phases" "$BIN/pg-phases" --store "$S" --model pae
grep -q "7 clips done, 0 up to date, 0 failed" "$T/err" && ok || bad "phases summary: $(tail -n 1 "$T/err")"
expect_eq "phase shapes" "$(q "SELECT group_concat(name || ':' || rows || 'x' || cols, ' ') FROM (SELECT f.name, f.rows, f.cols FROM feature f JOIN clip c ON c.id = f.clip_id WHERE c.name = 'val_2023_v0_000_main-agent' AND f.name LIKE 'phase%' ORDER BY f.name)")" \
  "phase:300x16 phase_params:300x32 phase_vel:300x16"
expect_eq "phase labels" "$(q "SELECT labels FROM feature WHERE name = 'phase' LIMIT 1")" \
  '["p0.sin","p0.cos","p1.sin","p1.cos","p2.sin","p2.cos","p3.sin","p3.cos","p4.sin","p4.cos","p5.sin","p5.cos","p6.sin","p6.cos","p7.sin","p7.cos"]'
expect_eq "stage rows" "$(q "SELECT count(*) FROM stage_run WHERE stage = 'phases' AND status = 'ok'")" "7"
expect_ok "phases again" "$BIN/pg-phases" --store "$S" --model pae --split val
grep -q "0 clips done, 2 up to date" "$T/err" && ok || bad "phases not skipped: $(tail -n 1 "$T/err")"
expect_exit "phases of an unknown clip" 1 "no clip named 'nope'" "$BIN/pg-phases" --store "$S" --model pae --clip nope
expect_exit "phases of a clip without motion" 1 "clip tst_2023_v0_000_main-agent has no feature 'velocities'" \
  "$BIN/pg-phases" --store "$S" --model pae --clip tst_2023_v0_000_main-agent
expect_eq "the failure is not recorded without --record-failure" \
  "$(q "SELECT count(*) FROM stage_run WHERE stage = 'phases' AND status = 'failed'")" "0"
# phase_vel: first row zero
"$BIN/pg-store" export "$S" val_2023_v0_000_main-agent phase_vel --csv -o "$T/pv.csv"
expect_eq "phase_vel row 0" "$(sed -n 2p "$T/pv.csv" | tr ',' '\n' | sort -u)" "0"
# Phase advance: a trained PAE's phase S of a channel advances by its fitted
# frequency F every frame (the motion's periodicity); an untrained one's does
# not (its S wanders around a fixed value, smoothly, because neighbouring
# windows overlap: the step variance alone does not tell them apart, an
# untrained model has 0.008 and 0.001). Per val clip, the advance ratio
#   r = sum over frames t and channels i of A * wrap(S[t] - S[t-1])
#       / sum of A * F / fps
# (steps wrapped to (-1/2, 1/2] periods, weighted by the amplitude A) is ~1 for
# a phase that advances at the fitted rate, ~0 for one that does not. It is
# measured for the trained model and for the same model at initialisation
# (same seed and sizes, lr 0 and no weight decay: its weights are the initial
# ones), phases in a copy of the store. Bounds: r(trained) - r(initial) >= 0.3
# on both clips; r(trained) >= 0.6 on the main agent (the role whose phases
# gate the motion generator).
advance() { # phase_params CSV, fps -> r
  awk -F, -v fps="$2" 'NR > 1 { n++; for (i = 0; i < NF / 4; i++) { A = $(4*i+1); s = $(4*i+4)
      if (n > 1) { d = s - prev[i]; d -= int(d + (d >= 0 ? 0.5 : -0.5)); num += A * d; den += A * $(4*i+2) / fps }
      prev[i] = s } }
    END { printf "%.3f", (den > 0 ? num / den : 0) }' "$1"
}
expect_ok "the model at initialisation" "$BIN/pg-pae" train --store "$S" --name pae0 --epochs 1 --lr 0 --lr-min 0 --wd 0 \
  --max-batches 1 --val-split none --threads 1 --log-every 0
rm -f "$T/init.db"; q "VACUUM INTO '$T/init.db'"
expect_ok "phases at initialisation" "$BIN/pg-phases" --store "$T/init.db" --model pae0 --split val
for c in val_2023_v0_000_main-agent val_2023_v0_000_interloctr; do
  fps=$(q "SELECT fps FROM clip WHERE name = '$c'")
  "$BIN/pg-store" export "$S" $c phase_params --csv -o "$T/pp.csv" 2>/dev/null || bad "export phase_params"
  "$BIN/pg-store" export "$T/init.db" $c phase_params --csv -o "$T/pp0.csv" 2>/dev/null || bad "export initial phase_params"
  r=$(advance "$T/pp.csv" "$fps"); r0=$(advance "$T/pp0.csv" "$fps")
  case $c in *main-agent) lo=0.6 ;; *) lo=-1 ;; esac
  echo "pae phase advance: $c: amplitude-weighted phase step / fitted frequency: trained $r, at initialisation $r0 (margin $(awk "BEGIN{printf \"%.3f\", $r - ($r0)}"), bound 0.3$([ "$lo" = -1 ] || echo "; trained bound $lo"))"
  [ "$(awk "BEGIN{print ($r - ($r0) >= 0.3 && $r >= $lo)}")" = 1 ] && ok || bad "$c: the phase does not advance at the fitted frequency: trained $r, at initialisation $r0"
done

# ---- pictures ----
expect_ok "plot phases" "$BIN/pg-plot" --store "$S" --model pae --clip val_2023_v0_000_main-agent --seconds 10 -o "$T/ph.svg"
expect_ok "plot loss" "$BIN/pg-plot" --store "$S" --model pae --loss -o "$T/loss.svg"
for f in ph loss; do
  [ "$(head -c 5 "$T/$f.svg")" = "<svg " ] && grep -q "<polyline" "$T/$f.svg" && [ "$(tail -n 1 "$T/$f.svg")" = "</svg>" ] \
    && ok || bad "$f.svg is not a closed SVG with a polyline"
done
expect_eq "one polyline-bearing panel per channel" "$(grep -c '>p[0-7]</text>' "$T/ph.svg")" "8"
expect_exit "plot the loss of an unknown model" 1 "no model named 'ghost'" "$BIN/pg-plot" --store "$S" --model ghost --loss -o "$T/x.svg"
expect_exit "plot an unknown clip" 1 "no clip named 'nope'" "$BIN/pg-plot" --store "$S" --model pae --clip nope -o "$T/x.svg"
expect_exit "plot past the end" 1 "past the end of clip" "$BIN/pg-plot" --store "$S" --model pae --clip val_2023_v0_000_main-agent --start 20 -o "$T/x.svg"

# ---- resume after a hard kill = uninterrupted; same seed + threads = same losses ----
R="--epochs 3 --batch 128 --max-batches 2 --lr 3e-3 --threads 1 --log-every 0"
expect_ok "straight run" "$BIN/pg-pae" train --store "$S" --name straight $R
kill_at_epoch "$S" killed 2 "$BIN/pg-pae" train --store "$S" --name killed $R
expect_eq "killed after epoch 2" "$(q "SELECT epoch, status FROM model WHERE name = 'killed'")" "2|training"
expect_ok "resume" "$BIN/pg-pae" train --store "$S" --name killed --resume
grep -q "resuming after epoch 2" "$T/err" && ok || bad "resume message: $(cat "$T/err")"
expect_eq "resumed run done" "$(q "SELECT epoch, status FROM model WHERE name = 'killed'")" "3|done"
expect_eq "identical tensors" "$(diff_tensors straight killed)" "0"
expect_eq "identical losses" "$(q "SELECT count(*) FROM train_log a JOIN train_log b ON a.epoch = b.epoch WHERE a.model_id = $(mid straight) AND b.model_id = $(mid killed) AND a.train_loss = b.train_loss AND a.val_loss = b.val_loss")" "3"
expect_ok "two threads, twice" "$BIN/pg-pae" train --store "$S" --name th2a --epochs 2 --batch 128 --max-batches 2 --threads 2 --val-split none --log-every 0
expect_ok "two threads, again" "$BIN/pg-pae" train --store "$S" --name th2b --epochs 2 --batch 128 --max-batches 2 --threads 2 --val-split none --log-every 0
expect_eq "same seed and threads: same losses" "$(q "SELECT group_concat(train_loss) FROM train_log WHERE model_id = $(mid th2a)")" \
  "$(q "SELECT group_concat(train_loss) FROM train_log WHERE model_id = $(mid th2b)")"
expect_exit "best weights of a run without validation" 1 "no best weights" \
  "$BIN/pg-phases" --store "$S" --model th2a --weights best --clip val_2023_v0_000_main-agent
expect_ok "extend a finished run with --update" "$BIN/pg-pae" train --store "$S" --name straight $R --epochs 4 --update
expect_eq "extended" "$(q "SELECT epoch FROM model WHERE name = 'straight'")" "4"

# ---- incremental retraining: lineage ----
expect_ok "init from" "$BIN/pg-pae" train --store "$S" --name pae2 --init-from pae --epochs 1 --batch 128 --max-batches 1 --threads 1 --log-every 0
expect_eq "parent recorded" "$(q "SELECT p.name FROM model c JOIN model p ON p.id = c.parent_id WHERE c.name = 'pae2'")" "pae"
expect_eq "configuration names it" "$(q "SELECT json_extract(config, '\$.init_from') FROM model WHERE name = 'pae2'")" "pae"
expect_exit "replace a parent" 1 "is the parent of model 'pae2'" "$BIN/pg-pae" train --store "$S" --name pae --replace $L
expect_exit "init from another architecture" 1 "architecture must match" \
  "$BIN/pg-pae" train --store "$S" --name pae3 --init-from pae --phases 4 --epochs 1 --max-batches 1
# phases follow the model's weights: the new model recomputes every clip
expect_ok "phases of the child" "$BIN/pg-phases" --store "$S" --model pae2 --split val
grep -q "2 clips done, 0 up to date" "$T/err" && ok || bad "new weights did not recompute: $(tail -n 1 "$T/err")"
finish pae
