# pg-metrics: GENEA objective metrics of generated vs natural BVH files: table, JSON, store
# rows, pairing, time-scaled copies, and bad inputs (exit 1, nothing stored).
. tests/cli/_lib.sh
P=tests/data/parity-inputs/parity_clip.bvh
S=$T/m.db
q() { sqlite3 "$S" "$1"; }
# jget FILE PATH: a value of a JSON file (sqlite3's JSON functions)
jget() { sqlite3 :memory: "SELECT json_extract(readfile('$1'), '$2')"; }
# col CLIP COLUMN: a column of a clip's row in the table ($T/out)
col() { awk -v c="$1" -v k="$2" '$1 == "kind" { for (i = 1; i <= NF; i++) h[$i] = i } \
  ($1 == "generated" || $1 == "natural") && $2 == c { print $(h[k]); exit }' "$T/out"; }
# lt A B: A < B numerically
lt() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 < b + 0) }'; }

# frames of the parity clip: slowed down 2x by linear interpolation, and each frame doubled
awk '$1 == "Frames:" { next } !m && $1 == "Frame" && $2 == "Time:" { m = 1; ft = $0; next } !m { print; next }
  { n++; for (i = 1; i <= NF; i++) v[n, i] = $i; nf = NF }
  END { print "Frames: " (2 * n - 1); print ft
        for (t = 1; t <= n; t++) { l = v[t, 1]; for (i = 2; i <= nf; i++) l = l " " v[t, i]; print l
          if (t < n) { l = (v[t, 1] + v[t + 1, 1]) / 2
                       for (i = 2; i <= nf; i++) l = l " " (v[t, i] + v[t + 1, i]) / 2; print l } } }' \
  "$P" > "$T/slow.bvh"
awk '$1 == "Frames:" { next } !m && $1 == "Frame" && $2 == "Time:" { m = 1; ft = $0; next } !m { print; next }
  { n++; l[n] = $0 } END { print "Frames: " (2 * n); print ft; for (t = 1; t <= n; t++) { print l[t]; print l[t] } }' \
  "$P" > "$T/doubled.bvh"

# ---- usage ----
expect_ok "help" "$BIN/pg-metrics" --help
grep -q "Usage: pg-metrics" "$T/out" && ok || bad "help text"
expect_exit "no files" 2 "expected at least one generated BVH" "$BIN/pg-metrics"
expect_exit "natural only" 2 "expected at least one generated BVH" "$BIN/pg-metrics" --natural "$P"
expect_exit "store without name" 2 "--store needs --name RUN" "$BIN/pg-metrics" --store "$S" "$P"
expect_exit "name without store" 2 "--name needs --store" "$BIN/pg-metrics" --name r "$P"
expect_exit "bad bin width" 2 "--bin-width: expected a positive number of cm/s, got '0'" \
  "$BIN/pg-metrics" --bin-width 0 "$P"
expect_exit "bad fps" 2 "--fps: expected a positive frame rate, got 'fast'" "$BIN/pg-metrics" --fps fast "$P"
expect_exit "max below width" 2 "histogram maximum speed 0.5: expected a number of cm/s >= the bin width 1" \
  "$BIN/pg-metrics" --bin-width 1 --max-speed 0.5 "$P"
expect_exit "bad pairing" 2 "--pair-by: expected name or order, got 'luck'" "$BIN/pg-metrics" --pair-by luck "$P"
expect_exit "histograms without store" 2 "--no-histograms is about the store" \
  "$BIN/pg-metrics" --no-histograms "$P"
expect_exit "unknown option" 2 "" "$BIN/pg-metrics" --frobnicate "$P"

