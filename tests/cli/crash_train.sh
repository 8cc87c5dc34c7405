# Crash safety of training: pg-pae and pg-vqvae (with --update, as the
# pipeline runs them) killed with SIGKILL at random moments, several times,
# then run to the end. After every kill the store passes integrity_check and
# holds whole checkpoints only (all of a model's tensors or none, its epoch
# equal to its last log row); at the end the weights, optimiser state, RNG
# state and every logged loss equal an uninterrupted run's bit for bit.
# PG_CRASH_SEED=N repeats a run's kill times (the seed is printed). The motion
# generator's trainer has the same test in crash_moe.sh.
. tests/cli/_lib.sh
BUILD=$(dirname "$BIN")
SEED=${PG_CRASH_SEED:-$(date +%s)}
echo "crash_train: seed $SEED"
. tests/cli/_crash_train.sh
D=$T/data
"$BIN/pg-gendata" --out "$D" --seconds 6 --quiet 2>/dev/null || bad "pg-gendata"
expect_ok "extraction" make --no-print-directory -f pipeline.mk BUILD=$BUILD BIN=$BIN DATA=$D \
  VECTORS=$D/glove.synth.50d.txt OUT=$T/o STORE=$T/base.db -j2 motion audio text blocks
crash_one pg-pae pae --epochs 8 --batch 32 --max-batches 3 --window 1 --hidden 8 --threads 1 --log-every 0
crash_one pg-vqvae vq --epochs 8 --batch 32 --hidden 32 --threads 1 --log-every 0
finish crash_train
