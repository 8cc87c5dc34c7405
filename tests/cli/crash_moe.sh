# Crash safety of the motion generator's training: pg-moe train --update (as
# the pipeline runs it) killed with SIGKILL at random moments, 6 times, then
# run to the end, as crash_train.sh does for pg-pae and pg-vqvae. The store is
# prepared by the pipeline (motion, audio, text, blocks, a tiny PAE and its
# phases, a tiny VQ-VAE and its codes). After every kill: integrity_check and
# whole checkpoints only (all of the model's tensors or none, its epoch equal
# to its last log row); at the end the weights, Adam moments, batch-norm
# statistics, normalisation, trainer state and every logged loss equal an
# uninterrupted run's bit for bit.
# PG_CRASH_SEED=N repeats a run's kill times (the seed is printed).
. tests/cli/_lib.sh
BUILD=$(dirname "$BIN")
SEED=${PG_CRASH_SEED:-$(date +%s)}
echo "crash_moe: seed $SEED"
. tests/cli/_crash_train.sh
D=$T/data
"$BIN/pg-gendata" --out "$D" --seconds 6 --quiet 2>/dev/null || bad "pg-gendata"
expect_ok "extraction, phases and codes" make --no-print-directory -f pipeline.mk BUILD=$BUILD BIN=$BIN DATA=$D \
  VECTORS=$D/glove.synth.50d.txt OUT=$T/o STORE=$T/base.db -j2 phases codes \
  "PAE_OPTS=--epochs 1 --batch 64 --max-batches 2 --window 1 --hidden 8 --threads 1 --log-every 0" \
  "VQVAE_OPTS=--epochs 1 --batch 32 --hidden 32 --codes 64 --dim 32 --threads 1 --log-every 0"
crash_one pg-moe moe --epochs 10 --batch 128 --hidden 64 --enc-width 16 --max-batches 4 --threads 1 --log-every 0
finish crash_moe