# ---- a clip against itself: Hellinger 0 everywhere ----
expect_ok "self" "$BIN/pg-metrics" "$P" --natural "$P"
expect_eq "self frames" "$(col parity_clip frames)" "600"
expect_eq "self hellinger" "$(col parity_clip hellinger)" "0"
expect_eq "self pair" "$(col parity_clip pair)" "parity_clip"
expect_eq "self pair hellinger" "$(col parity_clip pair_hellinger)" "0"
grep -q "^pooled Hellinger distance, generated vs natural speed histograms (all joints summed): 0$" "$T/out" \
  && ok || bad "pooled Hellinger of a clip with itself: $(grep pooled "$T/out")"
grep -q "^# 26 joints (J26), 30 fps" "$T/out" && ok || bad "J26 header: $(head -1 "$T/out")"
grep -q "0.77%) are above 49 cm/s and left out" "$T/err" && ok || bad "dropped-speed note: $(cat "$T/err")"
acc=$(col parity_clip acceleration); jerk=$(col parity_clip jerk)
expect_eq "parity acceleration (same as test_metrics)" "$acc" "21.0179"
expect_eq "parity jerk" "$jerk" "349.301"

# ---- time-scaled copies: slow motion has lower acceleration; doubled frames jerk more ----
expect_ok "scaled" "$BIN/pg-metrics" "$T/slow.bvh" "$T/doubled.bvh" --natural "$P"
a_slow=$(col slow acceleration); j_dbl=$(col doubled jerk)
lt "$a_slow" "$(awk -v a="$acc" 'BEGIN { print a / 2 }')" && ok || bad "slow acceleration $a_slow not below half of $acc"
lt "$jerk" "$j_dbl" && ok || bad "doubled jerk $j_dbl not above $jerk"
expect_eq "slow frames" "$(col slow frames)" "1199"
h_slow=$(col slow hellinger)
lt 0 "$h_slow" && ok || bad "slow hellinger $h_slow should be > 0"
expect_eq "unpaired" "$(col slow pair)" "-"

# ---- the built-in dataset: pairing by session, different clips differ ----
"$BIN/pg-gendata" --out "$T/d" --seconds 4 --sessions 2,0,0 --quiet 2>/dev/null || bad "gendata"
N=$T/d/trn/main-agent/bvh
mkdir -p "$T/gen"
cp "$N/trn_2023_v0_000_main-agent.bvh" "$T/gen/trn_2023_v0_000.bvh"   # a session name: pairs by session
cp "$T/d/trn/interloctr/bvh/trn_2023_v0_001_interloctr.bvh" "$T/gen/"  # the only clip of its session
expect_ok "folders" "$BIN/pg-metrics" "$T/gen" --natural "$N"
expect_eq "paired by session" "$(col trn_2023_v0_000 pair)" "trn_2023_v0_000_main-agent"
expect_eq "identical motion, pair 0" "$(col trn_2023_v0_000 pair_hellinger)" "0"
expect_eq "only session clip" "$(col trn_2023_v0_001_interloctr pair)" "trn_2023_v0_001_main-agent"
h=$(col trn_2023_v0_001_interloctr pair_hellinger)
lt 0 "$h" && ok || bad "a different clip: Hellinger $h should be > 0"
lt "$h" 1 && ok || bad "Hellinger $h should be < 1"
expect_ok "by order" "$BIN/pg-metrics" --pair-by order "$T/gen/trn_2023_v0_001_interloctr.bvh" "$T/gen/trn_2023_v0_000.bvh" \
  --natural "$N/trn_2023_v0_000_main-agent.bvh" "$N/trn_2023_v0_001_main-agent.bvh"
expect_eq "order pairs the first with the first" "$(col trn_2023_v0_001_interloctr pair)" "trn_2023_v0_000_main-agent"
expect_ok "generated only" "$BIN/pg-metrics" "$T/gen"
expect_eq "no natural: no hellinger" "$(col trn_2023_v0_000 hellinger)" "-"
grep -q "pooled Hellinger" "$T/out" && bad "pooled Hellinger without natural motion" || ok

