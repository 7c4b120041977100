#!/bin/sh
# Renders evroute's report in headless Chromium and writes a PNG of the
# whole page, to look at it as a reader would (a tool for people, not a CI
# step: evroute itself never needs a browser).
#
#   scripts/report_screenshot.sh [out/report.html] [out/report.png] [width_px]
#
# The page height is found by rendering it once at the given width (1280 px
# by default) and reading the height Chromium laid it out at; set
# REPORT_HEIGHT_PX to fix it instead. Chromium runs offline (no network, no
# sync, a throw-away profile), so a report that needs the network shows it.
set -eu

html=${1:-out/report.html}
png=${2:-out/report.png}
width=${3:-1280}

if [ ! -f "$html" ]; then
    echo "report_screenshot: $html not found: run \`evroute run\` (or \`evroute report\`) first" >&2
    exit 1
fi

browser=""
for candidate in chromium chromium-browser google-chrome google-chrome-stable; do
    if command -v "$candidate" >/dev/null 2>&1; then
        browser=$(command -v "$candidate")
        break
    fi
done
if [ -z "$browser" ]; then
    cat >&2 <<'EOF'
report_screenshot: no Chromium found (looked for chromium, chromium-browser, google-chrome).
Install one to use this script, e.g.
  Debian/Ubuntu:  sudo apt-get install chromium        (Ubuntu: chromium-browser or the snap)
  Fedora:         sudo dnf install chromium
  macOS:          brew install --cask chromium
or open the report in any browser: it is one self-contained file.
EOF
    exit 2
fi

profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT INT TERM

# The file as a URL (an absolute path, however the script was called).
case "$html" in
    /*) url="file://$html" ;;
    *) url="file://$(pwd)/$html" ;;
esac

run_browser() {
    "$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
        --disable-background-networking --disable-component-update --disable-sync \
        --hide-scrollbars --user-data-dir="$profile" "$@" 2>/dev/null
}

height=${REPORT_HEIGHT_PX:-}
if [ -z "$height" ]; then
    # The laid-out height: the DOM after layout carries it in a title the
    # page does not have, so read it from a tiny script run by
    # --dump-dom on a wrapper page that embeds the report.
    wrapper="$profile/measure.html"
    cat >"$wrapper" <<EOF
<!DOCTYPE html><html><body style="margin:0">
<iframe id="f" src="$url" style="width:${width}px;height:100px;border:0"></iframe>
<script>
document.getElementById('f').onload = function () {
  var h = this.contentDocument.documentElement.scrollHeight;
  document.body.setAttribute('data-height', h);
};
</script></body></html>
EOF
    height=$(run_browser --allow-file-access-from-files --virtual-time-budget=5000 \
        --dump-dom "file://$wrapper" | sed -n 's/.*data-height="\([0-9]*\)".*/\1/p' | head -n 1)
    height=${height:-6000}
fi

run_browser --window-size="$width,$height" --screenshot="$png" "$url"
echo "report_screenshot: $png ($width x $height px) from $html with $browser"
