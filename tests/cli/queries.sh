# Every SQL query in docs/queries.md runs without error against the store
# the pipeline builds from the built-in dataset, and the questions the page
# promises an answer to return rows.
. tests/cli/_lib.sh
BUILD=$(dirname "$BIN")
OUT=$T/out
if ! make --no-print-directory -f pipeline.mk BUILD="$BUILD" OUT="$OUT" GEN_OPTS="--seconds 12" -j2 >"$T/pipe.log" 2>&1; then
  bad "pipeline failed: $(tail -n 5 "$T/pipe.log")"
  finish queries; exit 1
fi
S=$OUT/store.db
"$BIN/pg-dataset" stats --store "$S" --feature velocities --split trn 2>/dev/null || bad "stats"
# Extract ```sql blocks into one file each.
awk -v dir="$T" '/^```sql$/ {n++; f=sprintf("%s/q%02d.sql", dir, n); inb=1; next}
                 /^```$/ {inb=0; next} inb {print > f}' docs/queries.md
nq=$(ls "$T"/q*.sql | wc -l)
[ "$nq" -ge 10 ] && ok || bad "only $nq queries in docs/queries.md"
# Queries whose answer may legitimately be empty on a clean default run.
may_be_empty="q08 q11 q13"
for q in "$T"/q*.sql; do
  name=$(basename "$q" .sql)
  if ! sqlite3 -bail "$S" < "$q" > "$T/res" 2> "$T/qerr"; then
    bad "$name failed: $(cat "$T/qerr")"; continue
  fi
  if [ -s "$T/qerr" ]; then bad "$name printed errors: $(cat "$T/qerr")"; continue; fi
  case " $may_be_empty " in *" $name "*) ok; continue ;; esac
  [ -s "$T/res" ] && ok || bad "$name returned no rows: $(head -c 200 "$q")"
done
# Question 5's promise: inference blocks cover every motion frame once.
sqlite3 "$S" "SELECT b.clip, sum(b.frames), c.frames FROM block_length b JOIN clip_overview c ON c.clip = b.clip WHERE b.kind = 'infer' GROUP BY b.clip" |
  awk -F'|' '$2 != $3 {bad=1} END {exit bad}' && ok || bad "inference blocks do not cover every frame once"
# Question 8's promise: a non-default run shows up.
f=$(ls "$OUT"/builtin-data/trn/main-agent/bvh/*.bvh | head -n 1)
"$BIN/pg-motion" --store "$S" --smooth-cutoff 4 "$f" 2>/dev/null
expect_eq "non-default features listed" "$(sqlite3 "$S" "SELECT count(*) FROM feature_nondefault")" "4"
finish queries
