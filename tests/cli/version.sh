# --version of every built program: GNU style (name, "(phasegest)", the
# version; the compiler and flags; the BLAS), exit 0, nothing on stderr, and
# named in its --help; every program reports the same build.
. tests/cli/_lib.sh
n=0
first=""
for p in "$BIN"/pg-*; do
  [ -x "$p" ] || continue
  name=$(basename "$p")
  n=$((n + 1))
  expect_ok "$name --version" "$p" --version
  line1=$(sed -n 1p "$T/out")
  case $line1 in
    "$name (phasegest) "?*) ok ;;
    *) bad "$name --version: first line '$line1'" ;;
  esac
  sed -n 2p "$T/out" | grep -Eq '^compiler: .+, flags: ' && ok || bad "$name --version: compiler line '$(sed -n 2p "$T/out")'"
  sed -n 3p "$T/out" | grep -Eq '^BLAS: .+' && ok || bad "$name --version: BLAS line '$(sed -n 3p "$T/out")'"
  expect_eq "$name --version: three lines" "$(wc -l < "$T/out" | tr -d ' ')" "3"
  expect_eq "$name --version: quiet stderr" "$(cat "$T/err")" ""
  v=${line1#"$name (phasegest) "}
  [ -z "$first" ] && first=$v
  expect_eq "$name: the same version as the others" "$v" "$first"
  "$p" --help 2>/dev/null | grep -q -- '--version' && ok || bad "$name --help does not name --version"
  [ -f "docs/$name.md" ] && { grep -q -- '--version' "docs/$name.md" && ok || bad "docs/$name.md does not name --version"; }
done
expect_eq "programs found" "$([ "$n" -ge 17 ] && echo yes)" "yes"
# the version is git's description of the tree it was built from
if git rev-parse --git-dir >/dev/null 2>&1; then
  case $first in
    unknown) bad "a build inside a git checkout says 'unknown'" ;;
    *) ok ;;
  esac
fi
finish version
