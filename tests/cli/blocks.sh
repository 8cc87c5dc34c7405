# pg-blocks: training and inference blocks from the store, against the parity
# fixture (the parity clip as both roles of one session), skip-if-unchanged, errors.
. tests/cli/_lib.sh
S=$T/s.db
D=tests/data/parity-inputs
q() { sqlite3 "$S" "$1"; }
for r in main-agent interloctr; do
  for k in bvh wav tsv; do
    mkdir -p "$T/data/trn/$r/$k"
    cp "$D/parity_clip.$k" "$T/data/trn/$r/$k/trn_2023_v0_001_$r.$k"
  done
done
M=trn_2023_v0_001_main-agent
I=trn_2023_v0_001_interloctr

expect_ok "help" "$BIN/pg-blocks" --help
grep -q "Usage: pg-blocks" "$T/out" && ok || bad "help text"
expect_fail "no store" "expected --store" "$BIN/pg-blocks" --all
expect_fail "no clips" "expected --session NAME, --clip NAME or --all" "$BIN/pg-blocks" --store "$S"
expect_fail "bad kind" "--kind: expected train, infer or both, got 'x'" "$BIN/pg-blocks" --store "$S" --kind x --all
expect_fail "bad cut" "--cut: expected reference or split" "$BIN/pg-blocks" --store "$S" --cut y --all
expect_fail "stray argument" "unexpected argument 'foo'" "$BIN/pg-blocks" --store "$S" foo

expect_ok "register" "$BIN/pg-register" --store "$S" "$T/data"
expect_fail "unknown session" "no clips of session 'trn_2023_v0_999'" "$BIN/pg-blocks" --store "$S" --session trn_2023_v0_999
expect_fail "unknown clip" "no clip named 'nope'" "$BIN/pg-blocks" --store "$S" --clip nope
expect_fail "before pg-text" "clip $I: no phrases \\(run pg-text first\\)" \
  "$BIN/pg-blocks" --store "$S" --record-failure --session trn_2023_v0_001
expect_eq "failure recorded" "$(q "SELECT count(*) FROM stage_run WHERE stage='blocks' AND status='failed'")" "2"

expect_ok "motion" "$BIN/pg-motion" --store "$S" "$T/data/trn/main-agent/bvh/$M.bvh" "$T/data/trn/interloctr/bvh/$I.bvh"
expect_ok "text" "$BIN/pg-text" --store "$S" --vectors "$D/glove50.txt" "$T/data/trn/main-agent/tsv/$M.tsv" "$T/data/trn/interloctr/tsv/$I.tsv"
expect_ok "blocks" "$BIN/pg-blocks" --store "$S" --session trn_2023_v0_001
grep -q "clip $M: 8 training pieces (0 skipped), 9 blocks x 2 motions; 12 inference pieces" "$T/err" && ok || bad "summary: $(cat "$T/err")"

# training blocks of the main agent's audio cutting the interlocutor's motion = blocks_train.npy
blocks() { q "SELECT group_concat(r, ' ') FROM (SELECT b.piece || ',' || b.beat_start || ',' || b.beat_end || ',' || (b.beat_end - b.beat_start) || ',' || b.start_frame || ',' || b.end_frame AS r FROM block b JOIN clip c ON c.id = b.clip_id JOIN clip s ON s.id = b.source_clip_id WHERE c.name = '$1' AND s.name = '$2' AND b.kind = '$3' ORDER BY b.idx)"; }
WANT="0,1,11,10,1,11 0,11,22,11,11,22 0,22,33,11,22,33 1,1,13,12,73,85 1,13,24,11,85,96 2,3,19,16,155,171 2,19,34,15,171,186 2,34,50,16,186,202 2,50,66,16,202,218"
expect_eq "train blocks (other role's motion)" "$(blocks $I $M train)" "$WANT"
expect_eq "train blocks (own motion)" "$(blocks $M $M train)" "$WANT"
expect_eq "train pieces = split_borders.npy" \
  "$(q "SELECT group_concat(start_sample || '-' || end_sample, ' ') FROM (SELECT p.* FROM piece p JOIN clip c ON c.id = p.clip_id WHERE c.name = '$M' AND kind = 'train' ORDER BY idx)")" \
  "0-63945 105840-188893 224172-346626 410350-413066 426295-441220 463887-485937 707364-721476 830844-839362"
