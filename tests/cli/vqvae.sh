# pg-vqvae: training on the built-in dataset's blocks (loss falls, codebook
# usage logged), resume equality, --update/--replace/--init-from, the codes
# stage (T x 256 per main-agent clip, code vectors from the codebook,
# skip-if-unchanged) and errors.
. tests/cli/_lib.sh
BUILD=$(dirname "$BIN")
P="make --no-print-directory -f pipeline.mk BUILD=$BUILD OUT=$T/p GEN_OPTS=--seconds=10"
S=$T/p/store.db
q() { sqlite3 "$S" "$1"; }
V="$BIN/pg-vqvae"
# a small model (the reference's code size, so codes are T x 256) that trains in seconds
SMALL="--hidden 16 --codes 64 --dim 256 --batch 16 --threads 1 --log-every 0"

expect_ok "help" "$V" --help
grep -q "Usage: pg-vqvae train" "$T/out" && ok || bad "help text"
expect_exit "no command" 2 "Usage: pg-vqvae" "$V"
expect_exit "unknown command" 2 "unknown command 'fit' \\(expected train" "$V" fit
expect_exit "train without store" 2 "train: expected --store STORE" "$V" train --name a
expect_exit "train without name" 2 "train: expected --name NAME" "$V" train --store "$S"
expect_exit "bad batch" 2 "--batch: expected 1..65536, got '0'" "$V" train --store "$S" --name a --batch 0
expect_exit "bad kernel" 2 "--kernel: expected an odd number 1..4095, got '4'" "$V" train --store "$S" --name a --kernel 4
expect_exit "bad decay" 2 "--decay: expected 0 <= decay < 1, got '1'" "$V" train --store "$S" --name a --decay 1
expect_exit "bad reset" 2 "--reset: expected stats or reference, got 'x'" "$V" train --store "$S" --name a --reset x
expect_exit "bad split" 2 "--split: expected trn, val or tst, got 'dev'" "$V" train --store "$S" --name a --split dev
expect_exit "resume and update" 2 "--resume, --update and --replace exclude each other" "$V" train --store "$S" --name a --resume --update
expect_exit "stray argument" 2 "unexpected argument 'x'" "$V" train --store "$S" --name a x
expect_exit "codes without model" 2 "codes: expected --model NAME" "$BIN/pg-codes" --store "$S" --all
expect_exit "codes without clips" 2 "codes: expected one of --clip NAME..., --split SPLIT or --all" "$BIN/pg-codes" --store "$S" --model a

# the built-in dataset up to its blocks (and vq_rotvec)
expect_ok "data" $P data
expect_ok "blocks" $P blocks
expect_exit "no blocks of the split" 1 "no training blocks of split 'tst' and role main-agent" \
  "$V" train --store "$S" --name a --split tst --role main-agent $SMALL
expect_exit "missing feature" 1 "no feature 'nope' \\(run pg-motion first\\)" "$V" train --store "$S" --name a --feature nope $SMALL
expect_eq "failed runs leave no model" "$(q "SELECT count(*) FROM model")" "0"

# a short run: the loss falls, usage is logged per epoch
expect_ok "train" "$V" train --store "$S" --name m6 --epochs 6 --early-stopping 0 $SMALL
grep -q "epoch 6/6: loss .* codes used [0-9]*/64" "$T/err" && ok || bad "epoch line: $(tail -3 "$T/err")"
grep -Eq "model m6: done after epoch 6; [0-9]+ of 64 codes used over the training blocks" "$T/err" && ok || bad "done line"
expect_eq "six log rows" "$(q "SELECT count(*) FROM train_log l JOIN model m ON m.id = l.model_id WHERE m.name = 'm6'")" "6"
expect_eq "loss falls" "$(q "SELECT (SELECT train_loss FROM train_log l JOIN model m ON m.id = l.model_id WHERE m.name = 'm6' AND l.epoch = 6) < 0.8 * (SELECT train_loss FROM train_log l JOIN model m ON m.id = l.model_id WHERE m.name = 'm6' AND l.epoch = 1)")" "1"
expect_eq "usage in the log" "$(q "SELECT count(*) FROM train_log l JOIN model m ON m.id = l.model_id WHERE m.name = 'm6' AND json_extract(extra, '\$.usage') > 0 AND json_extract(extra, '\$.codes_used') >= 1")" "6"
expect_eq "validation loss" "$(q "SELECT count(*) FROM train_log l JOIN model m ON m.id = l.model_id WHERE m.name = 'm6' AND val_loss > 0")" "6"
expect_eq "status done" "$(q "SELECT status || ' ' || epoch || ' ' || kind FROM model WHERE name = 'm6'")" "done 6 vqvae"
expect_eq "usage over the training blocks" "$(q "SELECT length(data) FROM model_tensor t JOIN model m ON m.id = t.model_id WHERE m.name = 'm6' AND t.name = 'usage/train'")" "256"
expect_exit "name taken" 1 "a model named 'm6' exists already \\(use --resume, --update or --replace" \
  "$V" train --store "$S" --name m6 --epochs 6 $SMALL

