#!/bin/sh
# tests/routines_small.sh - the make-test case of tests/bench_routines.py:
# two routines of real Bandai Namco motion (one fold), recognised by
# `invanim recognize` with primitives learned from other takes.  Skips
# cleanly without python3 or ../shared/data.  Last line: "N passed, N failed".
py=${PYTHON:-python3}
if ! command -v "$py" > /dev/null 2>&1; then
  echo "routines_small: skipped: no $py"
  echo "routines_small: 0 passed, 0 failed, 1 skipped"
  exit 0
fi
exec "$py" tests/bench_routines.py "${IA_BUILD:-build}" --small
