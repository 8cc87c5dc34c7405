#!/bin/sh
# Runs every test program in BUILD/tests and every shell test in tests/cli,
# then prints the closing line "N passed, N failed". Exit 1 on any failure
# (a failed assertion, a crash, or a program that printed no tally).
# Usage: tests/run.sh BUILD [NAME-FILTER]
set -u
build=${1:-build}
filter=${2:-}
export PG_BIN="$build/bin"
export PG_QUIET=${PG_QUIET:-1}
passed=0; failed=0; broken=""
log=$(mktemp)
run_one() {
  name=$1; shift
  case "$name" in *"$filter"*) ;; *) return ;; esac
  "$@" >"$log" 2>&1
  rc=$?
  cat "$log"
  line=$(grep -E '^[A-Za-z0-9_./-]+: [0-9]+ passed, [0-9]+ failed$' "$log" | tail -n 1)
  if [ -z "$line" ]; then
    echo "$name: no tally (exit $rc)"; failed=$((failed + 1)); broken="$broken $name"; return
  fi
  p=$(echo "$line" | sed -E 's/.*: ([0-9]+) passed, ([0-9]+) failed/\1/')
  f=$(echo "$line" | sed -E 's/.*: ([0-9]+) passed, ([0-9]+) failed/\2/')
  passed=$((passed + p)); failed=$((failed + f))
  if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then
    echo "$name: exited $rc"; failed=$((failed + 1)); broken="$broken $name"
  elif [ "$f" -ne 0 ]; then
    broken="$broken $name"
  fi
}
for t in "$build"/tests/test_*; do
  [ -x "$t" ] || continue
  run_one "$(basename "$t")" "$t"
done
for t in tests/cli/[!_]*.sh; do
  [ -f "$t" ] || continue
  run_one "$(basename "$t" .sh)" sh "$t" "$build"
done
rm -f "$log"
[ -n "$broken" ] && echo "failing:$broken"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
