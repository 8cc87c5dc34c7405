# pg-gendata: options, layout, refusal/--force, determinism, speed.
. tests/cli/_lib.sh
G=$BIN/pg-gendata
expect_ok "help" "$G" --help
grep -q "Usage: pg-gendata --out DIR" "$T/out" && ok || bad "help text"
expect_fail "no --out" "--out DIR is required" "$G"
expect_fail "bad seconds" "--seconds: expected a number of seconds from 2 to 3600" "$G" --out "$T/x" --seconds 1
expect_fail "bad seconds text" "--seconds: expected" "$G" --out "$T/x" --seconds 5s
expect_fail "bad count" "expected a session count 0..999, got '1000'" "$G" --out "$T/x" --trn 1000
expect_fail "negative count" "expected a session count 0..999, got '-1'" "$G" --out "$T/x" --val -1
expect_fail "bad sessions" "--sessions: expected T,V,S" "$G" --out "$T/x" --sessions 1,2
expect_fail "bad seed" "--seed: expected a non-negative integer" "$G" --out "$T/x" --seed abc
expect_fail "extra argument" "unexpected argument 'foo'" "$G" --out "$T/x" foo
expect_fail "unknown option" "Try 'pg-gendata --help'" "$G" --out "$T/x" --frobnicate

# A small dataset: every file listed on stderr, the layout exactly.
expect_ok "generate" "$G" --out "$T/a" --seconds 4 --sessions 2,1,1
expect_eq "files listed" "$(grep -c '^pg-gendata: wrote ' "$T/err")" "27"
grep -q "4 sessions (trn 2, val 1, tst 1) of 120 frames" "$T/err" && ok || bad "summary: $(tail -n 1 "$T/err")"
expect_eq "layout" "$(cd "$T/a" && find . -type f | LC_ALL=C sort | tr '\n' ' ')" \
"./glove.synth.50d.txt ./trn/interloctr/bvh/trn_2023_v0_000_interloctr.bvh ./trn/interloctr/bvh/trn_2023_v0_001_interloctr.bvh ./trn/interloctr/tsv/trn_2023_v0_000_interloctr.tsv ./trn/interloctr/tsv/trn_2023_v0_001_interloctr.tsv ./trn/interloctr/wav/trn_2023_v0_000_interloctr.wav ./trn/interloctr/wav/trn_2023_v0_001_interloctr.wav ./trn/main-agent/bvh/trn_2023_v0_000_main-agent.bvh ./trn/main-agent/bvh/trn_2023_v0_001_main-agent.bvh ./trn/main-agent/tsv/trn_2023_v0_000_main-agent.tsv ./trn/main-agent/tsv/trn_2023_v0_001_main-agent.tsv ./trn/main-agent/wav/trn_2023_v0_000_main-agent.wav ./trn/main-agent/wav/trn_2023_v0_001_main-agent.wav ./trn/metadata.csv ./tst/interloctr/bvh/tst_2023_v0_000_interloctr.bvh ./tst/interloctr/tsv/tst_2023_v0_000_interloctr.tsv ./tst/interloctr/wav/tst_2023_v0_000_interloctr.wav ./tst/main-agent/tsv/tst_2023_v0_000_main-agent.tsv ./tst/main-agent/wav/tst_2023_v0_000_main-agent.wav ./tst/metadata.csv ./val/interloctr/bvh/val_2023_v0_000_interloctr.bvh ./val/interloctr/tsv/val_2023_v0_000_interloctr.tsv ./val/interloctr/wav/val_2023_v0_000_interloctr.wav ./val/main-agent/bvh/val_2023_v0_000_main-agent.bvh ./val/main-agent/tsv/val_2023_v0_000_main-agent.tsv ./val/main-agent/wav/val_2023_v0_000_main-agent.wav ./val/metadata.csv "
expect_eq "metadata header" "$(head -n 1 "$T/a/trn/metadata.csv")" \
  "prefix,main-agent_id,main-agent_has_fingers,interloctr_id,interloctr_has_fingers"