# ---- joint sets ----
expect_ok "all joints" "$BIN/pg-metrics" --joints all "$P"
grep -q "^# 83 joints (all)" "$T/out" && ok || bad "all: $(head -1 "$T/out")"
printf '# hands only\nb_r_wrist\tb_l_wrist\n' > "$T/hands.txt"
expect_ok "joints list" "$BIN/pg-metrics" --joints "$T/hands.txt" "$P"
grep -q "^# 2 joints ($T/hands.txt)" "$T/out" && ok || bad "list: $(head -1 "$T/out")"
printf '[rotations]\n*\n[positions]\nb_head\n' > "$T/sect.txt"
expect_ok "joints file" "$BIN/pg-metrics" --joints "$T/sect.txt" "$P"
grep -q "^# 1 joints" "$T/out" && ok || bad "sectioned: $(head -1 "$T/out")"
printf '[vq]\nb_head\n' > "$T/novq.txt"
expect_exit "no positions section" 1 "novq.txt: no \[positions\] section" "$BIN/pg-metrics" --joints "$T/novq.txt" "$P"
printf 'b_head\nb_tail\n' > "$T/tail.txt"
expect_exit "unknown joint" 1 "parity_clip.bvh: joint 'b_tail' of the evaluated joint set is not in the skeleton" \
  "$BIN/pg-metrics" --joints "$T/tail.txt" "$P"
printf '# nothing\n' > "$T/none.txt"
expect_exit "empty joints list" 1 "none.txt: lists no joints" "$BIN/pg-metrics" --joints "$T/none.txt" "$P"
expect_exit "missing joints file" 1 "nope.txt" "$BIN/pg-metrics" --joints "$T/nope.txt" "$P"

# ---- JSON ----
expect_ok "json" "$BIN/pg-metrics" --json --overflow "$T/gen" --natural "$N"
cp "$T/out" "$T/m.json"
expect_eq "json clips" "$(jget "$T/m.json" '$.clips[0].clip')" "trn_2023_v0_000"
expect_eq "json pair" "$(jget "$T/m.json" '$.clips[0].hellinger_speed_pair')" "0"
expect_eq "json summary count" "$(jget "$T/m.json" '$.summary.generated.clips')" "2"
expect_eq "json overflow: nothing dropped" "$(jget "$T/m.json" '$.summary.natural.dropped_speeds')" "0"
expect_eq "json params" "$(jget "$T/m.json" '$.params.bin_width')" "0.05"
expect_eq "json joints" "$(jget "$T/m.json" '$.params.joints[25]')" "b_l_foot"
grep -q "left out" "$T/err" && bad "note with --overflow" || ok

# ---- store ----
expect_ok "store" "$BIN/pg-metrics" --store "$S" --name r1 "$T/gen" --natural "$N"
grep -q "stored run 'r1' (2 generated, 2 natural clips)" "$T/err" && ok || bad "store message: $(cat "$T/err")"
expect_eq "schema version" "$(q 'PRAGMA user_version')" "$(ls schemas/[0-9]*.sql | wc -l | tr -d ' ')"
expect_eq "run row" "$(q "SELECT run || ' ' || generated || ' ' || natural || ' ' || code_version FROM metric_run")" "r1 2 2 metrics/1"
expect_eq "clip rows" "$(q "SELECT group_concat(kind || ':' || clip || ':' || frames || ':' || ifnull(pair, '-'), ' ') FROM (SELECT * FROM metric_clip ORDER BY kind, clip)")" \
  "generated:trn_2023_v0_000:120:trn_2023_v0_000_main-agent generated:trn_2023_v0_001_interloctr:120:trn_2023_v0_001_main-agent natural:trn_2023_v0_000_main-agent:120:- natural:trn_2023_v0_001_main-agent:120:-"
expect_eq "per-clip metric names" "$(q "SELECT group_concat(name, ' ') FROM (SELECT name FROM metric WHERE clip = 'trn_2023_v0_000' ORDER BY name)")" \
  "acceleration dropped_speeds hellinger_speed hellinger_speed_pair jerk speed"
