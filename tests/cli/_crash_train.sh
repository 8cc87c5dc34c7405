# Helpers of the training crash tests (crash_train.sh, crash_moe.sh): source it
# after _lib.sh with $SEED set and the prepared store in $T/base.db; then
# crash_one TRAINER MODEL OPTIONS... runs the trainer uninterrupted, then 6 times
# killed with SIGKILL at random moments and once to the end, and compares.
# the sqlite3 shell with a busy timeout (a killed writer's lock may linger a moment)
sqlite3() { command sqlite3 -cmd ".timeout 5000" "$@"; }
now_ms() { date +%s%3N; }
KILLS=0
delays() {
  awk -v s="$SEED" -v k="$KILLS" -v n="$1" -v lo="$2" -v hi="$3" -v b="$4" 'BEGIN{
    x = (s * 7 + k * 104729) % 2147483646 + 1
    for (i = 0; i < n; i++) { x = (x * 16807) % 2147483647; printf "%.3f ", (lo + (hi - lo) * x / 2147483647) * b / 1000 }}'
}
# whole DB MODEL: "ok" when the model has no tensors or all NT of them, and
# its epoch equals its last train_log row
whole() {
  sqlite3 "$1" "SELECT CASE WHEN NOT EXISTS (SELECT 1 FROM model WHERE name = '$2') THEN 'ok'
      WHEN (SELECT count(*) FROM model_tensor t JOIN model m ON m.id = t.model_id WHERE m.name = '$2') NOT IN (0, $NT) THEN 'partial tensors'
      WHEN (SELECT epoch FROM model WHERE name = '$2') != coalesce((SELECT max(l.epoch) FROM train_log l JOIN model m ON m.id = l.model_id WHERE m.name = '$2'), 0) THEN 'epoch and log disagree'
      ELSE 'ok' END" 2>&1
}
# state DB MODEL: everything training leaves, as text
state() {
  sqlite3 "$1" "SELECT epoch, status, config, hex(rng_state) FROM model WHERE name = '$2'"
  sqlite3 "$1" "SELECT t.name, t.shape, hex(t.data) FROM model_tensor t JOIN model m ON m.id = t.model_id WHERE m.name = '$2' ORDER BY t.name"
  sqlite3 "$1" "SELECT l.epoch, l.train_loss, l.val_loss, l.lr FROM train_log l JOIN model m ON m.id = l.model_id WHERE m.name = '$2' ORDER BY l.epoch"
}
# crash_one TRAINER MODEL OPTIONS...: reference run, 6 kills, final run, compare
crash_one() {
  tr=$1; m=$2; shift 2
  cp "$T/base.db" "$T/ref-$m.db"
  t0=$(now_ms)
  expect_ok "$tr: uninterrupted" "$BIN/$tr" train --store "$T/ref-$m.db" --name "$m" --update "$@"
  base=$(($(now_ms) - t0))
  NT=$(sqlite3 "$T/ref-$m.db" "SELECT count(*) FROM model_tensor t JOIN model m ON m.id = t.model_id WHERE m.name = '$m'")
  S=$T/crash-$m.db
  cp "$T/base.db" "$S"
  for k in $(delays 6 0.05 0.3 "$base"); do
    KILLS=$((KILLS + 1))
    setsid "$BIN/$tr" train --store "$S" --name "$m" --update "$@" >/dev/null 2>&1 &
    pid=$!
    sleep "$k"
    kill -9 -"$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
    # the leader is reaped; wait for the rest of the group (stages) to be gone
    while kill -0 -"$pid" 2>/dev/null; do sleep 0.02; done
    expect_eq "$tr: integrity after a kill at $k s" "$(sqlite3 "$S" "PRAGMA integrity_check" 2>&1)" "ok"
    expect_eq "$tr: whole checkpoints after a kill at $k s" "$(whole "$S" "$m")" "ok"
    [ -z "${PG_CRASH_VERBOSE:-}" ] || echo "$(basename "$0" .sh): $tr killed at $k s: epoch $(sqlite3 "$S" "SELECT epoch || ' ' || status FROM model WHERE name = '$m'")" >&2
  done
  expect_ok "$tr: after the kills" "$BIN/$tr" train --store "$S" --name "$m" --update "$@"
  state "$T/ref-$m.db" "$m" > "$T/ref-$m.state"; state "$S" "$m" > "$T/crash-$m.state"
  if cmp -s "$T/ref-$m.state" "$T/crash-$m.state"; then ok; else
    bad "$tr: killed run differs from the uninterrupted one: $(diff "$T/ref-$m.state" "$T/crash-$m.state" | cut -c1-160 | head -n 6)"; fi
  expect_eq "$tr: tensors compared" "$([ "$NT" -gt 0 ] && echo yes)" "yes"
}
