# The README's results block is written by `make demo` from the run's own
# metrics and its models' provenance (scripts/readme-results.sh): the block
# exists, the script rewrites exactly it from a metrics report, says when
# nothing changed, and names the kernel the figures depend on.
. tests/cli/_lib.sh
R=$T/README.md
grep -q '^<!-- results: written by `make demo`' README.md && grep -q '^<!-- results: end -->' README.md && ok ||
  bad "README.md lacks the results markers"
S=$T/s.db
expect_ok "store" "$BIN/pg-store" init "$S"
sqlite3 "$S" "INSERT INTO model(name, kind, config, provenance) VALUES ('moe', 'moe', '{}',
  '{\"version\":\"x\",\"blas\":\"OpenBLAS 0.3.21 DYNAMIC_ARCH\",\"kernel\":\"Haswell\",\"threads\":2,\"guarantee\":\"yes\"}')"
printf 'intro\n<!-- results: written by `make demo` (scripts/readme-results.sh); do not edit by hand -->\nold\n<!-- results: end -->\nafter\n' > "$R"
expect_ok "rewrite" sh scripts/readme-results.sh tests/data/readme/metrics.txt "$S" "$BIN/pg-store" "$R"
grep -q "rewritten" "$T/out" && ok || bad "rewrite not said: $(cat "$T/out")"
expect_eq "the block" "$(sed -n '3,5p' "$R")" "| val_2023_v0_000 | frames | acceleration (cm/s²) | jerk (cm/s³) | speed (cm/s) |
|---|---|---|---|---|
| generated | 901 | 85.9 | 1890 | 7.07 |"
grep -q "0.518 (all joints summed" "$R" && ok || bad "pooled Hellinger"
grep -q "OpenBLAS 0.3.21 running its Haswell kernel, the reference one" "$R" && ok || bad "provenance sentence"
expect_eq "the rest kept" "$(head -n 1 "$R") $(tail -n 1 "$R")" "intro after"
expect_ok "again" sh scripts/readme-results.sh tests/data/readme/metrics.txt "$S" "$BIN/pg-store" "$R"
grep -q "unchanged" "$T/out" && ok || bad "no-op not said: $(cat "$T/out")"
sqlite3 "$S" "UPDATE model SET provenance = json_set(provenance, '$.kernel', 'SkylakeX', '$.guarantee', 'no: OpenBLAS runs SkylakeX')"
expect_ok "another kernel" sh scripts/readme-results.sh tests/data/readme/metrics.txt "$S" "$BIN/pg-store" "$R"
grep -q "SkylakeX kernel, which is not the reference" "$R" && ok || bad "non-reference kernel not said"
finish readme
