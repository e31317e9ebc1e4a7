#!/usr/bin/env bash
# store-model --threshold rewrites the operating point and keeps the
# calibration it replaces; --planner-threshold stores the planner's beside
# it; a threshold outside (0, 1) fails and writes nothing.
set -euo pipefail
scn="$1"; model="$2"
dir=$(mktemp -d); trap 'rm -rf "$dir"' EXIT
"$scn" store-model --model "$model" --out "$dir/m.scnmodel" --threshold 0.37 > /dev/null
info=$("$scn" model-info --model "$dir/m.scnmodel")
# Here-strings, not `echo | grep -q`: grep -q exits at its first match, and
# under pipefail the echo it leaves writing dies of SIGPIPE and fails the
# check now and then.
grep -q '"default_threshold": 0.37' <<< "$info" || { echo "threshold not stored" >&2; exit 1; }
grep -q '"set_by_hand": true' <<< "$info" || { echo "not marked as set by hand" >&2; exit 1; }
if "$scn" store-model --model "$model" --out "$dir/bad.scnmodel" --threshold 1 2> "$dir/err"; then
  echo "threshold 1 accepted" >&2; exit 1
fi
[ ! -e "$dir/bad.scnmodel" ] || { echo "a rejected threshold wrote a file" >&2; exit 1; }
"$scn" store-model --model "$dir/m.scnmodel" --out "$dir/p.scnmodel" --planner-threshold 0.42 \
  --planner-note "sweep on scenes 101-130" > /dev/null
info=$("$scn" model-info --model "$dir/p.scnmodel")
grep -q '"planner_threshold": 0.42' <<< "$info" || { echo "planner threshold not stored" >&2; exit 1; }
grep -q '"default_threshold": 0.37' <<< "$info" || { echo "default threshold moved" >&2; exit 1; }
grep -q '"note": "sweep on scenes 101-130"' <<< "$info" || { echo "planner note not stored" >&2; exit 1; }
if "$scn" store-model --model "$model" --out "$dir/bad2.scnmodel" --planner-threshold 1 2> "$dir/err"; then
  echo "planner threshold 1 accepted" >&2; exit 1
fi
[ ! -e "$dir/bad2.scnmodel" ] || { echo "a rejected planner threshold wrote a file" >&2; exit 1; }
echo "store-model --threshold and --planner-threshold ok"
