#!/bin/sh
# bench_keyframes.sh BUILD_DIR: from clicks to keyframes on real motion
# (make bench-keyframes).  For each clip (the clips of make bench-track,
# from ../shared/data/mocap) and 6 frames spread over it: the frame's
# joints projected through a camera (invanim project; the camera on the
# clip's +Z side, 3.5 body heights from the body's centre at that frame,
# the body 200 px tall at 320x240), fitted by invanim fit from the pose
# 0.2 s earlier (the previous keyframe of a user clicking every 0.2 s), the
# keyframe turned into BVH (invanim keyframes --only) and compared joint by
# joint (invanim fk) with the truth: the mean and the largest 3-D joint
# error as a percentage of the body's height, against the same of the
# initial pose; then the same fit from the clicks of 6 joints only (hips,
# head, hands, feet: how much the priors carry, and the fit's warning).
# Skipped without the data.
b=${1:-build}
inv="$b/invanim"
m=${IA_DATA:-../shared/data}/mocap
tag=bench-keyframes
if [ ! -d "$m/cmu" ] || [ ! -d "$m/bandai" ]; then
  echo "$tag: skipped: $m (cmu, bandai) not found (set IA_DATA)"
  exit 0
fi
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT

bvh_row() {
  awk -v i="$2" 'm == 2 && NF { if (r == i) print i, $0; r++; next }
    m == 1 && /Frame Time/ { m = 2; next } /^MOTION/ { m = 1 }' "$1"
}
# mean and largest distance between two fk outputs of one frame, % of the
# truth's height (its vertical extent)
joint_err() {
  paste "$1" "$2" | awk '{ d = sqrt(($3-$8)^2 + ($4-$9)^2 + ($5-$10)^2); s += d; if (d > m) m = d; n++
    if (n == 1 || $9 < lo) lo = $9; if (n == 1 || $9 > hi) hi = $9 }
    END { h = hi - lo; printf "%.3f %.3f\n", 100 * s / n / h, 100 * m / h }'
}

echo "$tag: clip | fits | clicks | mean / largest joint error, % of height | the init's | 6 joints clicked: mean / largest | under-determined warnings: all clicked, 6 clicked"
st=0
while read -r name file; do
  f="$m/$file"
  [ -f "$f" ] || { echo "$tag: $name: skipped (no $f)"; continue; }
  n=$(awk '/^[Ff]rames:/ { print $2; exit }' "$f")
  ft=$(awk '/^[Ff]rame [Tt]ime:/ { print $3; exit }' "$f")
  back=$(awk -v t="$ft" 'BEGIN { printf "%d", 0.2 / t + 0.5 }')
  "$inv" fk "$f" > "$tmp/all.fk" || { st=1; continue; }
  acc=""
  k=1
  while [ $k -le 6 ]; do
    fr=$(( back + (n - 1 - back) * k / 7 ))
    awk -v f="$fr" '$1 == f' "$tmp/all.fk" > "$tmp/true.fk"
    awk -v f=$((fr - back)) '$1 == f' "$tmp/all.fk" > "$tmp/init.fk"
    cam=$(awk '{ if (NR == 1 || $3 < x0) x0 = $3; if (NR == 1 || $3 > x1) x1 = $3
        if (NR == 1 || $4 < y0) y0 = $4; if (NR == 1 || $4 > y1) y1 = $4
        if (NR == 1 || $5 < z0) z0 = $5; if (NR == 1 || $5 > z1) z1 = $5 }
      END { h = y1 - y0; cx = (x0 + x1) / 2; cy = (y0 + y1) / 2; cz = (z0 + z1) / 2; d = 3.5 * h
        printf "%.3f,160,120,320,240:%.4f,%.4f,%.4f:%.4f,%.4f,%.4f", 200 * d / h, cx, cy + 0.1 * h, cz + d, cx, cy, cz }' "$tmp/true.fk")
    bvh_row "$f" $((fr - back)) > "$tmp/init.kf"
    "$inv" project "$f" --camera "$cam" --frame "$fr" -o "$tmp/clicks.txt" 2>/dev/null || { st=1; k=$((k + 1)); continue; }
    one() { # clicks -> the errors, and whether fit warned
      "$inv" fit --skeleton "$f" --camera "$cam" --points "$1" --init "$tmp/init.kf" --frame "$fr" -o "$tmp/kf.txt" 2> "$tmp/fit.err" || return 1
      "$inv" keyframes "$tmp/kf.txt" --skeleton "$f" --only -o "$tmp/kf.bvh" 2>/dev/null || return 1
      "$inv" fk "$tmp/kf.bvh" > "$tmp/fit.fk"
      echo "$(joint_err "$tmp/fit.fk" "$tmp/true.fk") $(grep -c 'warning: .* clicked joints\? give' "$tmp/fit.err")"
    }
    all=$(one "$tmp/clicks.txt") || { st=1; k=$((k + 1)); continue; }
    awk '{ n = tolower($1) } n ~ /^(hips|head|lefthand|leftwrist|hand_l|righthand|rightwrist|hand_r|leftfoot|leftankle|foot_l|rightfoot|rightankle|foot_r)$/' \
      "$tmp/clicks.txt" > "$tmp/six.txt"
    six=$(one "$tmp/six.txt") || six="- - 0"
    acc="$acc$(wc -l < "$tmp/clicks.txt") $all $(joint_err "$tmp/init.fk" "$tmp/true.fk") $(wc -l < "$tmp/six.txt") $six
"
    k=$((k + 1))
  done
  printf '%s' "$acc" | awk -v name="$name" -v tag="$tag" 'NF >= 10 { n++; c += $1; m += $2; x = $3 > x ? $3 : x; im += $5; ix = $6 > ix ? $6 : ix
      s6 += $7; if ($8 != "-") { m6 += $8; x6 = $9 > x6 ? $9 : x6; n6++ } w += $4; w6 += $10 }
    END { if (!n) { print tag ": " name ": no fit"; exit 1 }
      printf "%s: %s | %d | %.0f | %.2f / %.2f | %.2f / %.2f | %.0f joints: %.2f / %.2f | %d of %d, %d of %d\n", tag, name, n, c / n, m / n, x,
        im / n, ix, s6 / n, n6 ? m6 / n6 : 0, x6, w, n, w6, n6 }' || st=1
done <<EOF
cmu_01_01 cmu/01_01.bvh
cmu_131_03 cmu/131_03.bvh
cmu_131_01 cmu/131_01.bvh
bandai_kick bandai/dataset-1/dataset-1_kick_normal_001.bvh
bandai_walk bandai/dataset-2/dataset-2_walk_normal_001.bvh
EOF
exit $st