# resume equality: 2 epochs + resume to 3 = 3 straight
tensors() { q "SELECT t.name || ':' || hex(t.data) FROM model_tensor t JOIN model m ON m.id = t.model_id WHERE m.name = '$1' ORDER BY t.name" | md5sum; }
expect_ok "3 straight" "$V" train --store "$S" --name a3 --epochs 3 $SMALL
expect_ok "2 epochs" "$V" train --store "$S" --name b3 --epochs 2 $SMALL
expect_eq "after 2: done" "$(q "SELECT status || ' ' || epoch FROM model WHERE name = 'b3'")" "done 2"
expect_ok "resume to 3" "$V" train --store "$S" --name b3 --resume --epochs 3
grep -q "model b3: resuming after epoch 2" "$T/err" && ok || bad "resume message"
expect_eq "resume = straight (tensors)" "$(tensors b3)" "$(tensors a3)"
expect_eq "resume = straight (state)" "$(q "SELECT hex(rng_state) FROM model WHERE name = 'b3'")" "$(q "SELECT hex(rng_state) FROM model WHERE name = 'a3'")"
expect_eq "resume = straight (log)" "$(q "SELECT group_concat(train_loss || ' ' || val_loss, ';') FROM (SELECT * FROM train_log l JOIN model m ON m.id = l.model_id WHERE m.name = 'b3' ORDER BY l.epoch)")" \
  "$(q "SELECT group_concat(train_loss || ' ' || val_loss, ';') FROM (SELECT * FROM train_log l JOIN model m ON m.id = l.model_id WHERE m.name = 'a3' ORDER BY l.epoch)")"
expect_exit "resume with other options" 1 "--resume: the training data or the options differ from model 'b3' \\(use --update" \
  "$V" train --store "$S" --name b3 --resume --lr 0.01
expect_ok "resume to 4 records it" "$V" train --store "$S" --name b3 --resume --epochs 4
expect_eq "config epochs" "$(q "SELECT json_extract(config, '\$.epochs') || ' ' || epoch FROM model WHERE name = 'b3'")" "4 4"
expect_ok "plain resume: nothing to do" "$V" train --store "$S" --name b3 --resume
grep -q "model b3: already at epoch 4, nothing to do" "$T/err" && ok || bad "plain resume after extension: $(cat "$T/err")"
expect_exit "resume of nothing" 1 "--resume: .*no model named 'zz'" "$V" train --store "$S" --name zz --resume

# killed before its first checkpoint (the model row exists, no tensor yet):
# --update starts it afresh and reaches the uninterrupted bytes (it once
# failed: "has no tensor")
q "CREATE VIEW pg_test_stall AS WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c
     WHERE x < 1000000000000) SELECT max(x) FROM c;
   CREATE TRIGGER pg_test_stall BEFORE INSERT ON train_log WHEN NEW.epoch = 1
     AND NEW.model_id = (SELECT id FROM model WHERE name = 'early') BEGIN SELECT * FROM pg_test_stall; END;"
