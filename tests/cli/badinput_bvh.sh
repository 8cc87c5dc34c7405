# Bad-input matrix, BVH (pg-motion): every row of docs/reliability.md's BVH
# table, exact exit code and message. The reference file is a 2-joint clip.
. tests/cli/_lib.sh
. tests/cli/_badinput.sh
S=$T/s.db
M="$BIN/pg-motion --store $S"
cat > "$T/ok.bvh" <<'EOF'
HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.0333333
0 90 0 0 0 0 1 2 3
0.5 90.1 0 10 -20 30 -1e-16 2.5e2 -0
1 90.2 0.25 -180 179.999 360 45 45 45
EOF
printf '[positions]\n*\n[rotations]\n*\n[vq]\n*\n' > "$T/all.joints"
A="$M -j $T/all.joints"
# edit EXPR: a copy of ok.bvh through sed
edit() { sed "$2" "$T/ok.bvh" > "$T/$1"; }

matrix_title "BVH (pg-motion)"
expect_ok "the reference file" $A "$T/ok.bvh"
row "missing file" 1 "nope.bvh: cannot read: expected a BVH file" $M "$T/nope.bvh"
mkdir "$T/dir.bvh"
row "a directory" 1 "dir.bvh: cannot read: expected a BVH file" $M "$T/dir.bvh"
row "not a regular file (/dev/null)" 1 "/dev/null: cannot read: expected a BVH file" $M /dev/null
mkfifo "$T/fifo.bvh"
row "a FIFO (would block)" 1 "fifo.bvh: cannot read: expected a BVH file" $M "$T/fifo.bvh"
# Unreadable: root reads any file, so as root the row runs as nobody.
mkdir "$T/u" && cp "$T/ok.bvh" "$T/u/ok.bvh" && chmod 000 "$T/u/ok.bvh" && chmod 777 "$T/u"
if [ "$(id -u)" != 0 ]; then
  row "unreadable file (mode 000)" 1 "ok.bvh: cannot open: Permission denied" $M "$T/u/ok.bvh"
elif command -v setpriv >/dev/null 2>&1; then
  chmod 755 "$T"
  row "unreadable file (mode 000, run as nobody)" 1 "ok.bvh: cannot open: Permission denied" \
    setpriv --reuid=65534 --regid=65534 --clear-groups $BIN/pg-motion --store "$T/u/s.db" "$T/u/ok.bvh"
fi
: > "$T/empty.bvh"
row "empty file" 1 "empty.bvh:1: expected 'HIERARCHY', got end of file \(an empty file\)" $M "$T/empty.bvh"
head -c 2048 "$BIN/pg-motion" > "$T/elf.bvh"
row "binary (an executable)" 1 "elf.bvh:1: expected BVH text, got the control byte 0x7f \(a binary file\?\)" $M "$T/elf.bvh"
printf 'HIERARCHY\nROOT a\0\n' > "$T/nul.bvh"
row "a NUL byte" 1 "nul.bvh:2: expected BVH text, got the control byte 0x00" $M "$T/nul.bvh"
sed 's/JOINT Spine/JOINT Left\tArm/' "$T/ok.bvh" > "$T/tabname.bvh"
row "a tab inside a joint name (was: 'a binary file?')" 1 "tabname.bvh:6: expected a joint name without tabs \(blanks inside a name are spaces\), got a tab after 'Left' in the name after JOINT" $M "$T/tabname.bvh"
sed 's/JOINT Spine/JOINT Spi\x01ne/' "$T/ok.bvh" > "$T/ctlname.bvh"
row "a control byte inside a joint name" 1 "ctlname.bvh:6: expected a joint name of printable characters, got the control byte 0x01 after 'Spi' in the name after JOINT" $M "$T/ctlname.bvh"
printf '\377\376H\000I\000E\000R\000' > "$T/utf16.bvh"
row "UTF-16 text" 1 "utf16.bvh:1: expected BVH text, got the control byte 0x00" $M "$T/utf16.bvh"
truncate -s 5G "$T/huge.bvh"
row "5 GB file (sparse)" 1 "huge.bvh: 5368709120 bytes is larger than the limit of 4294967296 bytes" $M "$T/huge.bvh"

