# pg-register: sessions from metadata.csv and clips from the layout.
. tests/cli/_lib.sh
D=$T/data
for split in trn val tst; do
  for role in main-agent interloctr; do
    for kind in bvh wav tsv; do
      [ "$split/$role/$kind" = "tst/main-agent/bvh" ] && continue
      mkdir -p "$D/$split/$role/$kind"
      touch "$D/$split/$role/$kind/${split}_2023_v0_000_$role.$kind"
    done
  done
  printf 'prefix,main-agent_id,interloctr_id\n%s_2023_v0_000,1,2\n' "$split" > "$D/$split/metadata.csv"
done
touch "$D/trn/main-agent/bvh/stray_name.bvh"
S=$T/s.db
expect_ok "help" "$BIN/pg-register" --help
expect_ok "register" "$BIN/pg-register" --store "$S" "$D"
expect_eq "clips" "$(sqlite3 "$S" 'SELECT count(*) FROM clip')" "6"
expect_eq "sessions" "$(sqlite3 "$S" 'SELECT group_concat(name || ":" || split, " ") FROM (SELECT * FROM session ORDER BY name)')" \
  "trn_2023_v0_000:trn tst_2023_v0_000:tst val_2023_v0_000:val"
expect_eq "sources" "$(sqlite3 "$S" 'SELECT count(*) FROM clip_source')" "17"
grep -q "stray_name.bvh: name does not follow" "$T/err" && ok || bad "stray file not reported"
expect_ok "re-register is idempotent" "$BIN/pg-register" --store "$S" "$D"
expect_eq "clips again" "$(sqlite3 "$S" 'SELECT count(*) FROM clip')" "6"
expect_fail "not a folder" "expected a dataset folder" "$BIN/pg-register" --store "$S" "$T/none"
expect_fail "bad split" "expected trn, val or tst" "$BIN/pg-register" --store "$S" --split xyz "$D"
printf 'prefix,a\nx,1,2\n' > "$D/val/metadata.csv"
before=$(sqlite3 "$S" 'SELECT count(*) FROM session')
expect_fail "bad metadata" "metadata.csv:2: expected at most 2 fields" "$BIN/pg-register" --store "$S" "$D"
expect_eq "store unchanged" "$(sqlite3 "$S" 'SELECT count(*) FROM session')" "$before"
finish register