setsid "$V" train --store "$S" --name early --epochs 3 $SMALL >/dev/null 2>&1 &
kp=$!
while kill -0 "$kp" 2>/dev/null && [ "$(sqlite3 -cmd ".timeout 5000" "$S" "SELECT count(*) FROM model WHERE name = 'early'")" != 1 ]; do sleep 0.02; done
kill -9 -"$kp" 2>/dev/null; wait "$kp" 2>/dev/null
while kill -0 -"$kp" 2>/dev/null; do sleep 0.02; done
sqlite3 -cmd ".timeout 5000" "$S" "DROP TRIGGER pg_test_stall; DROP VIEW pg_test_stall"
expect_eq "killed before its first checkpoint" "$(q "SELECT epoch || ' ' || (SELECT count(*) FROM model_tensor t WHERE t.model_id = m.id) FROM model m WHERE name = 'early'")" "0 0"
expect_ok "update after a kill before the first checkpoint" "$V" train --store "$S" --name early --update --epochs 3 $SMALL
expect_eq "... = straight (tensors)" "$(tensors early)" "$(tensors a3)"
expect_eq "... = straight (state)" "$(q "SELECT hex(rng_state) FROM model WHERE name = 'early'")" "$(q "SELECT hex(rng_state) FROM model WHERE name = 'a3'")"

# --update: nothing when complete, more epochs resume, other options retrain
expect_ok "update, same" "$V" train --store "$S" --name a3 --update --epochs 3 $SMALL
grep -q "model a3: up to date (epoch 3), skipped" "$T/err" && ok || bad "update skip: $(cat "$T/err")"
expect_ok "update, more epochs" "$V" train --store "$S" --name a3 --update --epochs 4 $SMALL
grep -q "model a3: resuming after epoch 3" "$T/err" && ok || bad "update resume"
expect_eq "update: epoch 4" "$(q "SELECT epoch || ' ' || status FROM model WHERE name = 'a3'")" "4 done"
expect_ok "update, other lr" "$V" train --store "$S" --name a3 --update --epochs 2 --lr 2e-3 $SMALL
grep -q "model a3: options or data changed, trained again" "$T/err" && ok || bad "update retrain"
expect_eq "retrained: epoch 2" "$(q "SELECT epoch FROM model WHERE name = 'a3'")" "2"

# --init-from: a child with its parent's weights
expect_ok "init-from" "$V" train --store "$S" --name c1 --init-from m6 --epochs 1 $SMALL
expect_eq "parent recorded" "$(q "SELECT p.name FROM model c JOIN model p ON p.id = c.parent_id WHERE c.name = 'c1'")" "m6"
expect_exit "init-from another architecture" 1 "--init-from m6: its architecture .* differs" \
  "$V" train --store "$S" --name c2 --init-from m6 --epochs 1 $SMALL --hidden 8
expect_exit "parent cannot be replaced" 1 "model 'm6' is the parent of model 'c1'" \
  "$V" train --store "$S" --name m6 --replace --epochs 1 $SMALL

# codes: every main-agent clip, T x 256 over the interlocutor's frames
expect_ok "codes" "$BIN/pg-codes" --store "$S" --model m6 --all
nm=$(q "SELECT count(*) FROM clip WHERE role = 'main-agent'")
expect_eq "a codes feature per main-agent clip" "$(q "SELECT count(*) FROM feature f JOIN clip c ON c.id = f.clip_id WHERE f.name = 'codes' AND c.role = 'main-agent' AND f.cols = 256")" "$nm"
expect_eq "rows = interlocutor frames" "$(q "SELECT count(*) FROM feature f JOIN clip c ON c.id = f.clip_id JOIN clip i ON i.session = c.session AND i.role = 'interloctr' WHERE f.name = 'codes' AND f.rows = i.frames")" "$nm"
expect_eq "code_index T x 1" "$(q "SELECT count(*) FROM feature f JOIN feature g ON g.clip_id = f.clip_id AND g.name = 'codes' WHERE f.name = 'code_index' AND f.cols = 1 AND f.rows = g.rows")" "$nm"
expect_eq "tst main agent has codes" "$(q "SELECT rows || 'x' || cols FROM feature f JOIN clip c ON c.id = f.clip_id WHERE c.name = 'tst_2023_v0_000_main-agent' AND f.name = 'codes'")" "300x256"
M=trn_2023_v0_001_main-agent
"$BIN/pg-store" export "$S" $M code_index --csv > "$T/idx.csv" 2>/dev/null && ok || bad "export code_index"
# every frame's code is a code used over the training blocks, and its vector is that codebook row
used_ok=1; vec_ok=1
for r in 0 17 150 299; do
  k=$(sed -n "$((r + 2))p" "$T/idx.csv" | cut -d, -f1 | sed 's/\..*//')
  u=$(q "SELECT hex(substr(t.data, $k * 4 + 1, 4)) FROM model_tensor t JOIN model m ON m.id = t.model_id WHERE m.name = 'm6' AND t.name = 'usage/train'")
  [ "$u" != "00000000" ] || used_ok=0
  a=$(q "SELECT hex(substr(f.data, $r * 1024 + 1, 1024)) FROM feature f JOIN clip c ON c.id = f.clip_id WHERE c.name = '$M' AND f.name = 'codes'")
  b=$(q "SELECT hex(substr(t.data, $k * 1024 + 1, 1024)) FROM model_tensor t JOIN model m ON m.id = t.model_id WHERE m.name = 'm6' AND t.name = 'param/vq.embedding.weight'")
  [ "$a" = "$b" ] || vec_ok=0
