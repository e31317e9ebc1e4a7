#!/usr/bin/env bash
# Every scn subcommand builds its command line and prints --help. CLI11
# reports duplicate option names only when the parser is built, at start-up,
# so one clash makes every scn call abort: this catches it in CI.
set -euo pipefail
scn="$1"
"$scn" --help > /dev/null
subs=$("$scn" --help | sed -n '/^Subcommands:/,$p' | awk 'NR > 1 && NF { print $1 }')
[ -n "$subs" ] || { echo "no subcommands listed by $scn --help" >&2; exit 1; }
n=0
for s in $subs; do
  "$scn" "$s" --help > /dev/null || { echo "scn $s --help failed" >&2; exit 1; }
  n=$((n + 1))
done
echo "scn: $n subcommands parse their flags"
