# Crash safety of extraction: the pipeline's extraction (registration, vocabulary import,
# motion, audio, text, blocks under make -j2) and one pg-motion over many
# clips are killed with SIGKILL at random moments, several times. After every
# kill the store must pass PRAGMA integrity_check and hold no clip with part
# of a stage's features; after a final re-run it must equal, table by table,
# the store of an uninterrupted run. PG_CRASH_SEED=N repeats a run's kill
# times (the seed is printed).
. tests/cli/_lib.sh
# the sqlite3 shell with a busy timeout (a killed writer's lock may linger a moment)
sqlite3() { command sqlite3 -cmd ".timeout 5000" "$@"; }
. tests/cli/_dump.sh
BUILD=$(dirname "$BIN")
SEED=${PG_CRASH_SEED:-$(date +%s)}
echo "crash_extract: seed $SEED"
D=$T/data
"$BIN/pg-gendata" --out "$D" --seconds 6 --quiet 2>/dev/null || bad "pg-gendata"
# the extraction stages only (training has its own tests)
PL="make --no-print-directory -f pipeline.mk BUILD=$BUILD BIN=$BIN DATA=$D VECTORS=$D/glove.synth.50d.txt -j2 motion audio text blocks"

now_ms() { date +%s%3N; }
# partial DB: clips with some but not all of a stage's features, or a stage
# marked ok without them (features per stage as the reference run made them)
partial() {
  sqlite3 "$1" "
    WITH want(stage, n) AS (VALUES ('motion', $NMOTION), ('audio', $NAUDIO), ('text', $NTEXT)),
         have AS (SELECT c.id AS clip, w.stage, w.n,
                         (SELECT count(*) FROM feature f WHERE f.clip_id = c.id AND f.stage = w.stage) AS got,
                         (SELECT status FROM stage_run r WHERE r.clip_id = c.id AND r.stage = w.stage) AS status
                  FROM clip c, want w)
    SELECT count(*) FROM have WHERE (got != 0 AND got != n) OR (status = 'ok' AND got != n)"
}
# check_store DB WHEN: integrity and no partial clip (when the store exists)
check_store() {
  [ -f "$1" ] || return 0
  # killed before the first migration committed: no tables at all is fine
  [ "$(sqlite3 "$1" "SELECT count(*) FROM sqlite_master WHERE name = 'clip'" 2>&1)" = 1 ] || {
    [ "$(sqlite3 "$1" "PRAGMA integrity_check; SELECT count(*) FROM sqlite_master" 2>&1)" = "ok
0" ] && ok || bad "$2: half a schema: $(sqlite3 "$1" "SELECT count(*) FROM sqlite_master" 2>&1)"
    return 0; }
  ic=$(sqlite3 "$1" "PRAGMA integrity_check" 2>&1)
  [ "$ic" = ok ] && ok || bad "$2: integrity_check: $ic"
  p=$(partial "$1" 2>&1)
  [ "$p" = 0 ] && ok || bad "$2: $p clips with a partial feature set"
}
# delays N LO HI BASE_MS: N pseudo-random delays (s) in [LO, HI] * BASE_MS
# (Park-Miller from the seed: awk's own rand() differs between awks)
delays() {
  awk -v s="$SEED" -v k="$KILLS" -v n="$1" -v lo="$2" -v hi="$3" -v b="$4" 'BEGIN{
    x = (s * 7 + k * 104729) % 2147483646 + 1
    for (i = 0; i < n; i++) { x = (x * 16807) % 2147483647; printf "%.3f ", (lo + (hi - lo) * x / 2147483647) * b / 1000 }}'
}
KILLS=0
# kill_after DELAY CMD...: start CMD in its own process group, SIGKILL the
# whole group after DELAY s, check the store
kill_after() {
  delay=$1; shift
  KILLS=$((KILLS + 1))
  setsid "$@" >/dev/null 2>&1 &
  pid=$!
  sleep "$delay"
  kill -9 -"$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  # the leader is reaped; wait for the rest of the group (stages) to be gone
  while kill -0 -"$pid" 2>/dev/null; do sleep 0.02; done
  check_store "$STORE" "after a kill at $delay s"
  [ -z "${PG_CRASH_VERBOSE:-}" ] || echo "crash_extract: killed at $delay s: $(sqlite3 "$STORE" "SELECT count(*) FROM stage_run" 2>&1) stage runs, $(sqlite3 "$STORE" "SELECT count(*) FROM feature" 2>&1) features" >&2
}
# same_store A B WHAT: the two stores hold the same rows in every table
same_store() {
  store_dump "$1" > "$T/a.dump"; store_dump "$2" > "$T/b.dump"
  if cmp -s "$T/a.dump" "$T/b.dump"; then ok; else bad "$3: store differs: $(diff "$T/a.dump" "$T/b.dump" | head -n 8)"; fi
}

