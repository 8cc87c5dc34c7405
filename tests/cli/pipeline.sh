# pipeline.mk end to end on a small built-in dataset: incremental re-runs,
# -j2 equals -j1, failure handling.
. tests/cli/_lib.sh
BUILD=$(dirname "$BIN")
P="make --no-print-directory -f pipeline.mk BUILD=$BUILD GEN_OPTS=--seconds=8"
# A token PAE (the stages after motion must run, not train for minutes).
export PAE_OPTS="--epochs 1 --batch 128 --max-batches 2 --log-every 0"
# and a token VQ-VAE
export VQVAE_OPTS="--epochs 1 --batch 64 --hidden 16 --codes 64 --max-batches 2 --threads 1 --log-every 0"
# and a token motion generator
export MOE_OPTS="--epochs 1 --batch 64 --hidden 16 --enc-width 8 --gating-hidden 8 --max-batches 2 --threads 1 --log-every 0"
hashes() { sqlite3 "$1" "SELECT c.name, f.name, f.data_hash FROM feature f JOIN clip c ON c.id = f.clip_id ORDER BY 1, 2"; }
rows() { sqlite3 "$1" "SELECT (SELECT count(*) FROM word), (SELECT count(*) FROM phrase), (SELECT count(*) FROM beat), (SELECT count(*) FROM silence), (SELECT count(*) FROM piece), (SELECT count(*) FROM block), (SELECT count(*) FROM joint)"; }
stage_cmds() { grep -cE "^$BIN/pg-(motion|audio|text|blocks) " "$1"; }

A=$T/a
expect_ok "pipeline -j2" $P OUT="$A" -j2
S=$A/store.db
D=$A/builtin-data
expect_eq "integrity" "$(sqlite3 "$S" 'PRAGMA integrity_check')" "ok"
nclips=$(sqlite3 "$S" "SELECT count(*) FROM clip")
expect_eq "clips registered" "$nclips" "12"
expect_eq "every clip with audio has mfcc" "$(sqlite3 "$S" "SELECT count(*) FROM clip c WHERE c.samples > 0 AND NOT EXISTS (SELECT 1 FROM feature f WHERE f.clip_id = c.id AND f.name = 'mfcc')")" "0"
expect_eq "motion clips (tst has no main-agent BVH)" "$(sqlite3 "$S" "SELECT count(DISTINCT clip_id) FROM feature WHERE name = 'rot6d'")" "11"
expect_eq "every stage ok" "$(sqlite3 "$S" "SELECT group_concat(stage || '=' || clips, ' ') FROM (SELECT * FROM stage_status ORDER BY stage)")" \
  "audio=12 blocks=12 codes=6 motion=11 phases=11 text=12"
expect_eq "generated BVH (tst and val) and metrics" "$(cd "$A" && ls generated generated-val metrics.txt | tr '\n' ' ')" \
  "metrics.txt  generated: tst_2023_v0_000_main-agent.bvh  generated-val: val_2023_v0_000_main-agent.bvh "
grep -q "^pipeline: generated BVH files:" "$T/out" && ok || bad "the run does not name the BVH files it wrote"

# Nothing changed: no stage runs.
expect_ok "no-op re-run" $P OUT="$A" -j2
expect_eq "no-op runs no stage" "$(stage_cmds "$T/out")" "0"

# Touching one WAV re-runs only its audio stage, its session's blocks and the
# main agent's codes; the content is the same, so all say up to date (the
# VQ-VAE's training key is unchanged: no training run).
W=$D/trn/main-agent/wav/trn_2023_v0_001_main-agent.wav
sleep 1; touch "$W"
expect_ok "after touch" $P OUT="$A" -j2
expect_eq "touch: commands" "$(grep -E "^$BIN/pg-" "$T/out" | sed -E 's/ .*(trn_2023_v0_001[a-z_-]*).*/ \1/' | sort | tr '\n' ';')" \
  "$BIN/pg-audio trn_2023_v0_001_main-agent;$BIN/pg-blocks trn_2023_v0_001;$BIN/pg-codes trn_2023_v0_001_main-agent;"
grep -q "trn_2023_v0_001_main-agent: up to date, skipped" "$T/err" && ok || bad "unchanged content was recomputed"

# Changing some samples recomputes that clip's audio features and its blocks only.
before=$(hashes "$S")
head -c 4000 /dev/zero | tr '\0' '@' | dd of="$W" bs=1 seek=200000 conv=notrunc 2>/dev/null
expect_ok "after edit" $P OUT="$A" -j2
changed=$(hashes "$S" | diff - "$(printf '%s\n' "$before" > "$T/h0"; echo "$T/h0")" | grep '^<' | cut -d'|' -f1,2 | sort -u | tr '\n' ' ')
expect_eq "edit: changed features" "$changed" "< trn_2023_v0_001_main-agent|mfcc < trn_2023_v0_001_main-agent|onset "

# A stage option changes every clip's run of that stage.
expect_ok "new audio option" $P OUT="$A" AUDIO_OPTS=--true-rate -j2
expect_eq "option: audio runs for every clip" "$(grep -cE "^$BIN/pg-audio " "$T/out")" "12"
expect_eq "option: motion untouched" "$(grep -cE "^$BIN/pg-motion " "$T/out")" "0"

# -j1 and -j2 build the same store.
B=$T/b; C=$T/c
expect_ok "pipeline -j1" $P OUT="$B" -j1
expect_ok "pipeline -j2 again" $P OUT="$C" -j2
expect_eq "-j1 and -j2 features equal" "$(hashes "$B/store.db" | md5sum)" "$(hashes "$C/store.db" | md5sum)"
expect_eq "-j1 and -j2 rows equal" "$(rows "$B/store.db")" "$(rows "$C/store.db")"
grep -q "database is locked" "$T/err" && bad "database is locked under -j2" || ok

# A broken clip stops the run with its error ...
F=$C/builtin-data/val/interloctr/bvh/val_2023_v0_000_interloctr.bvh
head -c 5000 "$F" > "$F.cut" && mv "$F.cut" "$F"
expect_fail "broken BVH stops the run" "pg-motion: .*val_2023_v0_000_interloctr.bvh:[0-9]+: " $P OUT="$C" -j2
# ... or, with KEEP_GOING=1 and -k, is recorded as failed while the rest go on.
touch "$C/builtin-data/trn/interloctr/bvh/trn_2023_v0_000_interloctr.bvh"
$P OUT="$C" -k KEEP_GOING=1 -j2 >"$T/out" 2>"$T/err"
expect_eq "failure recorded" "$(sqlite3 "$C/store.db" "SELECT clip || ':' || stage FROM failed_run")" "val_2023_v0_000_interloctr:motion"
grep -q "trn_2023_v0_000_interloctr: up to date, skipped" "$T/err" && ok || bad "other clips did not go on"
expect_eq "integrity after failures" "$(sqlite3 "$C/store.db" 'PRAGMA integrity_check')" "ok"
finish pipeline
