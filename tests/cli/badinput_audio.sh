# Bad-input matrix, audio (pg-audio): every row of docs/reliability.md's
# audio table, exact exit code and message. WAV files are built here byte by
# byte; the FLAC and MP3 come from the fuzz seeds (libsndfile wrote them).
. tests/cli/_lib.sh
. tests/cli/_badinput.sh
S=$T/s.db
A="$BIN/pg-audio --store $S"
SEEDS=tests/fuzz/corpus/audio

# little-endian integers as bytes
byte() { printf "\\$(printf %03o $(($1 & 255)))"; }
le16() { byte "$1"; byte $(($1 >> 8)); }
le32() { byte "$1"; byte $(($1 >> 8)); byte $(($1 >> 16)); byte $(($1 >> 24)); }
# wavhdr FORMAT CHANNELS RATE BITS DATA_BYTES: a 44-byte RIFF/WAVE header
wavhdr() {
  printf 'RIFF'; le32 $((36 + $5)); printf 'WAVEfmt '; le32 16
  le16 "$1"; le16 "$2"; le32 "$3"; le32 $(($3 * $2 * $4 / 8)); le16 $(($2 * $4 / 8)); le16 "$4"
  printf 'data'; le32 "$5"
}
# pcm16 FILE RATE CHANNELS FRAMES: a square wave, 16-bit
pcm16() {
  { wavhdr 1 "$3" "$2" 16 $(($4 * $3 * 2))
    i=0; while [ $i -lt $(($4 * $3 / 8)) ]; do printf '\000\020\000\020\000\020\000\020\000\360\000\360\000\360\000\360'; i=$((i + 1)); done
  } > "$1"
}
# float32 FILE VALUE_BYTES: 100 samples of 0.25 with VALUE_BYTES (4 octal-escaped bytes) at sample 50
float32() {
  { wavhdr 3 1 44100 32 400
    i=0; while [ $i -lt 50 ]; do printf '\000\000\200\076'; i=$((i + 1)); done
    printf "$2"
    i=0; while [ $i -lt 49 ]; do printf '\000\000\200\076'; i=$((i + 1)); done
  } > "$1"
}

matrix_title "Audio (pg-audio)"
pcm16 "$T/ok.wav" 44100 1 2000
expect_ok "the reference file" $A "$T/ok.wav"
row "missing file" 1 "nope.wav: cannot read: expected an audio file" $A "$T/nope.wav"
mkdir "$T/dir.wav"
row "a directory" 1 "dir.wav: cannot read: expected an audio file" $A "$T/dir.wav"
row "not a regular file (/dev/null)" 1 "/dev/null: cannot read: expected an audio file" $A /dev/null
mkfifo "$T/fifo.wav"
row "a FIFO (would block)" 1 "fifo.wav: cannot read: expected an audio file" $A "$T/fifo.wav"
mkdir "$T/u" && cp "$T/ok.wav" "$T/u/ok.wav" && chmod 000 "$T/u/ok.wav" && chmod 777 "$T/u"
if [ "$(id -u)" != 0 ]; then
  row "unreadable file (mode 000)" 1 "ok.wav: (cannot open|not an audio file).*(Permission denied|permission)" $A "$T/u/ok.wav"
elif command -v setpriv >/dev/null 2>&1; then
  chmod 755 "$T"
  row "unreadable file (mode 000, run as nobody)" 1 "ok.wav: (cannot open|not an audio file).*(Permission denied|permission)" \
    setpriv --reuid=65534 --regid=65534 --clear-groups $BIN/pg-audio --store "$T/u/s.db" "$T/u/ok.wav"
fi
: > "$T/empty.wav"
row "empty file" 1 "empty.wav: empty file \(0 bytes\), expected audio" $A "$T/empty.wav"
head -c 20 "$T/ok.wav" > "$T/cut20.wav"
row "truncated in the header (20 bytes)" 1 "cut20.wav: not an audio file libsndfile can read \(Error in WAV/W64/RF64 file. Malformed 'fmt ' chunk.\)" $A "$T/cut20.wav"
head -c 44 "$T/ok.wav" > "$T/cut44.wav"
row "header only, no samples" 1 "cut44.wav: contains no audio samples" $A "$T/cut44.wav"
head -c 1000 "$T/ok.wav" > "$T/cut1000.wav"
row "truncated in the data (accepted, warned)" 0 "^pg-audio: warning: .*cut1000.wav: the header declares 4000 data bytes but the file holds 956 \(truncated\?\); using the 478 frames present" \
  env PG_QUIET=0 $A "$T/cut1000.wav"
{ wavhdr 1 1 44100 16 4294967280; head -c 400 /dev/zero; } > "$T/claim4g.wav"
row "data chunk claiming 4 GB, 400 bytes present (accepted, warned)" 0 "^pg-audio: warning: .*claim4g.wav: the header declares 4294967280 data bytes but the file holds 400" \
  env PG_QUIET=0 $A "$T/claim4g.wav"
