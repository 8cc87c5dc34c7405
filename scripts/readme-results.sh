#!/bin/sh
# Writes the README's results block from a demo run, so that the figures in
# the README are the ones `make demo` printed on this machine:
#   readme-results.sh METRICS.txt STORE PG-STORE README.md
# METRICS.txt is pg-metrics' report of the val session; STORE the demo's
# store, whose models' provenance (read with the pg-store program given)
# says what the figures depend on. The block between the two markers is
# replaced; the rest of README.md is left as it is. Prints whether the
# block changed.
set -eu
metrics=$1; store=$2; pgstore=$3; readme=$4
# the generator's provenance: the most common model provenance of the store
json=$("$pgstore" info "$store" | awk -F '\t' '$1 == "provenance" && $2 == "model" && $4 != "-" { print $4; exit }')
field() { printf '%s' "$json" | sed -n "s/.*\"$1\":\"\([^\"]*\)\".*/\1/p"; }
blas=$(field blas | awk '{ print $1, $2 }')
kernel=$(field kernel)
guarantee=$(field guarantee)
[ -n "$json" ] && [ -n "$kernel" ] || { echo "readme-results: $store's models carry no provenance" >&2; exit 1; }
if [ "$guarantee" = yes ]; then
  prov="$blas running its $kernel kernel, the reference one: the same bytes
on any x86-64 machine with AVX2 and FMA, whatever --threads and make -jN (docs/reproducibility.md)"
else
  prov="$blas running its $kernel kernel, which is not the reference
kernel ($guarantee): other machines get other figures (docs/reproducibility.md)"
fi
begin='<!-- results: written by `make demo` (scripts/readme-results.sh); do not edit by hand -->'
end='<!-- results: end -->'
grep -qF "$begin" "$readme" && grep -qF "$end" "$readme" || { echo "readme-results: $readme has no results markers" >&2; exit 1; }
block=$(awk -v prov="$prov" '
  $1 == "generated" && NF >= 8 && !g { g = 1; gf = $3; ga = $4; gj = $5; gs = $6; gc = $2 }
  $1 == "natural" && NF >= 7 && !n { n = 1; nf = $3; na = $4; nj = $5; ns = $6 }
  /^pooled Hellinger distance/ { ph = $NF }
  /^mean per-joint Hellinger distance/ { for (i = 1; i <= NF; i++) if ($i == "clips):") pj = $(i + 1) }
  END {
    if (!g || !n || ph == "") { print "readme-results: the metrics report lacks the generated or natural rows" > "/dev/stderr"; exit 1 }
    sub(/_main-agent$/, "", gc)
    printf "| %s | frames | acceleration (cm/s²) | jerk (cm/s³) | speed (cm/s) |\n|---|---|---|---|---|\n", gc
    printf "| generated | %d | %.1f | %.0f | %.2f |\n", gf, ga, gj, gs
    printf "| natural | %d | %.1f | %.0f | %.2f |\n\n", nf, na, nj, ns
    printf "Hellinger distance of the speed histograms, generated vs natural: %.3f (all joints summed, as\n", ph
    printf "the GENEA scripts), %.3f per joint on average. After this short training the generated motion\n", pj
    printf "moves %.1f× as fast as the natural one and is %.1f× as jerky.\n", gs / ns, gj / nj
    printf "These figures depend on %s.\n", prov
  }' "$metrics")
tmp=$(mktemp)
awk -v b="$begin" -v e="$end" -v blk="$block" '
  index($0, b) == 1 { print; print blk; skip = 1; next }
  index($0, e) == 1 { skip = 0 }
  !skip { print }' "$readme" > "$tmp"
if cmp -s "$tmp" "$readme"; then
  echo "readme-results: $readme's results are the ones measured (unchanged)"
  rm -f "$tmp"
else
  cat "$tmp" > "$readme"; rm -f "$tmp"
  echo "readme-results: $readme's results block rewritten from $metrics"
fi