expect_eq "pair distance row" "$(q "SELECT value FROM metric WHERE clip = 'trn_2023_v0_000' AND name = 'hellinger_speed_pair'")" "0.0"
expect_eq "same motion, same acceleration" \
  "$(q "SELECT count(DISTINCT value) FROM metric WHERE name = 'acceleration' AND clip IN ('trn_2023_v0_000', 'trn_2023_v0_000_main-agent')")" "1"
pooled=$(q "SELECT round(value, 9) FROM metric WHERE clip = '*' AND name = 'hellinger_speed'")
sqlpooled=$(q "WITH g AS (SELECT bin, sum(count) AS c FROM speed_histogram WHERE run = 'r1' AND kind = 'generated' GROUP BY bin),
  n AS (SELECT bin, sum(count) AS c FROM speed_histogram WHERE run = 'r1' AND kind = 'natural' GROUP BY bin)
  SELECT round(sqrt(1 - sum(sqrt(g.c * 1.0 / (SELECT sum(c) FROM g) * n.c / (SELECT sum(c) FROM n)))), 9) FROM g JOIN n USING (bin)")
expect_eq "pooled Hellinger from the stored histograms" "$sqlpooled" "$pooled"
lt 0 "$pooled" && ok || bad "pooled $pooled should be > 0"
expect_eq "histogram counts and dropped speeds: 119 speeds x 26 joints per clip" \
  "$(q "SELECT group_concat(n, ' ') FROM (SELECT h.n + m.value AS n FROM (SELECT kind, clip, sum(count) AS n
        FROM speed_histogram WHERE run = 'r1' GROUP BY kind, clip) h JOIN metric m ON m.run = 'r1'
        AND m.kind = h.kind AND m.clip = h.clip AND m.name = 'dropped_speeds')")" "3094.0 3094.0 3094.0 3094.0"
expect_eq "joint rows" "$(q "SELECT count(*) FROM metric_joint WHERE clip = 'trn_2023_v0_000' AND name = 'jerk'")" "26"
expect_eq "pooled per-joint rows" "$(q "SELECT count(*) FROM metric_joint WHERE clip = '*' AND name = 'hellinger_speed'")" "26"
expect_eq "overflow bin off" "$(q "SELECT count(*) FROM speed_histogram WHERE hi IS NULL")" "0"
n1=$(q "SELECT count(*) FROM metric")
expect_ok "store again" "$BIN/pg-metrics" --store "$S" --name r1 "$T/gen" --natural "$N"
expect_eq "a run is replaced" "$(q "SELECT count(*) FROM metric")" "$n1"
expect_ok "second run" "$BIN/pg-metrics" --store "$S" --name r2 --overflow --no-histograms --max-speed 10 "$T/gen" --natural "$N"
expect_eq "two runs" "$(q "SELECT count(*) FROM metric_run")" "2"
expect_eq "no histograms for r2" "$(q "SELECT count(*) FROM speed_histogram WHERE run = 'r2'")" "0"
expect_eq "r2 params" "$(q "SELECT json_extract(params, '\$.max_speed') || ' ' || json_extract(params, '\$.overflow') FROM metric_run WHERE run = 'r2'")" "10 1"

# ---- bad inputs: exit 1, a clear message, nothing stored ----
cp "$P" "$T/broken.bvh"; sed -i '3s/.*/\tOFFSET 0 zero 0/' "$T/broken.bvh"
sed 's/^Frame Time: .*/Frame Time: 0.0166667/' "$P" > "$T/fast60.bvh"
awk '$1 == "Frames:" { print "Frames: 3"; next } { print } $1 == "Frame" && $2 == "Time:" { exit }' "$P" > "$T/short.bvh"
sed -n '/^Frame Time/,$p' "$P" | sed -n '2,4p' >> "$T/short.bvh"
mkdir -p "$T/empty" "$T/dup1" "$T/dup2"; cp "$P" "$T/dup1/"; cp "$P" "$T/dup2/"
expect_exit "missing file" 1 "nope.bvh: cannot read: No such file or directory" "$BIN/pg-metrics" "$T/nope.bvh" --natural "$P"
expect_exit "missing natural" 1 "gone: cannot read" "$BIN/pg-metrics" "$P" --natural "$T/gone"
expect_exit "unparsable" 1 "broken.bvh:3: " "$BIN/pg-metrics" "$T/broken.bvh" --natural "$P"
expect_exit "mismatched fps" 1 "fast60.bvh: 60 fps, but .*parity_clip.bvh is 30 fps: every clip must have the same frame rate" \
  "$BIN/pg-metrics" "$P" --natural "$T/fast60.bvh"
expect_ok "--fps overrides the frame times" "$BIN/pg-metrics" --fps 30 "$P" --natural "$T/fast60.bvh"
expect_eq "same clip at the stated rate" "$(col fast60 acceleration)" "$acc"
expect_exit "too short" 1 "short.bvh: 3 frames: average jerk needs at least 4" "$BIN/pg-metrics" "$T/short.bvh"
expect_exit "empty folder" 1 "empty: no .bvh files in this folder" "$BIN/pg-metrics" "$T/empty"
expect_exit "duplicate names" 1 "are both generated clip 'parity_clip'" "$BIN/pg-metrics" "$T/dup1" "$T/dup2"
expect_exit "order needs equal counts" 1 "--pair-by order: 2 generated and 1 natural clips" \
  "$BIN/pg-metrics" --pair-by order "$T/dup1" "$T/slow.bvh" --natural "$P"
# one joint moving 10 cm a frame (300 cm/s), on a skeleton of its own
{ printf 'HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n'
  printf '  End Site\n  {\n    OFFSET 0 10 0\n  }\n}\nMOTION\nFrames: 5\nFrame Time: 0.0333333\n'
  for i in 0 1 2 3 4; do echo "${i}0 90 0 0 0 0"; done; } > "$T/runner.bvh"
expect_ok "another skeleton" "$BIN/pg-metrics" --joints all "$T/runner.bvh"
expect_eq "constant velocity" "$(col runner acceleration) $(col runner jerk) $(col runner speed)" "0 0 300"
expect_exit "all speeds above the range" 1 "every joint speed of the generated motion is above 49 cm/s: its speed histogram is empty" \
  "$BIN/pg-metrics" --joints all "$T/runner.bvh" --natural "$T/runner.bvh"
grep -q "warning: .*runner.bvh: every joint speed is above 49 cm/s: no Hellinger distance for this clip" "$T/err" \
  && ok || bad "per-clip warning: $(cat "$T/err")"
cp "$T/runner.bvh" "$T/slowrunner.bvh"
sed -i 's/^\([0-9]*\)0 90/\1 90/' "$T/slowrunner.bvh"   # 1 cm a frame: 30 cm/s
expect_ok "one clip too fast: a warning, the others measured" "$BIN/pg-metrics" --joints all "$T/runner.bvh" "$T/slowrunner.bvh" --natural "$T/slowrunner.bvh"
expect_eq "too fast: no distance" "$(col runner hellinger)" "-"
expect_eq "in range" "$(col slowrunner hellinger)" "0"
expect_eq "pooled over what was counted" "$(awk '/^pooled/ { print $NF }' "$T/out")" "0"
before=$(q "SELECT count(*) FROM metric")
expect_exit "failure stores nothing" 1 "broken.bvh" "$BIN/pg-metrics" --store "$S" --name r3 "$P" --natural "$T/broken.bvh"
expect_eq "nothing stored" "$(q "SELECT count(*) FROM metric_run WHERE run = 'r3'") $(q "SELECT count(*) FROM metric")" "0 $before"
expect_exit "unwritable store" 1 "" "$BIN/pg-metrics" --store "$T/empty/no/such/dir.db" --name r "$P"

finish metrics
