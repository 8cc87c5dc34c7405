# Provenance (schema 4): a stage run and a trained model record what made
# them (every field, valid JSON), re-running a stage stays a no-op, the
# provenance is in no key, an old store (schema 3) migrates, and pg-store
# info lists it.
. tests/cli/_lib.sh
S=$T/s.db
q() { sqlite3 "$S" "$1"; }
FIELDS="version compiler cflags blas kernel threads cpu guarantee"
# has_all TABLE WHERE: rows of TABLE (WHERE) lacking one of the fields
lacking() {
  w=""
  for f in $FIELDS; do w="$w OR json_extract(provenance, '\$.$f') IS NULL OR json_extract(provenance, '\$.$f') = ''"; done
  q "SELECT count(*) FROM $1 WHERE $2 AND (provenance IS NULL OR NOT json_valid(provenance) $w)"
}
"$BIN/pg-gendata" --out "$T/data" --seed 3 --sessions 2,1,1 --seconds 10 -q 2>/dev/null || bad "gendata"
expect_ok "register" "$BIN/pg-register" --store "$S" "$T/data"
expect_ok "motion" "$BIN/pg-motion" --store "$S" "$T/data"/*/*/bvh/*.bvh
expect_eq "schema version" "$(q 'PRAGMA user_version')" "$(ls schemas/[0-9]*.sql | wc -l | tr -d ' ')"
expect_eq "motion runs" "$(q "SELECT count(*) FROM stage_run WHERE stage = 'motion'")" "7"
expect_eq "every motion run has every field" "$(lacking stage_run "stage = 'motion'")" "0"
ver=$("$BIN/pg-motion" --version | sed -n 1p | sed 's/^pg-motion (phasegest) //')
expect_eq "the version --version prints" "$(q "SELECT DISTINCT json_extract(provenance, '\$.version') FROM stage_run")" "$ver"
expect_eq "extraction runs on one thread" "$(q "SELECT DISTINCT json_extract(provenance, '\$.threads') FROM stage_run")" "1"
guar=$(q "SELECT DISTINCT json_extract(provenance, '\$.guarantee') FROM stage_run")
kern=$(q "SELECT DISTINCT json_extract(provenance, '\$.kernel') FROM stage_run")
case $guar in yes|"no: "*) ok ;; *) bad "guarantee '$guar'" ;; esac
expect_eq "guarantee yes exactly on the reference kernel" "$([ "$guar" = yes ] && echo y)" "$([ "$kern" = Haswell ] && echo y)"

# a re-run is a no-op: skipped, same keys, same provenance, same rows
before=$(q "SELECT group_concat(stage || key || provenance || updated_at, ';') FROM (SELECT * FROM stage_run ORDER BY clip_id, stage)")
fh=$(q "SELECT group_concat(name || data_hash || input_hash, ';') FROM (SELECT * FROM feature ORDER BY clip_id, name)")
expect_ok "motion again" "$BIN/pg-motion" --store "$S" "$T/data"/*/*/bvh/*.bvh
expect_eq "all skipped" "$(grep -c 'up to date, skipped' "$T/err")" "7"
expect_eq "stage runs untouched" "$(q "SELECT group_concat(stage || key || provenance || updated_at, ';') FROM (SELECT * FROM stage_run ORDER BY clip_id, stage)")" "$before"
expect_eq "features untouched" "$(q "SELECT group_concat(name || data_hash || input_hash, ';') FROM (SELECT * FROM feature ORDER BY clip_id, name)")" "$fh"
# provenance is no part of the key: another provenance is still up to date
q "UPDATE stage_run SET provenance = '{\"version\":\"other\"}'"
expect_ok "motion over other provenance" "$BIN/pg-motion" --store "$S" "$T/data"/*/*/bvh/*.bvh
expect_eq "still skipped" "$(grep -c 'up to date, skipped' "$T/err")" "7"
# --force records this build's provenance again, with the same key and features
keys=$(q "SELECT group_concat(key, ';') FROM (SELECT key FROM stage_run ORDER BY clip_id, stage)")
expect_ok "motion --force" "$BIN/pg-motion" --store "$S" --force "$T/data"/*/*/bvh/*.bvh
expect_eq "forced: same keys" "$(q "SELECT group_concat(key, ';') FROM (SELECT key FROM stage_run ORDER BY clip_id, stage)")" "$keys"
expect_eq "forced: same features" "$(q "SELECT group_concat(name || data_hash || input_hash, ';') FROM (SELECT * FROM feature ORDER BY clip_id, name)")" "$fh"
expect_eq "forced: provenance again" "$(lacking stage_run 1)" "0"

# a trained model: at creation and at every checkpoint, with its threads
expect_ok "pae" "$BIN/pg-pae" train --store "$S" --name p --epochs 2 --batch 128 --max-batches 2 --threads 2 --log-every 0
expect_eq "model has every field" "$(lacking model "name = 'p'")" "0"
expect_eq "model threads" "$(q "SELECT json_extract(provenance, '\$.threads') FROM model WHERE name = 'p'")" "2"
q "UPDATE model SET provenance = NULL WHERE name = 'p'"
expect_ok "pae resumed" "$BIN/pg-pae" train --store "$S" --name p --resume --epochs 3 --threads 1
expect_eq "the checkpoint records it again" "$(q "SELECT json_extract(provenance, '\$.threads') FROM model WHERE name = 'p'")" "1"
expect_ok "phases" "$BIN/pg-phases" --store "$S" --model p --threads 2
expect_eq "phase runs: every field" "$(lacking stage_run "stage = 'phases'")" "0"
expect_eq "phase runs: their threads" "$(q "SELECT DISTINCT json_extract(provenance, '\$.threads') FROM stage_run WHERE stage = 'phases'")" "2"

# pg-store info: the distinct values with their counts
expect_ok "info" "$BIN/pg-store" info "$S"
expect_eq "info: model provenance" "$(grep -c "^provenance	model	1	{\"version\":" "$T/out")" "1"
expect_eq "info: stage_run rows" "$(grep "^provenance	stage_run	" "$T/out" | awk -F "\t" "{ n += \$3 } END { print n }")" "$(q 'SELECT count(*) FROM stage_run')"

# an old store (schema 3, as a build before provenance left it) migrates:
# its rows stay, without provenance, and its runs stay up to date
O=$T/old.db
"$BIN/pg-motion" --store "$O" "$T/data"/trn/*/bvh/*.bvh 2>/dev/null || bad "old store"
sqlite3 "$O" "ALTER TABLE stage_run DROP COLUMN provenance; ALTER TABLE model DROP COLUMN provenance; PRAGMA user_version = 3"
expect_fail "schema 3, read-only" "schema version 3; open it read-write once to migrate" "$BIN/pg-store" info "$O"
expect_ok "schema 3, a stage" "$BIN/pg-motion" --store "$O" "$T/data"/trn/*/bvh/*.bvh
expect_eq "migrated" "$(sqlite3 "$O" 'PRAGMA user_version')" "4"
expect_eq "old runs up to date" "$(grep -c 'up to date, skipped' "$T/err")" "$(sqlite3 "$O" 'SELECT count(*) FROM stage_run')"
expect_eq "old runs without provenance" "$(sqlite3 "$O" 'SELECT count(*) FROM stage_run WHERE provenance IS NOT NULL')" "0"
expect_ok "info of the migrated store" "$BIN/pg-store" info "$O"
expect_eq "info: old rows as -" "$(grep -c "^provenance	stage_run	[0-9]*	-$" "$T/out")" "1"
finish provenance
