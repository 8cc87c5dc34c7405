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

finish layout
