#!/bin/sh
# tests/bench_previs.sh BUILD - the cost of virtual cinematography per
# output frame: invanim previs on the example scene (examples/previs,
# 465 frames at 640x360, two actors) under callgrind, the inclusive
# instructions of camera solving (ia_previs_solve_shot), assessment
# (ia_previs_assess_frame and ia_previs_assess_cut) and rendering
# (ia_render_clear and ia_render_body, both actors) divided by the frames;
# then the wall time of the same command.  Skipped without ../shared/data
# or valgrind.  Run by make bench-previs.
b=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
scene="$here/../examples/previs/scene.txt"
if [ ! -f "$here/../../shared/data/mocap/bandai/dataset-2/dataset-2_walk_normal_001.bvh" ]; then
    echo "bench-previs: skipped (no ../shared/data/mocap/bandai)"
    exit 0
fi
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ia_bpv.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
size=${PREVIS_SIZE:-640x360}
start=$(date +%s.%N)
"$b/invanim" previs "$scene" -o "$tmp/cut.y4m" --size "$size" > "$tmp/out.txt" || { echo "bench-previs: FAIL: previs"; exit 1; }
end=$(date +%s.%N)
frames=$(sed -n 's/^summary .*frames=\([0-9]*\).*/\1/p' "$tmp/out.txt")
echo "bench-previs: examples/previs/scene.txt at $size: $frames frames in $(echo "$start $end" | awk '{printf "%.2f", $2 - $1}') s (everything: motions read, FK, solving, assessment, rendering, writing)"
if ! command -v valgrind > /dev/null 2>&1 || ! command -v callgrind_annotate > /dev/null 2>&1; then
    echo "bench-previs: callgrind skipped (valgrind not installed)"
    exit 0
fi
valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" "$b/invanim" previs "$scene" -o "$tmp/cut2.y4m" \
    --size "$size" > /dev/null 2> "$tmp/vg.txt" || { echo "bench-previs: FAIL: valgrind"; exit 1; }
callgrind_annotate --inclusive=yes --threshold=100 "$tmp/cg.out" 2> /dev/null > "$tmp/ann.txt"
inc() { # the inclusive count of function $1
    grep -E "[ :*]$1( |$|\\[)" "$tmp/ann.txt" | head -n 1 | awk '{gsub(",", "", $1); print $1 + 0}'
}
total=$(sed -n 's/.*Collected : //p' "$tmp/vg.txt")
solve=$(inc ia_previs_solve_shot)
af=$(inc ia_previs_assess_frame)
ac=$(inc ia_previs_assess_cut)
rb=$(inc ia_render_body)
rc=$(inc ia_render_clear)
awk -v n="$frames" -v t="$total" -v s="$solve" -v af="$af" -v ac="$ac" -v rb="$rb" -v rc="$rc" -v size="$size" 'BEGIN {
    a = af + ac; r = rb + rc
    printf "bench-previs: callgrind instructions per output frame at %s (%d frames, x86-64 -O3):\n", size, n
    printf "bench-previs:   camera solving   %9d  (%.1f%% of rendering)\n", s / n, 100 * s / r
    printf "bench-previs:   assessment       %9d  (%.1f%% of rendering)\n", a / n, 100 * a / r
    printf "bench-previs:   rendering        %9d  (two actors, ia_render_clear + ia_render_body)\n", r / n
    printf "bench-previs:   whole command    %9d  (FK, the floor grid, the Y4M writer too)\n", t / n
    if (s <= 0 || af <= 0 || rb <= 0) { print "bench-previs: FAIL: a function was not found in the profile"; exit 1 }
}'
