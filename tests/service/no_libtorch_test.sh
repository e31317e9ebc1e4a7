#!/usr/bin/env bash
# The serving binaries must not link libtorch (nor c10): serving needs none
# of it, and it is most of the image. Reads each binary's NEEDED entries.
#   no_libtorch_test.sh BINARY...
set -euo pipefail
status=0
for bin in "$@"; do
  needed=$(readelf -d "$bin" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
  if [ -z "$needed" ]; then
    echo "FAIL $bin: no NEEDED entries read" >&2
    status=1
  elif echo "$needed" | grep -Eq '^lib(torch|c10)'; then
    echo "FAIL $bin links libtorch: $(echo "$needed" | grep -E '^lib(torch|c10)' | tr '\n' ' ')" >&2
    status=1
  else
    echo "ok   $bin: $(echo "$needed" | wc -l) libraries, no libtorch"
  fi
done
exit $status
