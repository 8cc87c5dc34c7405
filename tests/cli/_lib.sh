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
  if grep -Eq -- "$pat" "$T/err"; then ok; else bad "$d: stderr lacks /$pat/: $(head -c 400 "$T/err")"; fi
}
# expect_eq DESC GOT WANT
expect_eq() { if [ "$2" = "$3" ]; then ok; else bad "$1: got '$2', want '$3'"; fi; }
finish() { echo "$1: $_p passed, $_f failed"; [ $_f -eq 0 ]; }
