# pg-audio: extraction into a store, skip-if-unchanged, options, errors.
. tests/cli/_lib.sh
S=$T/s.db
P=tests/data/parity-inputs/parity_clip.wav
A11=tests/data/samples/audio/a11wlk01_apollo11_44k1_mono.wav
q() { sqlite3 "$S" "$1"; }

expect_ok "help" "$BIN/pg-audio" --help
grep -q "Usage: pg-audio" "$T/out" && ok || bad "help text"
expect_fail "no store" "expected --store" "$BIN/pg-audio" "$P"
expect_fail "no files" "expected at least one audio file" "$BIN/pg-audio" --store "$S"
expect_fail "bad split" "--split: expected trn, val or tst" "$BIN/pg-audio" --store "$S" --split dev "$P"
expect_fail "bad role" "--role: expected main-agent or interloctr" "$BIN/pg-audio" --store "$S" --role me "$P"
expect_fail "clip with two files" "exactly one FILE, got 2" "$BIN/pg-audio" --store "$S" --clip x "$P" "$P"
expect_fail "unknown option" "" "$BIN/pg-audio" --store "$S" --resample "$P"

# the parity clip
expect_ok "extract" "$BIN/pg-audio" --store "$S" "$P"
expect_eq "features" "$(q "SELECT group_concat(name || ':' || rows || 'x' || cols, ' ') FROM (SELECT * FROM feature ORDER BY name)")" \
  "mfcc:601x26 onset:601x1"
expect_eq "labels" "$(q "SELECT json_extract(labels, '\$[0]') || ' ' || json_extract(labels, '\$[25]') FROM feature WHERE name='mfcc'")" "mfcc0 mfcc25"
expect_eq "onset label" "$(q "SELECT labels FROM feature WHERE name='onset'")" '["onset"]'
expect_eq "tempo" "$(q "SELECT bpm || ' ' || beats || ' ' || hop || ' ' || assumed_rate FROM tempo")" "90.0 56 1470 22050.0"
expect_eq "beats" "$(q "SELECT count(*) || ' ' || min(frame) || ' ' || max(frame) FROM beat")" "56 1 528"
expect_eq "beat time" "$(q "SELECT time_s FROM beat WHERE idx = 1")" "0.366666666666667"
expect_eq "silences" "$(q "SELECT group_concat(first_sample || '-' || last_sample, ' ') FROM (SELECT * FROM silence ORDER BY idx)")" \
  "188893-224172 413066-426295 615189-650468 839362-881999"
expect_eq "clip audio facts" "$(q "SELECT samples || ' ' || sample_rate FROM clip WHERE name='parity_clip'")" "882000 44100"
expect_eq "source" "$(q "SELECT kind || ' ' || length(hash) FROM clip_source")" "wav 16"
expect_eq "stage ok" "$(q "SELECT status || ' ' || code_version FROM stage_run WHERE stage='audio'")" "ok audio/1"
expect_eq "params" "$(q "SELECT json_extract(params, '\$.onset.assumed_rate') || ' ' || json_extract(params, '\$.mfcc.n_fft') FROM feature WHERE name='onset'")" "22050 2940"

# unchanged: skipped; forced: recomputed
expect_ok "rerun" "$BIN/pg-audio" --store "$S" "$P"
grep -q "pg-audio: clip parity_clip: up to date, skipped" "$T/err" && ok || bad "skip message: $(cat "$T/err")"
expect_ok "force" "$BIN/pg-audio" --store "$S" --force "$P"
grep -q "up to date" "$T/err" && bad "forced run skipped" || ok
expect_eq "rows replaced, not added" "$(q "SELECT (SELECT count(*) FROM beat) || ' ' || (SELECT count(*) FROM silence) || ' ' || (SELECT count(*) FROM tempo)")" "56 4 1"

# the true-rate option changes the key and the analysis rate
expect_ok "true rate" "$BIN/pg-audio" --store "$S" --true-rate "$P"
grep -q "up to date" "$T/err" && bad "--true-rate skipped" || ok
expect_eq "true-rate tempo row" "$(q "SELECT assumed_rate FROM tempo")" "44100.0"
expect_eq "true-rate params" "$(q "SELECT json_extract(params, '\$.onset.assumed_rate') FROM feature WHERE name='onset'")" "true"

# the real recording, GENEA naming, several files in one run
mkdir -p "$T/trn/interloctr/wav"
cp "$A11" "$T/trn/interloctr/wav/trn_2023_v0_002_interloctr.wav"
expect_ok "two files" "$BIN/pg-audio" --store "$S" "$P" "$T/trn/interloctr/wav/trn_2023_v0_002_interloctr.wav"
expect_eq "genea clip" "$(q "SELECT session || ' ' || split || ' ' || role || ' ' || samples FROM clip WHERE name='trn_2023_v0_002_interloctr'")" \
  "trn_2023_v0_002 trn interloctr 188893"
expect_eq "its features" "$(q "SELECT group_concat(f.rows || 'x' || f.cols, ' ') FROM feature f JOIN clip c ON c.id = f.clip_id WHERE c.name='trn_2023_v0_002_interloctr' ORDER BY f.name")" \
  "129x26 129x1"
expect_ok "named clip" "$BIN/pg-audio" --store "$S" --clip mine --split val --role main-agent "$A11"
expect_eq "named clip row" "$(q "SELECT split || ' ' || role FROM clip WHERE name='mine'")" "val main-agent"

# bad inputs: a clear message naming the file, nothing written, others still done
printf 'not audio at all\n' > "$T/text.wav"
: > "$T/empty.wav"
before=$(q "SELECT count(*) FROM feature")
expect_fail "text as wav" "pg-audio: .*text.wav: not an audio file libsndfile can read" "$BIN/pg-audio" --store "$S" "$T/text.wav"
expect_fail "empty file" "empty.wav: empty file \\(0 bytes\\)" "$BIN/pg-audio" --store "$S" "$T/empty.wav"
expect_fail "missing file" "nope.wav: cannot read: expected an audio file" "$BIN/pg-audio" --store "$S" "$T/nope.wav"
expect_eq "nothing written" "$(q "SELECT count(*) FROM feature")" "$before"
expect_fail "recorded failure" "not an audio file" "$BIN/pg-audio" --store "$S" --record-failure "$T/text.wav"
expect_eq "failure row" "$(q "SELECT s.status FROM stage_run s JOIN clip c ON c.id = s.clip_id WHERE c.name='text'")" "failed"
expect_fail "bad then good: exit 1" "text.wav" "$BIN/pg-audio" --store "$S" --force "$T/text.wav" "$A11"
expect_eq "the good one still done" "$(q "SELECT s.status FROM stage_run s JOIN clip c ON c.id = s.clip_id WHERE c.name='a11wlk01_apollo11_44k1_mono'")" "ok"

finish audio
