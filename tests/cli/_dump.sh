# store_dump DB: every row of every table of a store, sorted, without
# timestamps and with clip ids replaced by clip names: two stores with equal
# dumps hold the same data, whatever order their clips were created in.
store_dump() {
  for t in $(sqlite3 "$1" "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' ORDER BY name"); do
    cols=$(sqlite3 "$1" "SELECT group_concat(CASE WHEN name IN ('clip_id', 'motion_clip_id', 'source_clip_id')
                                               THEN '(SELECT name FROM clip WHERE id = ' || name || ')' ELSE name END)
                         FROM pragma_table_info('$t')
                         WHERE name NOT LIKE '%\_at' ESCAPE '\\' AND NOT ('$t' = 'clip' AND name = 'id')")
    echo "== $t"
    sqlite3 "$1" "SELECT $cols FROM $t ORDER BY $cols"
  done
}
