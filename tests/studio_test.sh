#!/bin/sh
# tests/studio_test.sh BUILD - make test-studio: the studio's JS API
# (BUILD/studio/studio.js over invanim.wasm) under node against BUILD/invanim
# byte for byte (tests/studio_test.mjs), then the page in headless Chromium
# (tests/studio_browser.mjs; CHROMIUM=path, default chromium).  Skipped,
# exit 0, with a message when node or the studio build is missing; the
# browser part when Chromium or ../shared/data/mocap is.  The last line is
# the totals of both.
B=${1:-build}
NODE=${NODE:-node}
if ! command -v "$NODE" >/dev/null 2>&1; then
  echo "test-studio: skipped: no node (Debian: apt-get install nodejs)"; exit 0
fi
if [ ! -f "$B/studio/invanim.wasm" ]; then
  echo "test-studio: skipped: no $B/studio/invanim.wasm (make studio said why)"; exit 0
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mocap=${IA_SHARED:-../shared}/data/mocap
"$NODE" tests/studio_test.mjs "$B" "$tmp" "$mocap" | tee "$tmp/node.log"
chromium=${CHROMIUM:-chromium}
bvh=$mocap/cmu/01_01.bvh
if ! command -v "$chromium" >/dev/null 2>&1; then
  echo "test-studio: the browser test skipped: no $chromium (Debian: apt-get install chromium)"
elif [ ! -f "$bvh" ]; then
  echo "test-studio: the browser test skipped: no $bvh"
else
  "$NODE" tests/studio_browser.mjs "$B" "$tmp" "$bvh" "$(command -v "$chromium")" | tee "$tmp/browser.log"
fi
# a part that stopped before its totals line counts as a failure
for l in "$tmp"/*.log; do
  grep -Eq '^[0-9]+ passed, [0-9]+ failed$' "$l" || { echo "FAIL $(basename "$l" .log): stopped before its totals"; echo "0 passed, 1 failed" >> "$l"; }
done
cat "$tmp"/*.log | awk '/^[0-9]+ passed, [0-9]+ failed$/ { p += $1; f += $3 } END { printf "%d passed, %d failed\n", p, f; exit f > 0 }'
