#!/usr/bin/env bash
# End-to-end test of the page (docs/telemetry.md): diffctl run on the simulated robot
# with the page on an ephemeral loopback port, then web/tests/e2e/e2e.mjs in
# headless Chromium (/usr/bin/chromium, never a downloaded browser): the page
# loads, draws the field and the robot, a click sends a set_point and the
# reported pose moves towards it, HALT stops it; a screenshot is saved.
#   usage: tests/web/e2e.sh [BIN] [SCREENSHOT]
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=${1:-build/bin/diffctl}
shot=${2:-out/e2e.png}
tmp=$(mktemp -d)
"$bin" run --no-listen --http 127.0.0.1:0 --duration 120 --web-root web/dist > "$tmp/out" 2> "$tmp/err" &
pid=$!
trap 'kill "$pid" 2> /dev/null || true; wait "$pid" 2> /dev/null || true; rm -rf "$tmp"' EXIT
url=""
for _ in $(seq 200); do
  url=$(grep -o 'http://127.0.0.1:[0-9]*/' "$tmp/err" || true)
  [ -n "$url" ] && break
  sleep 0.05
done
if [ -z "$url" ]; then
  echo "e2e: diffctl run did not start:" >&2
  cat "$tmp/err" >&2
  exit 1
fi
mkdir -p "$(dirname "$shot")"
(cd web && node tests/e2e/e2e.mjs --url "$url" --expect-motion --screenshot "$OLDPWD/$shot")
echo "e2e: passed against $url; screenshot $shot"