printf 'this is not audio\n' > "$T/text.wav"
row "text" 1 "text.wav: not an audio file libsndfile can read \(Format not recognised.\)" $A "$T/text.wav"
head -c 4096 "$BIN/pg-audio" > "$T/elf.wav"
row "binary (an executable)" 1 "elf.wav: not an audio file libsndfile can read \(Format not recognised.\)" $A "$T/elf.wav"
cp "$SEEDS/tone.mp3" "$T/mp3.wav"
row "an MP3 renamed .wav" 1 "mp3.wav: contains MP3 \(MPEG\) data, not wav audio; decode it to WAV explicitly" $A "$T/mp3.wav"
head -c 150 "$SEEDS/pcm16.flac" > "$T/cut.flac"
row "truncated FLAC" 1 "cut.flac: decoding failed after 0 of 300 frames: Error : flac decoder lost sync." $A "$T/cut.flac"
pcm16 "$T/r16k.wav" 16000 1 800
row "16 kHz (the reference would resample)" 1 "r16k.wav: sample rate 16000 Hz, expected 44100 Hz \(the reference resamples; resample the file to 44100 Hz first\)" $A "$T/r16k.wav"
{ wavhdr 1 1 0 16 400; head -c 400 /dev/zero; } > "$T/rate0.wav"
row "sample rate 0" 1 "rate0.wav: not an audio file libsndfile can read \(Internal error : SF_INFO struct incomplete.\)" $A "$T/rate0.wav"
{ wavhdr 1 65535 44100 16 400; head -c 400 /dev/zero; } > "$T/ch65535.wav"
row "65535 channels" 1 "ch65535.wav: not an audio file libsndfile can read \(Too many channels specified.\)" $A "$T/ch65535.wav"
float32 "$T/nan.wav" '\000\000\300\177'
row "a NaN sample (float WAV)" 1 "nan.wav: sample 50 of channel 0 is NaN \(expected finite audio\)" $A "$T/nan.wav"
float32 "$T/inf.wav" '\000\000\200\377'
row "a -Inf sample (float WAV)" 1 "inf.wav: sample 50 of channel 0 is infinite \(expected finite audio\)" $A "$T/inf.wav"
float32 "$T/huge.wav" '\346\261\141\177'
row "a sample of 3e38 (its power overflows float32)" 1 "huge.wav: feature mfcc: non-finite value at row 0 column 0" $A "$T/huge.wav"
{ wavhdr 1 1 44100 16 40000; head -c 40000 /dev/zero; } > "$T/silent.wav"
row "all-zero audio (accepted: tempo 0, one silence)" 0 "" $A "$T/silent.wav"
expect_eq "silent clip tempo" "$(sqlite3 "$S" "SELECT t.bpm FROM tempo t JOIN clip c ON c.id = t.clip_id WHERE c.name = 'silent'")" "0.0"

# the 'data' chunk before 'fmt ' (legal RIFF; libsndfile said "No 'data' chunk marker")
{ printf 'RIFF'; le32 $((4 + 8 + 8 + 8 + 16)); printf 'WAVEdata'; le32 8; printf '\000\020\000\020\000\360\000\360'
  printf 'fmt '; le32 16; le16 1; le16 1; le32 44100; le32 88200; le16 2; le16 16; } > "$T/datafirst.wav"
row "the 'data' chunk before 'fmt '" 1 "datafirst.wav: a WAV whose 'data' chunk \(at byte 12\) comes before its 'fmt ' chunk, which libsndfile cannot read; expected 'fmt ' first" $A "$T/datafirst.wav"
expect_eq "failed clips left nothing" "$(sqlite3 "$S" "SELECT count(*) FROM feature f JOIN clip c ON c.id = f.clip_id WHERE c.name NOT IN ('ok', 'cut1000', 'claim4g', 'silent')")" "0"
expect_eq "integrity" "$(sqlite3 "$S" "PRAGMA integrity_check")" "ok"
finish badinput_audio
