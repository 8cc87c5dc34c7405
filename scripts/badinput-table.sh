#!/bin/sh
# Prints the bad-input matrix of docs/reliability.md: runs every
# tests/cli/badinput_*.sh with PG_MATRIX set, so each row shows the message
# and exit code actually observed. Usage: sh scripts/badinput-table.sh [BUILD]
set -eu
build=${1:-build}
out=$(mktemp)
for t in tests/cli/badinput_*.sh; do
  PG_BIN="$build/bin" PG_QUIET=1 PG_MATRIX="$out" sh "$t" "$build" >/dev/null 2>&1 || echo "warning: $t has failures" >&2
done
cat "$out"
rm -f "$out"
