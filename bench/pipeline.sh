#!/bin/sh
# Whole-pipeline benchmark on the built-in dataset: wall time and clips/s
# with -j1 and -j2, and the no-op re-run. Figures only, never asserted.
# Usage: bench/pipeline.sh BUILD
set -u
build=${1:-build}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
now() { date +%s.%N; }
P="make --no-print-directory -f pipeline.mk BUILD=$build BUILTIN=1"
# Generate the data once, outside the timings.
"$build/bin/pg-gendata" --out "$tmp/data" --seed 1 --quiet 2>/dev/null || "$build/bin/pg-gendata" --out "$tmp/data" --seed 1 2>/dev/null
clips=$(ls "$tmp"/data/*/*/wav/*.wav | wc -l)
for j in 1 2; do
  t0=$(now)
  $P DATA="$tmp/data" VECTORS="$tmp/data/glove.synth.50d.txt" OUT="$tmp/o$j" -j$j >/dev/null 2>&1 || { echo "pipeline -j$j failed"; exit 1; }
  t1=$(now)
  awk -v a="$t0" -v b="$t1" -v n="$clips" -v j="$j" 'BEGIN { printf "pipeline -j%d: %.2f s wall for %d clips (%.1f clips/s)\n", j, b - a, n, n / (b - a) }'
done
t0=$(now)
$P DATA="$tmp/data" VECTORS="$tmp/data/glove.synth.50d.txt" OUT="$tmp/o2" -j2 >/dev/null 2>&1
t1=$(now)
awk -v a="$t0" -v b="$t1" 'BEGIN { printf "pipeline no-op re-run: %.3f s wall\n", b - a }'