# truncated at every section
for n in 1:"expected 'ROOT', got end of file" 2:"expected '\{' after ROOT name, got end of file" \
         4:"expected OFFSET, CHANNELS, JOINT, End Site or '\}' in joint 'Hips', got end of file" \
         7:"expected OFFSET, CHANNELS, JOINT, End Site or '\}' in joint 'Spine', got end of file" \
         11:"expected OFFSET or '\}' in the End Site of 'Spine', got end of file" \
         15:"expected 'ROOT' or 'MOTION', got end of file" \
         16:"expected 'Frames:' after MOTION, got end of file" \
         17:"expected 'Frame Time:' after the frame count, got end of file" \
         18:"header says Frames: 3 but the data has 0 frames"; do
  lines=${n%%:*}; pat=${n#*:}
  head -n "$lines" "$T/ok.bvh" > "$T/cut$lines.bvh"
  row "truncated after line $lines" 1 "cut$lines.bvh:[0-9]+: $pat" $M "$T/cut$lines.bvh"
done
head -c 30 "$T/ok.bvh" > "$T/cutoffset.bvh"
row "truncated inside OFFSET" 1 "cutoffset.bvh:4: expected the X value of OFFSET, got end of file" $M "$T/cutoffset.bvh"
head -c 360 "$T/ok.bvh" > "$T/cutframe.bvh"
row "truncated inside a frame" 1 "cutframe.bvh:21: expected 9 values in frame 3, got 5 \(a truncated file\?\)" $M "$T/cutframe.bvh"

# structure
edit nobrace.bvh '15d'
row "missing '}'" 1 "nobrace.bvh:15: expected OFFSET, CHANNELS, JOINT, End Site or '\}' in joint 'Hips', got 'MOTION'" $M "$T/nobrace.bvh"
edit extrabrace.bvh '15a}'
row "extra '}'" 1 "extrabrace.bvh:16: expected 'ROOT' or 'MOTION', got '\}'" $M "$T/extrabrace.bvh"
edit noname.bvh 's/^ROOT Hips/ROOT/'
row "ROOT without a name" 1 "noname.bvh:3: expected a joint name after ROOT, got '\{'" $M "$T/noname.bvh"
edit dupname.bvh 's/JOINT Spine/JOINT Hips/'
row "duplicate joint name" 1 "dupname.bvh:6: expected a unique joint name, got 'Hips' again \(first at line 2\)" $M "$T/dupname.bvh"
edit off2.bvh 's/OFFSET 0 10 0/OFFSET 0 10/'
row "OFFSET with 2 values" 1 "off2.bvh:9: expected the Z value of OFFSET, got 'CHANNELS'" $M "$T/off2.bvh"

# wrong counts
edit more.bvh 's/Frames: 3/Frames: 5/'
row "Frames: larger than the data" 1 "more.bvh:17: header says Frames: 5 but the data has 3 frames" $M "$T/more.bvh"
expect_ok "Frames: larger, --accept-frame-mismatch" $A --accept-frame-mismatch "$T/more.bvh"
edit less.bvh 's/Frames: 3/Frames: 2/'
row "Frames: smaller than the data" 1 "less.bvh:17: header says Frames: 2 but the data has 3 frames" $M "$T/less.bvh"
edit neg.bvh 's/Frames: 3/Frames: -1/'
row "Frames: negative" 1 "neg.bvh:17: expected a frame count \(0 or more\) after 'Frames:', got '-1'" $M "$T/neg.bvh"
edit frac.bvh 's/Frames: 3/Frames: 3.5/'
row "Frames: not an integer" 1 "frac.bvh:17: expected a frame count \(0 or more\) after 'Frames:', got '3.5'" $M "$T/frac.bvh"
edit e20.bvh 's/Frames: 3/Frames: 99999999999999999999/'
row "Frames: 10^20" 1 "e20.bvh:17: expected a frame count \(0 or more\) after 'Frames:', got '99999999999999999999'" $M "$T/e20.bvh"
edit e8.bvh 's/Frames: 3/Frames: 100000000/'
row "Frames: 10^8 with 3 frames of data (no allocation up front)" 1 "e8.bvh:17: header says Frames: 100000000 but the data has 3 frames" $M "$T/e8.bvh"
edit ch7.bvh 's/CHANNELS 3 Zrotation/CHANNELS 7 Zrotation/'
row "CHANNELS 7" 1 "ch7.bvh:9: expected a channel count 0..6 after CHANNELS, got '7'" $M "$T/ch7.bvh"
edit chshort.bvh 's/CHANNELS 3 Zrotation Xrotation Yrotation/CHANNELS 3 Zrotation Xrotation/'
row "CHANNELS 3 naming 2" 1 "chshort.bvh:10: expected a channel name .* as channel 3 of 3 of joint 'Spine', got 'End'" $M "$T/chshort.bvh"
edit chname.bvh 's/Yrotation$/Wrotation/'
row "unknown channel name" 1 "chname.bvh:5: expected a channel name .* as channel 6 of 6 of joint 'Hips', got 'Wrotation'" $M "$T/chname.bvh"
edit wide.bvh 's/^0 90 0 0 0 0 1 2 3$/0 90 0 0 0 0 1 2 3 4/'
row "a frame with a value too many" 1 "wide.bvh:19: expected 9 values in frame 1, got 10" $M "$T/wide.bvh"

# values
edit nan.bvh 's/^0 90 0 /0 90 nan /'
row "NaN value" 1 "nan.bvh:19: expected a number \(value 3 of frame 1\), got 'nan' \(NaN and Inf are not allowed\)" $M "$T/nan.bvh"
edit inf.bvh 's/^0 90 0 /0 90 -inf /'
row "-Inf value" 1 "inf.bvh:19: expected a number \(value 3 of frame 1\), got '-inf' \(NaN and Inf are not allowed\)" $M "$T/inf.bvh"
edit offnan.bvh 's/OFFSET 0 10 0/OFFSET 0 nan 0/'
row "NaN OFFSET" 1 "offnan.bvh:8: expected the Y value of OFFSET, got 'nan' \(NaN and Inf are not allowed\)" $M "$T/offnan.bvh"
edit e400.bvh 's/^0 90 0 /0 90 1e400 /'
row "1e400 (beyond double)" 1 "e400.bvh:19: expected a number \(value 3 of frame 1\), got '1e400' \(out of the range of a double\)" $M "$T/e400.bvh"
edit e300.bvh 's/^0 90 0 /0 90 1e300 /'
row "1e300 position (beyond float32 features)" 1 "e300.bvh: feature positions: non-finite value at row 0 column 2" $A "$T/e300.bvh"
edit alpha.bvh 's/^0 90 0 0 0 0 1 2 3$/0 90 0 0 0 0 1 2 x/'
row "a word among the values" 1 "alpha.bvh:19: expected a number \(value 9 of frame 1\), got 'x'" $M "$T/alpha.bvh"
edit ft0.bvh 's/Frame Time: 0.0333333/Frame Time: 0/'
row "Frame Time: 0" 1 "ft0.bvh:18: expected a positive frame time after 'Frame Time:', got '0'" $M "$T/ft0.bvh"
edit ftnan.bvh 's/Frame Time: 0.0333333/Frame Time: nan/'
row "Frame Time: NaN" 1 "ftnan.bvh:18: expected a frame time in seconds after 'Frame Time:', got 'nan'" $M "$T/ftnan.bvh"
edit fthuge.bvh 's/Frame Time: 0.0333333/Frame Time: 1e300/'
row "Frame Time: 1e300" 1 "fthuge.bvh: Butterworth cut-off 3.25 Hz is not below the Nyquist frequency 5e-301 Hz" $A "$T/fthuge.bvh"

# sizes
awk 'BEGIN{print "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition";
  for(i=0;i<1000000;i++) printf "JOINT j%d\n{\nOFFSET 0 1 0\nCHANNELS 0\n}\n", i;
  print "}\nMOTION\nFrames: 1\nFrame Time: 0.033333\n0 0 0"}' > "$T/siblings.bvh"
