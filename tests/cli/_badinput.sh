# Helpers of the bad-input matrix tests (tests/cli/badinput_*.sh); source
# after _lib.sh. Each matrix row is one `row` call:
#   row INPUT CODE PATTERN CMD...
# CMD must exit with exactly CODE (never a signal, never a hang) with a
# stderr line matching PATTERN. A refusal (CODE not 0) must leave the store
# $S, when the script has one, exactly as it was: every table, every row
# (sqlite3 .dump before and after). With PG_MATRIX=FILE set, each row also appends
# a markdown table row "| input | command | message | exit |" to FILE, with
# the scratch folder and the bin folder stripped: that is how the tables of
# docs/reliability.md are made (scripts/badinput-table.sh).
row() {
  input=$1; code=$2; pat=$3; shift 3
  _bi_before=
  if [ "$code" -ne 0 ] && [ -n "${S:-}" ] && [ -f "$S" ]; then
    _bi_before=$(sqlite3 "$S" .dump | cksum)
  fi
  expect_exit "$input" "$code" "$pat" "$@"
  _bi_rc=$rc
  if [ -n "$_bi_before" ]; then
    expect_eq "$input: the whole store unchanged" "$(sqlite3 "$S" .dump | cksum)" "$_bi_before"
  fi
  rc=$_bi_rc
  [ -n "${PG_MATRIX:-}" ] || return 0
  cmd=$(printf '%s ' "$@" | sed -e "s|$T/||g" -e "s|$BIN/||g" -e 's/ $//')
  msg=$( { [ -n "$pat" ] && grep -E -m 1 -- "$pat" "$T/err"; } | sed -e "s|$T/||g" -e 's/|/\\|/g' | cut -c1-220)
  case "$msg" in
    "") msg="(accepted)" ;;
    *'`'*) msg="\`\` $msg \`\`" ;; # a message quoting code: a double-backtick span
    *) msg="\`$msg\`" ;;
  esac
  printf '| %s | `%s` | %s | %s |\n' "$input" "$cmd" "$msg" "$rc" >> "$PG_MATRIX"
}
# matrix_title TEXT: starts a table in the PG_MATRIX file
matrix_title() {
  [ -n "${PG_MATRIX:-}" ] || return 0
  printf '\n### %s\n\n| input | command | message (stderr) | exit |\n|---|---|---|---|\n' "$1" >> "$PG_MATRIX"
}