# 1. the pipeline, uninterrupted (the reference) and timed
t0=$(now_ms)
expect_ok "reference pipeline" $PL OUT="$T/ref" STORE="$T/ref/store.db"
base=$(($(now_ms) - t0))
REF=$T/ref/store.db
NMOTION=$(sqlite3 "$REF" "SELECT count(DISTINCT name) FROM feature WHERE stage = 'motion'")
NAUDIO=$(sqlite3 "$REF" "SELECT count(DISTINCT name) FROM feature WHERE stage = 'audio'")
NTEXT=$(sqlite3 "$REF" "SELECT count(DISTINCT name) FROM feature WHERE stage = 'text'")
expect_eq "reference stages" "$NMOTION $NAUDIO $NTEXT" "4 2 1"
check_store "$REF" "reference"

# 2. the pipeline killed 6 times early in each run (each run resumes the
#    last), then run to the end
STORE=$T/crash/store.db
for k in $(delays 6 0.03 0.4 "$base"); do kill_after "$k" $PL OUT="$T/crash" STORE="$STORE"; done
expect_ok "pipeline after the kills" $PL OUT="$T/crash" STORE="$STORE"
check_store "$STORE" "after the final run"
same_store "$REF" "$STORE" "pipeline killed 6 times"
expect_eq "rows compared" "$(grep -c '|' "$T/a.dump" | awk '{print ($1 > 500)}')" "1"

# 3. 2 fresh runs each killed once anywhere (5..95 %), then resumed
i=0
for k in $(delays 2 0.05 0.95 "$base"); do
  i=$((i + 1)); STORE=$T/once$i/store.db
  kill_after "$k" $PL OUT="$T/once$i" STORE="$STORE"
  expect_ok "pipeline resumed ($i)" $PL OUT="$T/once$i" STORE="$STORE"
  same_store "$REF" "$STORE" "pipeline killed once at $k s"
done

# 4. one pg-motion over every BVH (a commit per clip in one process)
BVHS=$(ls "$D"/*/*/bvh/*.bvh)
t0=$(now_ms)
expect_ok "reference pg-motion" "$BIN/pg-motion" --store "$T/mref.db" $BVHS
mbase=$(($(now_ms) - t0))
STORE=$T/mcrash.db
for k in $(delays 6 0.05 0.4 "$mbase"); do kill_after "$k" "$BIN/pg-motion" --store "$STORE" $BVHS; done
expect_ok "pg-motion after the kills" "$BIN/pg-motion" --store "$STORE" $BVHS
check_store "$STORE" "pg-motion after the final run"
q="SELECT c.name, f.name, f.rows, f.cols, f.data_hash FROM feature f JOIN clip c ON c.id = f.clip_id ORDER BY 1, 2"
expect_eq "killed pg-motion: features equal" "$(sqlite3 "$STORE" "$q" | md5sum)" "$(sqlite3 "$T/mref.db" "$q" | md5sum)"
expect_eq "killed pg-motion: joint rows equal" "$(sqlite3 "$STORE" "SELECT count(*), sum(idx) FROM joint")" "$(sqlite3 "$T/mref.db" "SELECT count(*), sum(idx) FROM joint")"
finish crash_extract
