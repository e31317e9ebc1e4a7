#!/usr/bin/env bash
# A picture of the episode viewer on a recording: `scn view FILE` on a free
# loopback port and headless Chromium (software WebGL) on the page at
# fraction T of the episode (0 its start, 1 its end).
#
#   scripts/viewer_screenshot.sh FILE.mcap OUT.png [T (default 0.5)] [WxH (default 1200,800)]
# Run after scripts/build.sh (the viewer is bundled into build/viewer).
set -euo pipefail
cd "$(dirname "$0")/.."
FILE="$1"
OUT="$2"
T="${3:-0.5}"
SIZE="${4:-1200,800}"
SCN="${SCN_BUILD_DIR:-build}/tools/scn/scn"
PORT_FILE="$(mktemp -u /tmp/scn_view_port.XXXXXX)"
"$SCN" view "$FILE" --port 0 --port-file "$PORT_FILE" > /dev/null &
SERVER=$!
trap 'kill "$SERVER" 2>/dev/null || true; rm -f "$PORT_FILE"' EXIT
for _ in $(seq 1 100); do [ -s "$PORT_FILE" ] && break; sleep 0.1; done
PORT="$(cut -d= -f2 "$PORT_FILE")"
chromium --headless=new --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader \
  --hide-scrollbars --window-size="$SIZE" --virtual-time-budget=8000 \
  --screenshot="$OUT" "http://127.0.0.1:$PORT/?file=episode.mcap&t=$T" > /dev/null 2>&1
echo "wrote $OUT (t=$T of $FILE)"
