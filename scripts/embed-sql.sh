#!/bin/sh
# Turns schemas/NNN_*.sql into a C file of migrations, so every executable
# carries the schema it was built for: embed-sql.sh OUT.c schemas/*.sql
set -eu
out=$1; shift
{
  echo "/* Generated from schemas/ by scripts/embed-sql.sh; do not edit. */"
  echo "#include <stddef.h>"
  echo "const char *const pg_schema_migrations[] = {"
  for f in "$@"; do
    echo "  /* $f */"
    sed -e 's/\\/\\\\/g' -e 's/"/\\"/g' -e 's/^/    "/' -e 's/$/\\n"/' "$f"
    echo "  ,"
  done
  echo "};"
  echo "const size_t pg_schema_migration_count = sizeof pg_schema_migrations / sizeof pg_schema_migrations[0];"
} > "$out.tmp"
mv "$out.tmp" "$out"