expect_eq "piece beats" "$(q "SELECT raw_beats || ' ' || beats || ' ' || tempo FROM piece p JOIN clip c ON c.id = p.clip_id WHERE c.name = '$M' AND kind = 'train' AND idx = 2")" \
  "[3,11,19,27,34,42,50,58,66] [3,19,34,50,66] 112.5"
# inference blocks cover the interlocutor's 600 frames once, 1..18 frames each
expect_eq "infer cover" "$(q "SELECT count(*) || ' ' || min(start_frame) || ' ' || max(end_frame) || ' ' || sum(end_frame - start_frame) || ' ' || min(end_frame - start_frame) || ' ' || max(end_frame - start_frame) FROM block WHERE kind = 'infer'")" "59 0 600 600 4 17"
expect_eq "infer contiguous" "$(q "SELECT count(*) FROM (SELECT start_frame, lag(end_frame) OVER (ORDER BY idx) AS prev FROM block WHERE kind = 'infer') WHERE prev IS NOT NULL AND prev != start_frame")" "0"
expect_eq "infer speakers alternate" "$(q "SELECT group_concat(CASE WHEN audio_clip_id = clip_id THEN 'm' ELSE 'i' END, '') FROM (SELECT * FROM piece WHERE kind = 'infer' ORDER BY idx)")" "mimimimimimi"
expect_eq "infer blocks belong to the interlocutor" "$(q "SELECT DISTINCT c.name FROM block b JOIN clip c ON c.id = b.clip_id WHERE kind = 'infer'")" "$I"

# unchanged: skipped; other options recompute; re-running replaces rows
expect_ok "again" "$BIN/pg-blocks" --store "$S" --session trn_2023_v0_001
grep -q "clip $M: up to date, skipped" "$T/err" && ok || bad "skip: $(cat "$T/err")"
before=$(q "SELECT count(*) FROM block")
expect_ok "split cut" "$BIN/pg-blocks" --store "$S" --cut split --all
expect_eq "same rows after recompute" "$(q "SELECT count(*) FROM block")" "$before"
expect_ok "train only" "$BIN/pg-blocks" --store "$S" --kind train --clip $M
expect_eq "no infer rows of the clip" "$(q "SELECT count(*) FROM block b JOIN clip s ON s.id = b.source_clip_id WHERE s.name = '$M' AND kind = 'infer'")" "0"
expect_ok "true rate" "$BIN/pg-blocks" --store "$S" --true-rate --force --session trn_2023_v0_001

# A transcript whose words lie wholly past the audio (a TSV longer than its
# WAV): its pieces are skipped and said so, not stored as ok with tempo 0.
for r in main-agent interloctr; do
  for k in bvh wav; do cp "$D/parity_clip.$k" "$T/data/trn/$r/$k/trn_2023_v0_002_$r.$k"; done
  awk -F '\t' 'BEGIN { OFS = "\t" } { $1 += 1000; $2 += 1000; print }' "$D/parity_clip.tsv" > "$T/data/trn/$r/tsv/trn_2023_v0_002_$r.tsv"
done
expect_ok "register the late session" "$BIN/pg-register" --store "$S" "$T/data"
expect_ok "text of the late session" "$BIN/pg-text" --store "$S" --vectors "$D/glove50.txt" \
  "$T/data/trn/main-agent/tsv/trn_2023_v0_002_main-agent.tsv" "$T/data/trn/interloctr/tsv/trn_2023_v0_002_interloctr.tsv"
expect_ok "motion of the late session" "$BIN/pg-motion" --store "$S" \
  "$T/data/trn/main-agent/bvh/trn_2023_v0_002_main-agent.bvh" "$T/data/trn/interloctr/bvh/trn_2023_v0_002_interloctr.bvh"
expect_ok "blocks of words past the audio" "$BIN/pg-blocks" --store "$S" --kind train --session trn_2023_v0_002
grep -Eq "clip trn_2023_v0_002_main-agent: training piece 0 \(samples [0-9]+\.\.[0-9]+\) skipped: no audio: the piece starts at sample [0-9]+, the audio ends at sample [0-9]+" "$T/err" && ok || bad "no-audio pieces said: $(head -c 600 "$T/err")"
expect_eq "no ok piece without audio" "$(q "SELECT count(*) FROM piece p JOIN clip c ON c.id = p.clip_id WHERE c.session = 'trn_2023_v0_002' AND p.kind = 'train' AND p.status = 'ok'")" "0"
finish blocks
