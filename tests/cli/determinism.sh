# Same inputs, same bytes (issue #13): the three trainers, the phases and codes
# stages and generation give byte-identical models (tensors, trainer state,
# training log), features and BVH for --threads 1, 2 and 3; and a tiny fixed
# training run's tensors hash to the values committed below (the golden
# test: a machine whose OpenBLAS kernel or libm rounds otherwise fails here,
# loudly, instead of training silently different models).
. tests/cli/_lib.sh
S=$T/s.db
q() { sqlite3 "$S" "$1"; }
# model NAME: every tensor, the trainer state and the losses, hashed
model() {
  q "SELECT group_concat(name || ':' || hex(data), ';') FROM (SELECT t.name, t.data FROM model_tensor t
     JOIN model m ON m.id = t.model_id WHERE m.name = '$1' ORDER BY t.name)" | sha256sum | cut -c1-16
  q "SELECT hex(rng_state) || ' ' || epoch || ' ' || status FROM model WHERE name = '$1'" | sha256sum | cut -c1-16
  q "SELECT group_concat(epoch || ' ' || quote(train_loss) || ' ' || quote(val_loss), ';') FROM (SELECT l.* FROM train_log l
     JOIN model m ON m.id = l.model_id WHERE m.name = '$1' ORDER BY l.epoch)" | sha256sum | cut -c1-16
}
# tensors NAME: the parameters alone (the golden hash)
tensors() {
  q "SELECT group_concat(name || ':' || hex(data), ';') FROM (SELECT t.name, t.data FROM model_tensor t
     JOIN model m ON m.id = t.model_id WHERE m.name = '$1' AND t.name LIKE 'param/%' ORDER BY t.name)" | sha256sum | cut -c1-16
}
features() {
  q "SELECT group_concat(c.name || '/' || f.name || ':' || f.data_hash, ';') FROM (SELECT * FROM feature
     WHERE name IN ($1) ORDER BY clip_id, name) f JOIN clip c ON c.id = f.clip_id" | sha256sum | cut -c1-16
}

"$BIN/pg-gendata" --out "$T/data" --seed 5 --sessions 2,1,1 --seconds 8 -q 2>/dev/null || bad "gendata"
expect_ok "register" "$BIN/pg-register" --store "$S" "$T/data"
expect_ok "motion" "$BIN/pg-motion" --store "$S" "$T/data"/*/*/bvh/*.bvh
expect_ok "audio" "$BIN/pg-audio" --store "$S" "$T/data"/*/*/wav/*.wav
expect_ok "text" "$BIN/pg-text" --store "$S" --vectors "$T/data/glove.synth.50d.txt" "$T/data"/*/*/tsv/*.tsv
for s in $(q "SELECT DISTINCT session FROM clip ORDER BY 1"); do
  "$BIN/pg-blocks" --store "$S" --session "$s" 2>/dev/null || bad "blocks $s"
done

PAE="--epochs 2 --lr 3e-3 --batch 128 --max-batches 2 --log-every 0"
VQ="--epochs 2 --hidden 32 --codes 64 --dim 32 --batch 32 --log-every 0"
MOE="--epochs 2 --batch 128 --hidden 128 --enc-width 32 --lr 1e-3 --max-batches 2 --log-every 0"
for t in 1 2 3; do
  expect_ok "pae, $t threads" "$BIN/pg-pae" train --store "$S" --name pae$t $PAE --threads $t
  expect_ok "vqvae, $t threads" "$BIN/pg-vqvae" train --store "$S" --name vq$t $VQ --threads $t
done
expect_eq "pae: 2 threads = 1" "$(model pae2)" "$(model pae1)"
expect_eq "pae: 3 threads = 1" "$(model pae3)" "$(model pae1)"
expect_eq "vqvae: 2 threads = 1" "$(model vq2)" "$(model vq1)"
expect_eq "vqvae: 3 threads = 1" "$(model vq3)" "$(model vq1)"

# the stages' features with each thread count, computed again (--force)
for t in 1 2 3; do
  expect_ok "phases, $t threads" "$BIN/pg-phases" --store "$S" --model pae1 --force --threads $t
  eval "ph$t=\$(features \"'phase','phase_vel','phase_params'\")"
  expect_ok "codes, $t threads" "$BIN/pg-codes" --store "$S" --model vq1 --all --force --threads $t
  eval "cd$t=\$(features \"'codes','code_index'\")"
done
expect_eq "phases: 2 threads = 1" "$ph2" "$ph1"
expect_eq "phases: 3 threads = 1" "$ph3" "$ph1"
expect_eq "codes: 2 threads = 1" "$cd2" "$cd1"
expect_eq "codes: 3 threads = 1" "$cd3" "$cd1"

for t in 1 2 3; do
  expect_ok "moe, $t threads" "$BIN/pg-moe" train --store "$S" --name moe$t $MOE --threads $t
  expect_ok "generate, $t threads" "$BIN/pg-generate" --store "$S" --model moe1 --split tst --out "$T/g$t" --threads $t
done
expect_eq "moe: 2 threads = 1" "$(model moe2)" "$(model moe1)"
expect_eq "moe: 3 threads = 1" "$(model moe3)" "$(model moe1)"
for t in 2 3; do
  if cmp -s "$T/g1/tst_2023_v0_000_main-agent.bvh" "$T/g$t/tst_2023_v0_000_main-agent.bvh"; then ok
  else bad "generate: $t threads differ from 1"; fi
done

# Golden: these tiny runs' parameters on the reference kernel (OpenBLAS 0.3.21
# Haswell, x86-64 with AVX2 + FMA). A mismatch means this machine computes
# other bytes: look at `pg-store info` (provenance) and docs/reproducibility.md.
GOLD_PAE=7eebbbad4fe2ad44
GOLD_VQ=e1780a7815e1552f
GOLD_MOE=327a550388d95b15
echo "determinism: tensors pae $(tensors pae1) vqvae $(tensors vq1) moe $(tensors moe1)"
expect_eq "golden: pae tensors" "$(tensors pae1)" "$GOLD_PAE"
expect_eq "golden: vqvae tensors" "$(tensors vq1)" "$GOLD_VQ"
expect_eq "golden: moe tensors" "$(tensors moe1)" "$GOLD_MOE"
finish determinism
