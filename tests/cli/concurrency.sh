# Concurrency: many writers on one store. Six pg-motion processes over the
# same clips in different orders, repeatedly and forced (every run writes), a
# writer holding the lock for two seconds, and the whole pipeline under
# make -j6. No process may fail or report "database is locked", and the
# store must equal, row for row, what one writer makes.
. tests/cli/_lib.sh
. tests/cli/_dump.sh
BUILD=$(dirname "$BIN")
SECONDS_BUDGET=${PG_CONCURRENCY_SECONDS:-8}
D=$T/data
"$BIN/pg-gendata" --out "$D" --sessions 8,2,2 --seconds 4 --quiet 2>/dev/null || bad "pg-gendata"
BVHS=$(ls "$D"/*/*/bvh/*.bvh)
NB=$(echo "$BVHS" | wc -l)
# the clips' files in a rotated order (each writer starts elsewhere)
rotated() { echo "$BVHS" | awk -v k="$1" -v n="$NB" '{a[NR-1]=$0} END{for(i=0;i<n;i++) print a[(i+k*3)%n]}'; }

# one writer: the reference
expect_ok "one writer" "$BIN/pg-motion" --store "$T/ref.db" $BVHS
store_dump "$T/ref.db" > "$T/ref.dump"

# six writers, same clips, rotated orders, forced, for SECONDS_BUDGET s
S=$T/s.db
"$BIN/pg-store" init "$S" 2>/dev/null
end=$(($(date +%s) + SECONDS_BUDGET))
round=0; runs=0; fails=0
while [ "$(date +%s)" -lt "$end" ]; do
  round=$((round + 1)); pids=""
  for w in 1 2 3 4 5 6; do
    "$BIN/pg-motion" --store "$S" --force $(rotated $((w + round))) >/dev/null 2>"$T/w$w.$round.err" &
    pids="$pids $!"
  done
  for p in $pids; do wait "$p" || fails=$((fails + 1)); runs=$((runs + 1)); done
done
echo "concurrency: $round rounds, $runs writer processes, $((runs * NB)) clip writes in ${SECONDS_BUDGET} s"
expect_eq "writers that failed" "$fails" "0"
expect_eq "'database is locked' or busy messages" "$(cat "$T"/w*.err | grep -ciE 'locked|busy')" "0"
expect_eq "integrity" "$(sqlite3 "$S" "PRAGMA integrity_check")" "ok"
expect_eq "one clip row per file" "$(sqlite3 "$S" "SELECT count(*), count(DISTINCT name) FROM clip")" "$NB|$NB"
expect_eq "four features per clip" "$(sqlite3 "$S" "SELECT count(*) FROM (SELECT clip_id FROM feature GROUP BY clip_id HAVING count(*) = 4)")" "$NB"
store_dump "$S" > "$T/s.dump"
if cmp -s "$T/ref.dump" "$T/s.dump"; then ok; else bad "six writers: store differs from one writer's: $(diff "$T/ref.dump" "$T/s.dump" | head -n 6)"; fi

# a writer holding the lock for 2 s: the others wait for it, then succeed
printf 'BEGIN IMMEDIATE;\nUPDATE clip SET frames = frames;\n.shell sleep 2\nCOMMIT;\n' | sqlite3 "$S" >/dev/null &
holder=$!
sleep 0.5
t0=$(date +%s%3N)
expect_ok "writer behind a held lock" "$BIN/pg-motion" --store "$S" --force $(rotated 0 | head -n 3)
waited=$(($(date +%s%3N) - t0))
wait "$holder"
grep -qiE 'locked|busy' "$T/err" && bad "lock holder: $(cat "$T/err")" || ok
echo "concurrency: a writer waited $waited ms for the lock holder"
expect_eq "the writer did wait for the lock (>= 1 s)" "$([ "$waited" -ge 1000 ] && echo yes)" "yes"

# the pipeline under make -j6 equals -j1
# the extraction stages only (training has its own tests)
PL="make --no-print-directory -f pipeline.mk BUILD=$BUILD BIN=$BIN DATA=$D VECTORS=$D/glove.synth.50d.txt motion audio text blocks"
expect_ok "pipeline -j1" $PL OUT="$T/p1" STORE="$T/p1/store.db" -j1
expect_ok "pipeline -j6" $PL OUT="$T/p6" STORE="$T/p6/store.db" -j6
grep -ciE 'locked|busy' "$T/err" | grep -q '^0$' && ok || bad "pipeline -j6: $(grep -iE 'locked|busy' "$T/err" | head -n 3)"
store_dump "$T/p1/store.db" > "$T/p1.dump"; store_dump "$T/p6/store.db" > "$T/p6.dump"
if cmp -s "$T/p1.dump" "$T/p6.dump"; then ok; else bad "pipeline -j6 differs from -j1: $(diff "$T/p1.dump" "$T/p6.dump" | head -n 6)"; fi
finish concurrency
