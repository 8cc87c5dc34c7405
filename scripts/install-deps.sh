#!/bin/sh
# Installs phasegest's build and test dependencies from Debian's archive.
# Runs as root on a fresh machine (CI, a new developer box); idempotent.
set -eu
PKGS="build-essential pkg-config libsndfile1-dev libfftw3-dev libsqlite3-dev sqlite3 \
libcsv-dev libopenblas-dev clang libclang-rt-dev valgrind time"
missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -z "$missing" ]; then
  echo "install-deps: all packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" = 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# shellcheck disable=SC2086
$SUDO apt-get install -y -qq --no-install-recommends $missing
