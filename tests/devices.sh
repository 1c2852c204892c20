#!/bin/sh
# Real-device checks of the V4L2 port (make test-devices).
#
# For each /dev/video* that exists, capture a few frames through
# BUILD_DIR/tests/test_v4l2 --device DEV --frames N and report what was
# negotiated (size, pixel format, API) and how the capture went.  Nodes that
# are not usable capture devices (UVC metadata nodes, output or codec
# devices, cameras offering no format ia_v4l2 reads) are reported as skipped.
# Without any /dev/video*: "test-devices: skipped: no /dev/video*", exit 0.
#
# Usage: tests/devices.sh [BUILD_DIR] [FRAMES]
# Exit status non-zero when a capture device failed.

B=${1:-build}
FRAMES=${2:-10}
BIN="$B/tests/test_v4l2"

found=0
for d in /dev/video*; do
  [ -e "$d" ] && found=1 && break
done
if [ "$found" -eq 0 ]; then
  echo "test-devices: skipped: no /dev/video*"
  exit 0
fi
if [ ! -x "$BIN" ]; then
  echo "test-devices: FAIL: $BIN not built (make $BIN)"
  exit 1
fi

ok=0; failed=0; skipped=0
for d in /dev/video*; do
  [ -e "$d" ] || continue
  if [ ! -c "$d" ]; then
    echo "test-devices: $d: skipped: not a character device"
    skipped=$((skipped + 1))
    continue
  fi
  out=$("$BIN" --device "$d" --frames "$FRAMES" 2>&1); rc=$?
  printf '%s\n' "$out" | sed 's/^/   /'
  case $rc in
    0) echo "test-devices: $d: ok"; ok=$((ok + 1)) ;;
    77) echo "test-devices: $d: skipped: not a usable capture device"; skipped=$((skipped + 1)) ;;
    *) echo "test-devices: $d: FAIL (exit $rc)"; failed=$((failed + 1)) ;;
  esac
done
echo "test-devices: $ok ok, $failed failed, $skipped skipped"
[ "$failed" -eq 0 ]