done
expect_eq "codes are enabled codes" "$used_ok" "1"
expect_eq "code vectors are codebook rows" "$vec_ok" "1"
q "SELECT start_frame, end_frame FROM block b JOIN clip s ON s.id = b.source_clip_id WHERE s.name = '$M' AND b.kind = 'infer' ORDER BY idx" > "$T/blocks.txt"
expect_eq "one code per block" "$(awk -F'[|,]' 'NR == FNR { for (f = $1; f < $2; f++) blk[f] = FNR; next }
  FNR > 1 { b = blk[FNR - 2]; if ((b in code) && code[b] != $1) bad = 1; code[b] = $1 } END { print bad + 0 }' "$T/blocks.txt" "$T/idx.csv")" "0"
expect_eq "stage recorded" "$(q "SELECT count(*) FROM stage_run WHERE stage = 'codes' AND status = 'ok'")" "$nm"

# skip-if-unchanged, and recompute when the model changes
expect_ok "codes again" "$BIN/pg-codes" --store "$S" --model m6 --split trn
grep -q "clip $M: up to date, skipped" "$T/err" && ok || bad "codes skip"
expect_ok "codes, other model" "$BIN/pg-codes" --store "$S" --model a3 --clip $M
grep -q "clip $M: [0-9]* blocks over trn_2023_v0_001_interloctr" "$T/err" && ok || bad "codes recompute: $(cat "$T/err")"
expect_eq "params name the model" "$(q "SELECT params FROM feature f JOIN clip c ON c.id = f.clip_id WHERE c.name = '$M' AND f.name = 'codes'")" '{"model":"a3","feature":"vq_rotvec"}'

# codes errors
expect_exit "codes: unknown model" 1 "no model named 'nope'" "$BIN/pg-codes" --store "$S" --model nope --all
expect_exit "codes: unknown clip" 1 "no clip named 'nope'" "$BIN/pg-codes" --store "$S" --model m6 --clip nope
expect_exit "codes: interlocutor clip" 1 "clip trn_2023_v0_001_interloctr: not a main-agent clip" \
  "$BIN/pg-codes" --store "$S" --model m6 --clip trn_2023_v0_001_interloctr
expect_ok "1 epoch of another" "$V" train --store "$S" --name unfinished --epochs 1 $SMALL
q "UPDATE model SET status = 'training' WHERE name = 'unfinished'"
expect_exit "codes: model still training" 1 "model 'unfinished' has not finished training \\(epoch 1" \
  "$BIN/pg-codes" --store "$S" --model unfinished --all
q "DELETE FROM block WHERE kind = 'infer' AND source_clip_id = (SELECT id FROM clip WHERE name = '$M')"
expect_exit "codes: no inference blocks" 1 "clip $M: no inference blocks over trn_2023_v0_001_interloctr \\(run pg-blocks first\\)" \
  "$BIN/pg-codes" --store "$S" --model m6 --clip $M --record-failure
expect_eq "failure recorded" "$(q "SELECT status FROM stage_run r JOIN clip c ON c.id = r.clip_id WHERE c.name = '$M' AND r.stage = 'codes'")" "failed"
finish vqvae
