# Bad-input matrix, dataset layout and metadata.csv (pg-register).
. tests/cli/_lib.sh
. tests/cli/_badinput.sh
S=$T/s.db
D=$T/d
R="$BIN/pg-register --store $S"
# meta TEXT: a fresh dataset folder whose trn/metadata.csv holds TEXT (printf format)
meta() { rm -rf "$D"; mkdir -p "$D/trn/main-agent/bvh"; printf "$1" > "$D/trn/metadata.csv"; }

matrix_title "Dataset layout and metadata.csv (pg-register)"
meta 'prefix,main-agent_id,main-agent_has_fingers\ntrn_2023_v0_000,12,finger_incl\n'
expect_ok "the reference file" $R "$D"
rm -rf "$D"; mkdir -p "$D/trn/main-agent/bvh" "$D/trn/interloctr/wav"
row "empty bvh/ and wav/ folders (accepted; was undefined behaviour, qsort of none)" 0 "d/trn/metadata.csv: missing" $R "$D"
row "the dataset folder missing" 1 "nope: expected a dataset folder" $R "$T/nope"
rm -rf "$D"; mkdir -p "$D"
row "a folder without trn/ val/ tst/" 1 "d: expected a GENEA layout: none of the split folders \(trn, val, tst\) exists" $R "$D"
rm -rf "$D"; mkdir -p "$D/trn/main-agent/bvh"; : > "$D/trn/main-agent/bvh/trn_2023_v0_000_main-agent.bvh"
row "no metadata.csv (accepted, noted)" 0 "d/trn/metadata.csv: missing; clips registered without session metadata" $R "$D"
rm -rf "$D"; mkdir -p "$D/trn/metadata.csv"
row "metadata.csv is a folder" 1 "d/trn/metadata.csv: is a directory, expected a file" $R "$D"
meta ''
row "empty metadata.csv" 1 "d/trn/metadata.csv:1: expected a header row" $R "$D"
meta 'prefix,a\nx,1,2\n'
row "a row with more fields than the header" 1 "d/trn/metadata.csv:2: expected at most 2 fields \(as in the header\), got 3" $R "$D"
meta 'prefix,a\nx,1\nx,2\n'
row "a session listed twice" 1 "d/trn/metadata.csv:3: session 'x' listed twice \(first on line 2\)" $R "$D"
meta 'prefix,a\n,1\n'
row "an empty session name" 1 "d/trn/metadata.csv:2: expected a session name in column 'prefix'" $R "$D"
meta 'prefix,a\nok,1\n"x,1\ny,2\n'
row "a quote left open (swallowed the file before)" 1 "d/trn/metadata.csv:3: a quoted field runs to the end of the file" $R "$D"
meta 'prefix\n\0x\n'
row "a NUL byte" 1 "d/trn/metadata.csv: binary data \(NUL byte\), expected CSV text" $R "$D"
rm -rf "$D"; mkdir -p "$D/trn"; head -c 3000 "$BIN/pg-register" > "$D/trn/metadata.csv"
row "binary (an executable)" 1 "d/trn/metadata.csv: binary data \(NUL byte\), expected CSV text" $R "$D"
meta 'prefix,a\r\nx,1\r\n'
row "CRLF line ends (accepted)" 0 "d/trn/metadata.csv: 1 sessions" $R "$D"
meta 'prefix,main-agent_has_fingers\nx,maybe\n'
row "an unknown fingers value (accepted, NULL, warned)" 0 "pg-register: warning: .*d/trn/metadata.csv:2: column 'main-agent_has_fingers': expected fingers_incl or fingers_excl, got 'maybe'; stored as unknown" env PG_QUIET=0 $R "$D"
expect_eq "an unknown fingers value is stored as NULL" "$(sqlite3 "$S" "SELECT quote(main_fingers) FROM session WHERE name = 'x'")" "NULL"
# the spellings of the GENEA README (fingers_incl/_excl) and of the 2023
# baseline (finger_incl) are whole words: fingers_excl once counted as "has
# fingers" because it lacks "no"
for v in fingers_incl:1 fingers_excl:0 finger_incl:1 FINGERS_EXCL:0 no_finger:0 notafinger_incl:NULL; do
  rm -f "$S"*
  meta "prefix,main-agent_has_fingers\\ny,${v%%:*}\\n"
  expect_ok "fingers value ${v%%:*}" $R "$D"
  expect_eq "fingers value ${v%%:*} stored as ${v#*:}" "$(sqlite3 "$S" "SELECT quote(main_fingers) FROM session WHERE name = 'y'")" "${v#*:}"
done
rm -rf "$D"; mkdir -p "$D/trn"
awk 'BEGIN{printf "prefix,a\n"; for(i=0;i<1048576;i++) printf "x"; print ",1"}' > "$D/trn/metadata.csv"
row "a 1 MB session name (accepted)" 0 "d/trn/metadata.csv: 1 sessions" $R "$D"
expect_eq "integrity" "$(sqlite3 "$S" "PRAGMA integrity_check")" "ok"
finish badinput_metadata
