#!/usr/bin/env bash
# The Debian packages that own the shared libraries the given executables
# load (ldd, then dpkg -S), one per line, sorted. The Dockerfile's service
# stage installs exactly these, so a library a binary gains (a new
# dependency of the server) cannot be forgotten in the image's package list.
# Errors: a library ldd cannot find, or one no package owns.
#   scripts/runtime_packages.sh build/server/scn_server build/client/scn_client
set -euo pipefail
if [ $# -eq 0 ]; then
  echo "usage: $0 EXECUTABLE..." >&2
  exit 2
fi
libs=$(ldd "$@" | awk '/=> not found/ {print "MISSING " $1; next} /=> \// {print $3}' | sort -u)
if grep -q '^MISSING' <<<"$libs"; then
  echo "runtime_packages: libraries not found: $(grep '^MISSING' <<<"$libs" | cut -d' ' -f2 | tr '\n' ' ')" >&2
  exit 1
fi
for lib in $libs; do
  # Debian 12 is merged-/usr: /lib/... is owned under /usr/lib/... or the
  # other way round, so ask for both spellings.
  real=$(readlink -f "$lib")
  pkg=""
  for path in "$lib" "$real" "${lib#/usr}" "/usr${lib}" "${real#/usr}" "/usr${real}"; do
    pkg=$(dpkg -S "$path" 2>/dev/null | head -1 | cut -d: -f1) && [ -n "$pkg" ] && break
  done
  if [ -z "$pkg" ]; then
    echo "runtime_packages: no package owns $lib" >&2
    exit 1
  fi
  echo "$pkg"
done | sort -u