row "10^6 joints (siblings, 42 MB)" 1 "siblings.bvh:327681: expected at most 65536 joints \(the max_joints bound\)" $M "$T/siblings.bvh"
awk 'BEGIN{print "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition";
  for(i=0;i<1000000;i++) printf "JOINT j%d\n{\nOFFSET 0 1 0\nCHANNELS 0\n", i;
  for(i=0;i<1000000;i++) print "}"; print "}\nMOTION\nFrames: 1\nFrame Time: 0.033333\n0 0 0"}' > "$T/chain.bvh"
row "10^6 joints nested 10^6 deep" 1 "chain.bvh:262146: expected at most 65536 joints \(the max_joints bound\)" $M "$T/chain.bvh"
rm -f "$T/siblings.bvh" "$T/chain.bvh"
awk 'BEGIN{n=20000; print "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition";
  for(i=0;i<n;i++) printf "JOINT j%d\n{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\n", i;
  for(i=0;i<n;i++) print "}"; printf "}\nMOTION\nFrames: 1\nFrame Time: 0.033333\n0 0 0";
  for(i=0;i<n;i++) printf " 1"; print ""}' > "$T/deep.bvh"
row "20 000 joints nested, every joint a feature (was quadratic)" 0 "" $A "$T/deep.bvh"
awk 'BEGIN{printf "HIERARCHY\nROOT "; for(i=0;i<1048576;i++) printf "n"; print "\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n5"}' > "$T/longname.bvh"
row "a 1 MB joint name (accepted)" 0 "" $A "$T/longname.bvh"
awk 'BEGIN{print "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1"; for(i=0;i<1048576;i++) printf "0"; print "5"}' > "$T/longnum.bvh"
row "a 1 MB number (000...05, accepted)" 0 "" $A "$T/longnum.bvh"
awk 'BEGIN{print "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1"; for(i=0;i<524288;i++) printf "1 "; print ""}' > "$T/longrow.bvh"
row "a 1 MB frame line (524 288 values for 1 channel)" 1 "longrow.bvh:10: expected 1 values in frame 1, got 524288" $M "$T/longrow.bvh"
awk 'BEGIN{print "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1"; for(i=0;i<1048576;i++) printf "x"; print ""}' > "$T/longword.bvh"
row "a 1 MB word in the motion" 1 "longword.bvh:10: expected a number \(value 1 of frame 1\), got 'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx\.\.\.'" $M "$T/longword.bvh"

# nothing of a failed clip is in the store
expect_eq "failed clips left nothing" "$(sqlite3 "$S" "SELECT count(*) FROM feature f JOIN clip c ON c.id = f.clip_id WHERE c.name NOT IN ('ok', 'more', 'deep', 'longname', 'longnum')")" "0"
expect_eq "integrity" "$(sqlite3 "$S" "PRAGMA integrity_check")" "ok"
finish badinput_bvh
