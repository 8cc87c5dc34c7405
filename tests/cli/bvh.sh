# pg-bvh: help, tree/channels/json/check output, errors and exit codes.
. tests/cli/_lib.sh
G=tests/data/samples/genea2023_skeleton.bvh
CMU=tests/data/samples/bvh/cmu_01_01_ZYX_120fps.bvh

expect_ok "help" "$BIN/pg-bvh" --help
grep -q "Usage: pg-bvh" "$T/out" && ok || bad "help text"
grep -q -- "--accept-frame-mismatch" "$T/out" && ok || bad "help lists --accept-frame-mismatch"

# the GENEA skeleton
expect_ok "tree" "$BIN/pg-bvh" "$G"
expect_eq "summary" "$(head -n 1 "$T/out")" \
  "$G: 83 joints, 27 End Sites, 498 channels, 1 frames, frame time 0.0333333 s (30.0000 fps), 0.033 s"
expect_eq "root line" "$(sed -n 2p "$T/out")" "body_world [6 XpYpZpZrXrYr, rotation ZXY, column 0]"
expect_eq "nested line" "$(sed -n 4p "$T/out")" "    b_spine0 [6 XpYpZpZrXrYr, rotation ZXY, column 12]"
grep -q "^                  b_head_null_Nub (End Site)$" "$T/out" && ok || bad "End Site line"
expect_eq "tree lines" "$(wc -l < "$T/out" | tr -d ' ')" "111"
expect_ok "tree flag" "$BIN/pg-bvh" --tree "$G"
expect_eq "channels" "$("$BIN/pg-bvh" --channels "$G" | head -n 1 | tr '\t' '|')" "0|body_world|Xposition"
expect_eq "channel count" "$("$BIN/pg-bvh" --channels "$G" | wc -l | tr -d ' ')" "498"
expect_eq "channel 15" "$("$BIN/pg-bvh" -c "$G" | sed -n 16p | tr '\t' '|')" "15|b_spine0|Zrotation"
expect_ok "json" "$BIN/pg-bvh" --json "$G"
grep -q '"joints":83,"end_sites":27,"channels":498,"frames":1,' "$T/out" && ok || bad "json counts: $(head -c 300 "$T/out")"
grep -q '{"name":"b_root","parent":0,"end_site":false,"offset":\[0,91.5,0\],"channels":\["Xposition","Yposition","Zposition","Zrotation","Xrotation","Yrotation"\],"rotation_order":"ZXY","column":6}' "$T/out" \
  && ok || bad "json joint"
if command -v python3 >/dev/null 2>&1; then
  python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert len(d["skeleton"]) == 110' "$T/out" && ok || bad "json parses"
fi

# another layout: 3-channel joints, 120 fps
expect_ok "cmu tree" "$BIN/pg-bvh" "$CMU"
grep -q "31 joints, 7 End Sites, 96 channels, 2752 frames, frame time 0.0083333 s (120.0005 fps)" "$T/out" && ok || bad "cmu summary: $(head -n 1 "$T/out")"
grep -q "^  LHipJoint \[3 ZrYrXr, rotation ZYX, column 6\]$" "$T/out" && ok || bad "cmu joint line"

# check mode, several files
expect_ok "check" "$BIN/pg-bvh" --check "$G" "$CMU"
expect_eq "check output" "$(cat "$T/out" | tr '\n' ' ')" "$G: ok $CMU: ok "

# bad input: file:line: expected ..., exit 1
printf 'HIERARCHY\nROOT a\n{\n\tOFFSET 0 0 0\n\tCHANNELS 7 Xposition\n}\n' > "$T/bad.bvh"
expect_fail "bad file" "^pg-bvh: $T/bad.bvh:5: expected a channel count 0..6 after CHANNELS, got '7'$" "$BIN/pg-bvh" "$T/bad.bvh"
"$BIN/pg-bvh" "$T/bad.bvh" >/dev/null 2>&1; expect_eq "bad file exit" "$?" "1"
expect_fail "bad file check" "^pg-bvh: $T/bad.bvh:5: " "$BIN/pg-bvh" --check "$T/bad.bvh"
expect_fail "missing file" "^pg-bvh: $T/none.bvh: cannot open" "$BIN/pg-bvh" "$T/none.bvh"
"$BIN/pg-bvh" "$T/none.bvh" >/dev/null 2>&1; expect_eq "missing file exit" "$?" "1"
expect_fail "one bad of two" "bad.bvh:5:" "$BIN/pg-bvh" --check "$G" "$T/bad.bvh"
grep -q "$G: ok" "$T/out" && ok || bad "good file still checked"
printf '\0\0\0\0binary' > "$T/bin.bvh"
expect_fail "binary" "bin.bvh:1: expected BVH text, got the control byte 0x00" "$BIN/pg-bvh" "$T/bin.bvh"
: > "$T/empty.bvh"
expect_fail "empty" "empty.bvh:1: expected 'HIERARCHY', got end of file" "$BIN/pg-bvh" "$T/empty.bvh"

# frame-count mismatch: an error, or a warning with --accept-frame-mismatch
sed 's/^Frames:.*/Frames:\t3/' "$G" > "$T/short.bvh"
expect_fail "mismatch" "short.bvh:526: header says Frames: 3 but the data has 1 frames" "$BIN/pg-bvh" "$T/short.bvh"
expect_ok "accept mismatch" "$BIN/pg-bvh" --accept-frame-mismatch "$T/short.bvh"
grep -q "1 frames" "$T/out" && ok || bad "accepted frames"
PG_QUIET=0 "$BIN/pg-bvh" -a "$T/short.bvh" >/dev/null 2>"$T/err2"
grep -q "^pg-bvh: warning: $T/short.bvh:526: header says Frames: 3 but the data has 1 frames; using 1$" "$T/err2" \
  && ok || bad "mismatch warning: $(cat "$T/err2")"

# usage errors: exit 2
"$BIN/pg-bvh" >/dev/null 2>&1; expect_eq "no file exit" "$?" "2"
expect_fail "no file" "pg-bvh: expected a BVH file" "$BIN/pg-bvh"
"$BIN/pg-bvh" --bogus "$G" >/dev/null 2>&1; expect_eq "bad option exit" "$?" "2"
"$BIN/pg-bvh" --tree --json "$G" >/dev/null 2>&1; expect_eq "two modes exit" "$?" "2"
expect_fail "two modes" "choose one of" "$BIN/pg-bvh" --tree --json "$G"

finish bvh
