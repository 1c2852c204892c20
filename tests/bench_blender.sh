#!/bin/sh
# tests/bench_blender.sh - `make bench-fk`: `invanim fk` against Blender's own
# BVH importer (bone heads, axes as in the file) on every CMU and Bandai BVH
# file under ../shared/data/mocap.  Usage: sh tests/bench_blender.sh BUILD_DIR
# Builds nothing (make has built BUILD_DIR/invanim).  Skips cleanly (exit 0)
# when blender or the data is absent.  IA_DATA overrides ../shared/data,
# BLENDER the blender binary, FK_EVERY the frame step (default 10: every
# 10th frame, frames 0, 10, 20, ...).  Fails (exit 1) when a file is past
# 1e-4 of its body height.
b=${1:-build}
here=$(dirname "$0")
data=${IA_DATA:-../shared/data}
blender=${BLENDER:-blender}
every=${FK_EVERY:-10}
if ! command -v "$blender" >/dev/null 2>&1; then
  echo "bench-fk: skipped: no blender (apt-get install blender)"
  exit 0
fi
if [ ! -d "$data/mocap" ]; then
  echo "bench-fk: skipped: no mocap data at $data/mocap (set IA_DATA)"
  exit 0
fi
if [ ! -x "$b/invanim" ]; then
  echo "bench-fk: $b/invanim missing (run make first)"
  exit 1
fi
files=$(find "$data/mocap" -name '*.bvh' | sort)
if [ -z "$files" ]; then
  echo "bench-fk: skipped: no .bvh files under $data/mocap"
  exit 0
fi
# shellcheck disable=SC2086
"$blender" -b --factory-startup --python-exit-code 1 -P "$here/blender_fk.py" -- \
  "$b/invanim" "$every" $files > "$b/bench_fk.log" 2>&1
rc=$?
grep -E '^(dataset |max_rel_err|.*FAIL|.*not in invanim)' "$b/bench_fk.log"
[ $rc -eq 0 ] || echo "bench-fk: FAILED (log in $b/bench_fk.log)"
exit $rc