expect_eq "metadata rows" "$(cut -d, -f1 "$T/a/trn/metadata.csv" | tail -n +2 | tr '\n' ' ')" "trn_2023_v0_000 trn_2023_v0_001 "
grep -Eq '^trn_2023_v0_000,[0-9]{2},fingers_(incl|excl),[0-9]{2},fingers_(incl|excl)$' "$T/a/trn/metadata.csv" && ok || bad "metadata row shape"
expect_eq "frames" "$(grep '^Frames:' "$T/a/val/main-agent/bvh/val_2023_v0_000_main-agent.bvh")" "Frames: 120"
expect_eq "frame lines" "$(sed -n '/^Frame Time/,$p' "$T/a/val/main-agent/bvh/val_2023_v0_000_main-agent.bvh" | tail -n +2 | wc -l | tr -d ' ')" "120"
# 120 frames x 1470 samples x 2 bytes + the 44-byte header.
expect_eq "wav size" "$(wc -c < "$T/a/val/interloctr/wav/val_2023_v0_000_interloctr.wav" | tr -d ' ')" "352844"
expect_eq "vector width" "$(awk '{print NF}' "$T/a/glove.synth.50d.txt" | sort -u)" "51"

# Refuses a non-empty folder; --force rewrites and removes stale sessions.
expect_fail "non-empty" "folder is not empty \(use --force" "$G" --out "$T/a" --seconds 4
expect_ok "force" "$G" --out "$T/a" --seconds 4 --sessions 1,1,1 --force -q
grep -q "removed 6 stale files" "$T/err" && ok || bad "stale files: $(cat "$T/err")"
[ ! -e "$T/a/trn/main-agent/wav/trn_2023_v0_001_main-agent.wav" ] && ok || bad "stale session kept"
mkdir -p "$T/a/tst/main-agent/bvh" && : > "$T/a/tst/main-agent/bvh/tst_2023_v0_000_main-agent.bvh"
expect_ok "force again" "$G" --out "$T/a" --seconds 4 --sessions 1,1,1 --force -q
[ -e "$T/a/tst/main-agent/bvh/tst_2023_v0_000_main-agent.bvh" ] && ok || bad "a system's tst output was removed"
rm -r "$T/a/tst/main-agent/bvh"
expect_eq "quiet lists nothing" "$(grep -c 'wrote' "$T/err")" "0"
expect_fail "out is a file" "exists and is not a folder" "$G" --out "$T/a/glove.synth.50d.txt"

# Determinism: same seed and options -> identical bytes; another seed differs.
expect_ok "run b" "$G" --out "$T/b" --seconds 4 --sessions 1,1,1 -q
expect_ok "identical" diff -r "$T/a" "$T/b"
expect_ok "seed 2" "$G" --out "$T/c" --seconds 4 --sessions 1,1,1 --seed 2 -q
for f in trn/main-agent/bvh/trn_2023_v0_000_main-agent.bvh trn/main-agent/wav/trn_2023_v0_000_main-agent.wav trn/interloctr/tsv/trn_2023_v0_000_interloctr.tsv; do
  if cmp -s "$T/a/$f" "$T/c/$f"; then bad "seed 2 gave the same $f"; else ok; fi
done
expect_ok "seconds 4.5 rounds to frames" "$G" --out "$T/d" --seconds 4.51 --sessions 1,0,0 -q
expect_eq "135 frames" "$(grep '^Frames:' "$T/d/trn/interloctr/bvh/trn_2023_v0_000_interloctr.bvh")" "Frames: 135"

# Speed: the default counts at 10 s per session (well under a second at -O2;
# the bound leaves room for sanitizer builds and busy machines).
start=$(date +%s%N)
expect_ok "10 s dataset" "$G" --out "$T/e" --seconds 10 -q
ms=$(( ($(date +%s%N) - start) / 1000000 ))
echo "gendata: default counts at --seconds 10 took $ms ms"
[ "$ms" -lt 20000 ] && ok || bad "10 s dataset took $ms ms"
finish gendata
