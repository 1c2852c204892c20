#!/bin/sh
# tests/bench.sh - `make bench`: invanim's Lucas-Kanade against OpenCV on the
# Middlebury pairs.  Usage: sh tests/bench.sh BUILD_DIR PYTHON
# Builds nothing (make has built BUILD_DIR/invanim); skips cleanly when the
# data or cv2 is absent.  IA_DATA overrides ../shared/data; BENCH_REPEAT and
# BENCH_RUNS override the repeat count (10) and the timed runs (3).
b=${1:-build}
py=${2:-/usr/bin/python3}
here=$(dirname "$0")
data=${IA_DATA:-../shared/data}
mb=$data/middlebury
[ -d "$mb" ] || mb=$data
if [ ! -f "$mb/Venus/flow10.flo" ]; then
  echo "bench: skipped: no Middlebury data at $data/middlebury (set IA_DATA)"
  exit 0
fi
if ! "$py" -c 'import cv2, numpy' >/dev/null 2>&1; then
  echo "bench: skipped: $py cannot import cv2 and numpy"
  exit 0
fi
if [ ! -x "$b/invanim" ]; then
  echo "bench: note: $b/invanim missing; OpenCV half only"
fi
exec "$py" "$here/bench_flow.py" "$b" "$mb" --repeat "${BENCH_REPEAT:-10}" --runs "${BENCH_RUNS:-3}"
