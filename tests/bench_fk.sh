#!/bin/sh
# make bench-fk: forward kinematics speed (frames per second; instructions
# per frame from callgrind when valgrind is there), then invanim fk against
# Blender's BVH importer (tests/bench_blender.sh, skipped without blender).
b=${1:-build}
d=${IA_DATA:-../shared/data}
clip="$d/mocap/cmu/01_01.bvh"
if [ ! -f "$clip" ]; then
  echo "bench-fk: skipped: $clip not found (set IA_DATA)"
else
  "$b/bench_fk" "$clip" 20 || exit 1
  if command -v valgrind >/dev/null 2>&1; then
    i1=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null "$b/bench_fk" "$clip" 1 2>&1 | sed -n 's/.*Collected : //p')
    i2=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null "$b/bench_fk" "$clip" 2 2>&1 | sed -n 's/.*Collected : //p')
    n=$(grep -i -m1 '^ *frames:' "$clip" | tr -dc '0-9')
    echo "bench-fk: callgrind: $(( (i2 - i1) / n )) instructions per frame (channels to pose + FK, 2 repeats minus 1, over $n frames)"
  else
    echo "bench-fk: callgrind skipped: valgrind not installed"
  fi
fi
sh tests/bench_blender.sh "$b"
