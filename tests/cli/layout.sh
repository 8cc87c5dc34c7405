# The house rules of lib/ (lib/README.md), checked on the sources and the
# built objects: every exported symbol starts with its file's name, and the
# include direction between the layers holds.
# Usage: sh tests/cli/layout.sh BUILD
. tests/cli/_lib.sh
build=${1:-build}

# --- every defined global symbol of lib/X/name.o starts with "name" ---
objs=$(find "$build/obj/lib" -name '*.o' | sort)
[ -n "$objs" ] && ok || bad "no objects under $build/obj/lib (build first)"
for o in $objs; do
  src=lib/${o#"$build/obj/lib/"}; src=${src%.o}.c
  [ -f "$src" ] || continue # a stale object of a moved file
  base=$(basename "$o" .o)
  # (names starting "__" are the toolchain's, e.g. ASan's __odr_asan.*)
  wrong=$(nm -g --defined-only "$o" | awk '{print $3}' | grep -v "^$base" | grep -v '^__' | tr '\n' ' ')
  if [ -z "$wrong" ]; then ok; else bad "$src exports symbols not named after it: $wrong"; fi
done

# --- each folder says what it holds ---
for d in $(find lib -mindepth 1 -type d | sort); do
  if [ -s "$d/README.md" ]; then ok; else bad "$d has no README.md saying what it holds"; fi
done

# --- the include direction, from the compiler's own dependency lists ---
# (build/obj/**/*.d name every header an object read, transitively)
deps_of() { sed -e 's/\\$//' -e 's/^[^:]*://' "$1" | tr ' ' '\n' | grep -v '^$'; }
for d in $(find "$build/obj/lib/nn" "$build/obj/lib/models" -name '*.d' 2>/dev/null | sort); do
  bad_inc=$(deps_of "$d" | grep -E '(^|/)lib/store/|/sqlite3\.h$' | tr '\n' ' ')
  if [ -z "$bad_inc" ]; then ok; else bad "${d#"$build/obj/"}: nn/ and models/ must not see the store: $bad_inc"; fi
done
for d in $(find "$build/obj/extract" "$build/obj/dataset" "$build/obj/train" "$build/obj/generate" \
             "$build/obj/evaluate" -name '*.d' 2>/dev/null | sort); do
  src=${d#"$build/obj/"}; src=${src%.d}.c
  [ -f "$src" ] || continue
  bad_inc=$(deps_of "$d" | grep -E '/sqlite3\.h$|store/pg_store_sql\.h$' | tr '\n' ' ')
  if [ -z "$bad_inc" ]; then ok; else bad "$src: an executable includes the SQL level: $bad_inc"; fi
  o=${d%.d}.o
  calls=$(nm -u "$o" | awk '{print $2}' | grep '^sqlite3_' | tr '\n' ' ')
  if [ -z "$calls" ]; then ok; else bad "$src: an executable calls SQLite: $calls"; fi
done

# --- only cli/ prints, nothing exits (undefined symbols of each object) ---
for o in $objs; do
  rel=${o#"$build/obj/lib/"}
  [ -f "lib/${rel%.o}.c" ] || continue
  u=$(nm -u "$o" | awk '{print $2}')
  case $rel in
    cli/*) ;;
    *) p=$(echo "$u" | grep -xE 'stdout|stderr|printf|vprintf|puts|putchar|perror|fprintf|vfprintf|fputs|fputc|__fprintf_chk|__printf_chk|__vfprintf_chk' | tr '\n' ' ')
       if [ -z "$p" ]; then ok; else bad "lib/${rel%.o}.c prints ($p): only lib/cli/ may"; fi ;;
  esac
  x=$(echo "$u" | grep -xE 'exit|_exit|_Exit|quick_exit' | tr '\n' ' ')
  if [ -z "$x" ]; then ok; else bad "lib/${rel%.o}.c exits ($x): the library returns errors"; fi
done

# --- the README's stage and tool tables name every executable and its one source ---
for src in extract/*.c dataset/*.c train/*.c generate/*.c evaluate/*.c; do
  [ -f "$src" ] || continue
  prog=pg-$(basename "$src" .c)
  if grep -qF "| \`$prog\` | \`$src\` |" README.md || grep -qE "^\| [a-z]+ \| \`$prog\` \| \`$src\` \|" README.md; then ok
  else bad "README.md: no stage or tool row naming $prog and $src"; fi
done
for src in $(grep -oE '^\|[^|]*(\|[^|]*)?\| `(extract|dataset|train|generate|evaluate)/[a-z_]+\.c`' README.md | grep -oE '(extract|dataset|train|generate|evaluate)/[a-z_]+\.c'); do
  if [ -f "$src" ]; then ok; else bad "README.md names $src, which does not exist"; fi
done

finish layout
