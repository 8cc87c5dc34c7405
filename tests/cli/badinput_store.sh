# Bad-input matrix, the store (pg-store, pg-motion): foreign, damaged, newer,
# read-only and full stores, outputs to a full device, bad imports.
# Read-only and full file systems need a private mount namespace (root in
# CI: `unshare -m`); without it those rows use permissions and a file-size
# limit instead, which give the same observable failure.
. tests/cli/_lib.sh
. tests/cli/_badinput.sh
TINY=$T/tiny.bvh
P=tests/data/parity-inputs/parity_clip.bvh
printf 'HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.0333333\n1 2 3\n4 5 6\n' > "$TINY"
printf '[positions]\n*\n[rotations]\n*\n[vq]\n*\n' > "$T/all.joints"
MJ="-j $T/all.joints"
# good SRC.db: a store with the tiny clip, checkpointed (no -wal)
good() { rm -f "$1"*; $BIN/pg-motion --store "$1" $MJ "$TINY" 2>/dev/null && sqlite3 "$1" "PRAGMA wal_checkpoint(TRUNCATE)" >/dev/null; }
# root, unshare and mounts allowed (not in every container): try one
can_mount() {
  [ "$(id -u)" = 0 ] && command -v unshare >/dev/null 2>&1 && mkdir -p "$T/probe" &&
    unshare -m sh -c 'mount -t tmpfs -o size=64k tmpfs "$0" && mount --bind "$0" "$0" && mount -o remount,ro,bind "$0"' "$T/probe" 2>/dev/null
}

matrix_title "The store (pg-store, pg-motion --store)"
good "$T/ok.db"
expect_ok "a good store" $BIN/pg-store info "$T/ok.db"
good "$T/newer.db"; sqlite3 "$T/newer.db" "PRAGMA user_version = 99"
row "a store from a newer schema version (reading)" 1 "newer.db: store has schema version 99, newer than this build knows \([0-9]+\)" \
  $BIN/pg-store info "$T/newer.db"
row "a store from a newer schema version (a stage)" 1 "newer.db: store has schema version 99, newer than this build knows \([0-9]+\); use a newer phasegest" \
  $BIN/pg-motion --store "$T/newer.db" "$TINY"
printf 'hello, I am not a database\n' > "$T/text.db"
row "a text file" 1 "text.db: not a phasegest store \(or damaged\): file is not a database" $BIN/pg-motion --store "$T/text.db" "$TINY"
head -c 3000 "$BIN/pg-store" > "$T/elf.db"
row "binary (an executable)" 1 "elf.db: not a phasegest store \(or damaged\): file is not a database" $BIN/pg-store info "$T/elf.db"
# Another application's SQLite database is refused before anything is
# written to it (it once gained phasegest's 27 tables, silently).
rm -f "$T/notes.db"*; sqlite3 "$T/notes.db" "CREATE TABLE notes(body TEXT); INSERT INTO notes VALUES ('mine')"
cp "$T/notes.db" "$T/notes.orig"
row "another application's SQLite database (a stage)" 1 "notes.db: not a phasegest store: an SQLite database of another application \(tables: notes\); give --store a new file or a phasegest store" \
  $BIN/pg-motion --store "$T/notes.db" "$TINY"
row "another application's SQLite database (init)" 1 "notes.db: not a phasegest store: an SQLite database of another application \(tables: notes\)" \
  $BIN/pg-store init "$T/notes.db"
cmp -s "$T/notes.db" "$T/notes.orig" && [ ! -e "$T/notes.db-wal" ] && ok || bad "the foreign database was changed"
rm -f "$T/app.db"*; sqlite3 "$T/app.db" "PRAGMA application_id = 1234"
row "an SQLite database with another application_id" 1 "app.db: not a phasegest store: an SQLite database of another application \(application_id 0x000004d2\)" \
  $BIN/pg-store info "$T/app.db"
