#!/bin/sh
# Runs every benchmark program in BUILD/bench; each prints its figures.
set -u
build=${1:-build}
for b in "$build"/bench/*; do
  [ -x "$b" ] || continue
  echo "== $(basename "$b")"
  "$b" || echo "$(basename "$b"): exited $?"
done
for b in bench/*.sh; do
  [ "$(basename "$b")" = run.sh ] && continue
  [ -f "$b" ] || continue
  echo "== $(basename "$b" .sh)"
  sh "$b" "$build" || echo "$(basename "$b"): exited $?"
done
