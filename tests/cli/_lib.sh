# Shared helpers for shell tests: source it, call ok/expect_*, end with `finish NAME`.
# Each test gets $BIN (executables) and a scratch $T removed at exit.
BIN=${PG_BIN:-build/bin}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
_p=0; _f=0
ok()   { _p=$((_p + 1)); }
bad()  { _f=$((_f + 1)); echo "FAIL: $*" >&2; }
# expect_ok DESC CMD...: command exits 0
expect_ok() { d=$1; shift; if "$@" >"$T/out" 2>"$T/err"; then ok; else bad "$d (exit $?): $(head -c 400 "$T/err")"; fi; }
# expect_fail DESC PATTERN CMD...: non-zero exit and stderr matches PATTERN (grep -E)
expect_fail() {
  d=$1; pat=$2; shift 2
  if "$@" >"$T/out" 2>"$T/err"; then bad "$d: expected failure, got exit 0"; return; fi
  rc=$?
  if [ $rc -ge 128 ]; then bad "$d: killed by signal ($rc)"; return; fi
  if [ -z "$pat" ] || grep -Eq -- "$pat" "$T/err"; then ok; else bad "$d: stderr lacks /$pat/: $(head -c 400 "$T/err")"; fi
}
# expect_eq DESC GOT WANT
expect_eq() { if [ "$2" = "$3" ]; then ok; else bad "$1: got '$2', want '$3'"; fi; }
finish() { echo "$1: $_p passed, $_f failed"; [ $_f -eq 0 ]; }
# expect_exit DESC CODE PATTERN CMD...: exits with exactly CODE (a signal or a
# hang of more than 60 s fails) and stderr matches PATTERN (grep -E; an empty
# PATTERN checks only the code)
expect_exit() {
  d=$1; want=$2; pat=$3; shift 3
  timeout 60 "$@" >"$T/out" 2>"$T/err"
  rc=$?
  if [ $rc -eq 124 ]; then bad "$d: no answer within 60 s"; return; fi
  if [ $rc -ge 128 ]; then bad "$d: killed by signal ($rc)"; return; fi
  if [ $rc -ne "$want" ]; then bad "$d: exit $rc, want $want: $(head -c 400 "$T/err")"; return; fi
  if [ -z "$pat" ] || grep -Eq -- "$pat" "$T/err"; then ok; else bad "$d: stderr lacks /$pat/: $(head -c 400 "$T/err")"; fi
}
