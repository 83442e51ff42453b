#!/usr/bin/env bash
# Remakes docs/images/demo_viewer.png, demo_viewer_selection.png and demo_report.png from `make demo`'s output: twintex view
# serves demo/textured, chromium (headless, playwright-core) takes the pictures.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
OUT=demo/textured
[[ -f $OUT/model.glb ]] || { echo "docs-screenshots: run make demo first" >&2; exit 2; }
log=$(mktemp)
"$BUILD/bin/twintex" view "$OUT" --port 0 -q >"$log" &
server=$!
trap 'kill $server 2>/dev/null; rm -f "$log" "$log.json"' EXIT
for _ in $(seq 50); do grep -q http "$log" && break; sleep 0.1; done
url=$(grep -o 'http://[^ ]*' "$log")
view=$(head -n1 demo/building/holdout.txt | awk '{print $1}')
cat >"$log.json" <<JSON
{"chromium": "/usr/bin/chromium", "node_modules": "$PWD/build/tools/viewer/node_modules",
 "viewer_url": "$url", "report_url": "${url%/viewer/*}/report.html", "view": "$view",
 "width": 800, "height": 600, "clicks": [], "screenshot": "/dev/null",
 "overview_screenshot": "docs/images/demo_viewer.png", "overview_plane": 1,
 "overview_tinted_screenshot": "docs/images/demo_viewer_selection.png",
 "report_screenshot": "docs/images/demo_report.png"}
JSON
node tests/viewer/browser_check.mjs "$log.json"
echo "docs-screenshots: docs/images/demo_viewer.png, demo_viewer_selection.png, demo_report.png"