: > "$T/empty.db"
row "an empty file (accepted: a new store)" 0 "" $BIN/pg-store init "$T/empty.db"
expect_eq "a new store carries phasegest's application_id" "$(sqlite3 "$T/empty.db" "PRAGMA application_id")" "1346859892"
# a store made before stores carried the id: read as it is, marked on the first write
good "$T/legacy.db"; sqlite3 "$T/legacy.db" "PRAGMA application_id = 0"
row "a store without the application_id (made before it; accepted)" 0 "" $BIN/pg-store info "$T/legacy.db"
expect_ok "a store without the application_id, written" $BIN/pg-motion --store "$T/legacy.db" $MJ --force "$TINY"
expect_eq "... and marked by the write" "$(sqlite3 "$T/legacy.db" "PRAGMA application_id")" "1346859892"
head -c 8192 "$T/ok.db" > "$T/cut.db"
row "truncated to 8 KB" 1 "cut.db: not a phasegest store \(or damaged\): database disk image is malformed" $BIN/pg-store features "$T/cut.db"
: > "$T/zero.db"
row "a 0-byte file, read" 1 "zero.db: store has schema version 0; open it read-write once to migrate" $BIN/pg-store info "$T/zero.db"
cp "$T/ok.db" "$T/notable.db" && sqlite3 "$T/notable.db" "DROP VIEW phrase_length; DROP VIEW clip_overview; DROP TABLE phrase"
row "a table missing (info does not report it as empty)" 1 "notable.db: cannot .*no such table: phrase" $BIN/pg-store info "$T/notable.db"
row "a 0-byte file, a stage (accepted: becomes a new store)" 0 "" $BIN/pg-motion --store "$T/zero.db" $MJ "$TINY"
good "$T/page.db"
root=$(sqlite3 "$T/page.db" "SELECT rootpage FROM sqlite_master WHERE name = 'feature'")
dd if=/dev/zero of="$T/page.db" bs=4096 seek=$((root - 1)) count=1 conv=notrunc 2>/dev/null
row "the feature table's page zeroed (listing)" 1 "page.db: database disk image is malformed" $BIN/pg-store features "$T/page.db"
row "the feature table's page zeroed (export)" 1 "page.db: cannot read feature: database disk image is malformed" $BIN/pg-store export "$T/page.db" tiny positions
row "the feature table's page zeroed (a stage)" 1 "page.db: cannot delete features: database disk image is malformed" $BIN/pg-motion --store "$T/page.db" --force $MJ "$TINY"
good "$T/rows.db"
sqlite3 "$T/rows.db" "UPDATE feature SET rows = 999 WHERE name = 'positions'; UPDATE feature SET labels = '[' WHERE name = 'rot6d';
  UPDATE feature SET data = X'00' WHERE name = 'velocities'; UPDATE feature SET rows = 4611686018427387904, cols = 4 WHERE name = 'vq_rotvec'"
row "a feature row with the wrong row count" 1 "rows.db: feature 'positions' of clip 1 is damaged: 999 x 3 with 24 bytes" $BIN/pg-store export "$T/rows.db" tiny positions
row "a feature row with damaged labels" 1 "rows.db: feature 'rot6d' of clip 1 has damaged labels" $BIN/pg-store export "$T/rows.db" tiny rot6d
row "a feature blob of 1 byte" 1 "rows.db: feature 'velocities' of clip 1 is damaged: 2 x 3 with 1 bytes" $BIN/pg-store export "$T/rows.db" tiny velocities
row "a feature claiming 2^62 rows" 1 "rows.db: feature 'vq_rotvec' of clip 1 is damaged: 4611686018427387904 x 4 with 24 bytes" $BIN/pg-store export "$T/rows.db" tiny vq_rotvec
good "$T/drop.db"; sqlite3 "$T/drop.db" "DROP TABLE stage_run"
row "a table dropped by hand" 1 "drop.db: cannot prepare statement \(no such table: stage_run\)" $BIN/pg-motion --store "$T/drop.db" $MJ "$TINY"
row "the store in a missing folder" 1 "nodir/s.db: cannot open store: cannot create it \(its folder: No such file or directory\)" \
  $BIN/pg-motion --store "$T/nodir/s.db" "$TINY"
mkdir "$T/dir.db"
row "the store path is a folder" 1 "dir.db: cannot open store: disk I/O error \(Is a directory\)" $BIN/pg-store info "$T/dir.db"

# read-only store: a read-only mount as root, permissions otherwise
mkdir "$T/ro"; good "$T/ro/s.db"
if can_mount; then
  # rdonly.sh CMD...: runs CMD with the folder ro/ mounted read-only
  printf '%s\n' 'd=$(dirname "$0")/ro; mount --bind "$d" "$d" && mount -o remount,ro,bind "$d" && exec "$@"' > "$T/rdonly.sh"
  RD="unshare -m sh $T/rdonly.sh"
  why="Read-only file system"; how="read-only mount"
elif [ "$(id -u)" != 0 ]; then
  chmod 444 "$T/ro/s.db"; chmod 555 "$T/ro"
  RD="env"
  why="Permission denied"; how="mode 444 in a mode 555 folder"
