#!/usr/bin/env bash
# Render a report.html in headless Chromium (Debian's package) and save a full-page screenshot.
#   scripts/screenshot_report.sh results/report.html results/report.png [height_px]
# Installs chromium with apt-get when it is missing (needs root). Not run by the unit tests.
set -euo pipefail
html=$(realpath "${1:-results/report.html}")
png=$(realpath -m "${2:-results/report.png}")
height=${3:-20000}
if ! command -v chromium >/dev/null 2>&1; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking \
  --disable-component-update --disable-sync --hide-scrollbars --user-data-dir="$profile" \
  --window-size=1280,"$height" --screenshot="$png" "file://$html" 2>/dev/null
echo "screenshot: $png"
