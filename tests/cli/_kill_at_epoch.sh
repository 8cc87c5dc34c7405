# kill_at_epoch STORE MODEL N TRAINER-COMMAND...: runs the trainer and kills
# it with SIGKILL (its whole process group) while it writes epoch N + 1's
# checkpoint, so the store holds epoch N's — deterministically, from outside
# the trainer. A trigger stalls the checkpoint's train_log insert of epoch
# N + 1 of MODEL inside its transaction (a view that counts for ever), the
# test waits until the store shows epoch N, kills, and drops the trigger.
# Source it after _lib.sh.
kill_at_epoch() {
  _ks=$1 _km=$2 _kn=$3; shift 3
  command sqlite3 "$_ks" "CREATE VIEW pg_test_stall AS WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL
      SELECT x + 1 FROM c WHERE x < 1000000000000) SELECT max(x) FROM c;
    CREATE TRIGGER pg_test_stall BEFORE INSERT ON train_log WHEN NEW.epoch = $((_kn + 1))
      AND NEW.model_id = (SELECT id FROM model WHERE name = '$_km')
      BEGIN SELECT * FROM pg_test_stall; END;" || bad "kill_at_epoch: cannot install the trigger"
  setsid "$@" >/dev/null 2>&1 &
  _kp=$!
  # until epoch N is committed (or the trainer ended by itself)
  while kill -0 "$_kp" 2>/dev/null && [ "$(command sqlite3 -cmd ".timeout 5000" "$_ks" \
      "SELECT coalesce((SELECT epoch FROM model WHERE name = '$_km'), 0) >= $_kn")" != 1 ]; do
    sleep 0.02
  done
  kill -9 -"$_kp" 2>/dev/null
  wait "$_kp" 2>/dev/null
  while kill -0 -"$_kp" 2>/dev/null; do sleep 0.02; done
  command sqlite3 -cmd ".timeout 5000" "$_ks" "DROP TRIGGER pg_test_stall; DROP VIEW pg_test_stall" ||
    bad "kill_at_epoch: cannot drop the trigger"
}
