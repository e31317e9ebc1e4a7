#!/usr/bin/env bash
# Installed size (MB) of Debian packages and everything they depend on
# (Depends and Pre-Depends, recursively; no Recommends, as the Dockerfile
# installs). Sizes come from the apt cache (apt-cache show Installed-Size).
#   scripts/package_closure_size.sh libtorch-dev libopenblas0-openmp
set -euo pipefail
if [ $# -eq 0 ]; then
  echo "usage: $0 PACKAGE..." >&2
  exit 2
fi
apt-cache depends --recurse --no-recommends --no-suggests --no-conflicts --no-breaks \
    --no-replaces --no-enhances "$@" 2>/dev/null |
  grep -v '^ ' | grep -v '^<' | sort -u |
  xargs apt-cache show --no-all-versions 2>/dev/null |
  awk '/^Package:/ {p = $2} /^Installed-Size:/ {if (!(p in seen)) {seen[p] = 1; kb += $2; n++}}
       END {printf "%d packages, %.0f MB installed\n", n, kb / 1024}'
