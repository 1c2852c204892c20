#!/bin/sh
# tests/studio_test.sh BUILD - make test-studio: the studio's JS API
# (BUILD/studio/studio.js over invanim.wasm) under node against BUILD/invanim
# byte for byte (tests/studio_test.mjs).  Skipped, exit 0, with a message
# when node or the studio build is missing; the data checks skip without
# ../shared/data/mocap.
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
"$NODE" tests/studio_test.mjs "$B" "$tmp" "${IA_SHARED:-../shared}/data/mocap"
