#!/usr/bin/env bash
# Opens the page view_test.sh wrote (a shelf task: fmp-100's path and its fan) in headless Chromium
# (Debian's chromium, SwiftShader WebGL): a screenshot at t = 0 and one at t = 1 under
# OUT/screens/, then check_screens.py checks that the robot and the obstacles are drawn where the
# page says they are and that the scrubbed frame differs. Exits 77 (skipped) without chromium.
# Usage: browser_test.sh SOURCE_DIR OUT
set -uo pipefail
SRC=$1 OUT=$2
fail() { echo "browser_test: $*" >&2; exit 1; }
CHROMIUM=$(command -v chromium || command -v chromium-browser || true)
[[ -n $CHROMIUM ]] || { echo "browser_test: skipped: Debian's chromium is not installed (scripts/setup.sh installs it)"; exit 77; }
page="$OUT/browser-page"
[[ -s $OUT/page-fmp/data.js ]] || fail "$OUT/page-fmp: no page (the viewer_page test writes it)"
rm -rf "$page" "$OUT/screens" && cp -r "$OUT/page-fmp" "$page" && mkdir -p "$OUT/screens" || exit 1
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
browse() {  # browse WHAT OUTPUT T
  timeout 90 "$CHROMIUM" --headless --no-sandbox --user-data-dir="$profile" --use-angle=swiftshader --enable-unsafe-swiftshader \
    --window-size=1100,700 --hide-scrollbars --virtual-time-budget=5000 "$1" "file://$page/index.html#t=$2&size=800x560" 2>>"$OUT/screens/chromium.log"
}
for t in 0 1; do
  start=$(date +%s.%N)
  browse --screenshot="$OUT/screens/t$t.png" $t >/dev/null || fail "chromium failed (see $OUT/screens/chromium.log)"
  end=$(date +%s.%N)
  [[ -s $OUT/screens/t$t.png ]] || fail "no screenshot at t=$t"
  browse --dump-dom $t | sed -n 's/.*<pre id="fmp-status">\([^<]*\)<\/pre>.*/\1/p' >"$OUT/screens/t$t.json"
  [[ -s $OUT/screens/t$t.json ]] || fail "the page published no status at t=$t"
  echo "browser_test: t=$t: chromium start to screenshot $(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.2f", b - a }') s, page $(cat "$OUT/screens/t$t.json")"
done
/usr/bin/python3 "$SRC/tests/viewer/check_screens.py" "$OUT/screens" || fail "the screenshots are not what the page should draw (see $OUT/screens)"
echo "browser_test: ok (screenshots in $OUT/screens)"