fi
if [ -n "${RD:-}" ]; then
  row "a read-only store ($how): reading works" 0 "" $RD $BIN/pg-store features "$T/ro/s.db"
  row "a read-only store ($how): export works" 0 "" $RD $BIN/pg-store export "$T/ro/s.db" tiny positions --csv
  row "a read-only store ($how): a stage" 1 "ro/s.db: cannot write to the store: $why \(stages need a writable store and folder\)" \
    $RD $BIN/pg-motion --store "$T/ro/s.db" --force $MJ "$TINY"
  row "a new store in a read-only folder ($how)" 1 "ro/new.db: cannot open store: cannot create it \(its folder: $why\)" \
    $RD $BIN/pg-store init "$T/ro/new.db"
  chmod 755 "$T/ro" 2>/dev/null
  expect_eq "read-only store unchanged" "$(sqlite3 "$T/ro/s.db" "PRAGMA integrity_check; SELECT count(*) FROM feature")" "ok
4"
else
  echo "badinput_store: no way to make a read-only store here (root without unshare): rows skipped" >&2
fi

# full disk. fullfs.sh CMD...: CMD with full/ a 512 KB tmpfs (copied out
# afterwards); fsize.sh BLOCKS CMD...: CMD under ulimit -f, SIGXFSZ ignored
# (so writes fail with EFBIG); tofull.sh CMD...: CMD with stdout on /dev/full.
printf '%s\n' 'd=$(dirname "$0"); mount -t tmpfs -o size=512k tmpfs "$d/full" || exit 99' \
  '"$@"; rc=$?; cp "$d/full/"s.db* "$d/fullcopy/"; exit $rc' > "$T/fullfs.sh"
printf '%s\n' 'ulimit -f "$1"; shift; trap "" XFSZ; exec "$@"' > "$T/fsize.sh"
printf '%s\n' 'exec "$@" > /dev/full' > "$T/tofull.sh"
if can_mount; then
  mkdir "$T/full" "$T/fullcopy"
  row "a full file system (512 KB tmpfs), store created there" 1 "full/s.db: database or disk is full" \
    unshare -m sh "$T/fullfs.sh" $BIN/pg-motion --store "$T/full/s.db" $P
  expect_eq "full store intact, no partial clip" "$(sqlite3 "$T/fullcopy/s.db" "PRAGMA integrity_check; SELECT count(*) FROM feature")" "ok
0"
fi
good "$T/fsize.db"
row "a file-size limit (ulimit -f 400) hit at COMMIT" 1 "fsize.db: disk I/O error \(a write failed: disk full or file size limit\?\)" \
  sh "$T/fsize.sh" 400 $BIN/pg-motion --store "$T/fsize.db" $P
expect_eq "size-limited store intact, no partial clip" "$(sqlite3 "$T/fsize.db" "PRAGMA integrity_check; SELECT count(*) FROM feature")" "ok
4"
row "a file-size limit (ulimit -f 20) while creating the store" 1 "fsize2.db: cannot read the schema version: disk I/O error \(File too large\)" \
  sh "$T/fsize.sh" 20 $BIN/pg-motion --store "$T/fsize2.db" $P
row "export to a full device (-o /dev/full)" 1 "/dev/full: write error: No space left on device" $BIN/pg-store export "$T/ok.db" tiny positions -o /dev/full
row "export to a full standard output" 1 "cannot write to standard output" sh "$T/tofull.sh" $BIN/pg-store export "$T/ok.db" tiny positions --csv
expect_eq "/dev/full is still a device" "$(test -c /dev/full && echo yes)" "yes"
row "export into a missing folder" 1 "nodir/x.npy: cannot create: No such file or directory" $BIN/pg-store export "$T/ok.db" tiny positions -o "$T/nodir/x.npy"

# imports
printf '\223NUMPY\001\000' > "$T/cut.npy"
row "import: a truncated .npy" 1 "cut.npy: expected a .npy file \(magic .x93NUMPY\)" $BIN/pg-store import "$T/ok.db" tiny x "$T/cut.npy"
printf 'not numpy at all' > "$T/text.npy"
row "import: a text file as .npy" 1 "text.npy: expected a .npy file \(magic .x93NUMPY\)" $BIN/pg-store import "$T/ok.db" tiny x "$T/text.npy"
row "import: a missing .npy" 1 "nope.npy: cannot open: No such file or directory" $BIN/pg-store import "$T/ok.db" tiny x "$T/nope.npy"
cp tests/fuzz/corpus/npy/xy.npz "$T/xy.npz"
row "import: a member missing from an .npz" 1 "xy.npz: no array named 'zz'" $BIN/pg-store import "$T/ok.db" tiny x "$T/xy.npz:zz"

expect_eq "good store intact" "$(sqlite3 "$T/ok.db" "PRAGMA integrity_check")" "ok"
finish badinput_store
