#!/bin/sh
# invanim fit --prior and track --prior end to end (make test).
# fit: frame 60 of Bandai's
# dataset-1 walk projected through invanim camera's camera (24 of its 27
# nodes clicked, exact), fitted from the keyframe 0.4 s earlier (frame 48).
# Without --prior the keyframe is byte for byte the one invanim wrote
# before --prior existed (its md5, recorded with the build before it, commit a102960); with --prior (the
# walks of dataset-2's other three styles, never this clip) its mean 3-D
# joint error against the truth (invanim fk) is lower, in both modes; the
# float build agrees within a tolerance.
# track: 25 frames of dataset-2's walk rendered (the README's camera),
# keyframes at 0, 12 and 24 from the truth; without --prior the track is
# byte for byte the one invanim wrote before (md5 from a102960's build);
# with --prior (the same other-style walks) it runs, has every frame, and
# its mean error against the truth (eval_track) stays below the keyframes
# alone's (slerped).  Skipped without ../shared/data
# (IA_DATA).  Prints the N passed, N failed line run.sh reads.
b=${IA_BUILD:-build}
inv=$b/invanim
invf=$b/invanim_float
data=${IA_DATA:-../shared/data}
bd=$data/mocap/bandai
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "prior_test: FAIL: $*"; }
W=$bd/dataset-1/dataset-1_walk_normal_001.bvh
if [ ! -f "$W" ] || [ ! -d "$bd/dataset-2-styles" ]; then
  echo "prior_test: skipped (no Bandai Namco clips under $bd)"
  echo "prior_test: 0 passed, 0 failed, 1 skipped"
  exit 0
fi
w=$b/prior_test
rm -rf "$w"; mkdir -p "$w" || exit 1
DB="$(ls $bd/dataset-2-active/dataset-2_walk_active_0*.bvh $bd/dataset-2-styles/dataset-2_walk_feminine_0*.bvh $bd/dataset-2-styles/dataset-2_walk_youthful_0*.bvh)"
CAM=311.1133,160.0000,120.0000,320,240:915.0841,137.4225,-32.6532:-1.4772,60.8221,-6.0975
ml=$(grep -n "^Frame Time" "$W" | cut -d: -f1)
"$inv" project "$W" --camera $CAM --frame 60 -o "$w/all.txt" 2>/dev/null || bad "project"
grep -v -E "^(LowerArm_L|LowerLeg_R|Head) " "$w/all.txt" > "$w/pts.txt"
echo "48 $(sed -n "$((ml + 49))p" "$W")" > "$w/kf48.txt"

# without --prior: the keyframe fit wrote before (md5 of that output)
"$inv" fit --skeleton "$W" --camera $CAM --points "$w/pts.txt" --init "$w/kf48.txt" -o "$w/none.txt" 2>/dev/null || bad "fit"
sum=$(md5sum < "$w/none.txt" | cut -d' ' -f1)
if [ "$sum" = b6115ee140b782ca2962a82bdbd8dedc ]; then ok; else bad "without --prior the keyframe changed (md5 $sum)"; fi

# the mean 3-D joint error of a keyframe file against frame 60, % of the height
one() { # KF -> a one-frame BVH on stdout
  head -n $((ml - 2)) "$W"; echo "Frames: 1"; sed -n "${ml}p" "$W"; cut -d' ' -f2- "$1"
}
( head -n $((ml - 2)) "$W"; echo "Frames: 1"; sed -n "${ml}p" "$W"; sed -n "$((ml + 61))p" "$W" ) > "$w/truth.bvh"
"$inv" fk "$w/truth.bvh" > "$w/truth.fk"
err() {
  one "$1" > "$w/e.bvh"; "$inv" fk "$w/e.bvh" > "$w/e.fk"
  paste -d' ' "$w/e.fk" "$w/truth.fk" | awk '{dx=$3-$8; dy=$4-$9; dz=$5-$10; s+=sqrt(dx*dx+dy*dy+dz*dz); n++;
    if (n == 1 || $9 > hi) hi = $9; if (n == 1 || $9 < lo) lo = $9} END {printf "%.3f", 100 * s / n / (hi - lo)}'
}
e0=$(err "$w/none.txt")
for mode in eigen nearest; do
  # shellcheck disable=SC2086
  if "$inv" fit --skeleton "$W" --camera $CAM --points "$w/pts.txt" --init "$w/kf48.txt" --prior $DB --prior-mode $mode \
      -o "$w/$mode.txt" 2>/dev/null; then ok; else bad "fit --prior ($mode)"; fi
  e=$(err "$w/$mode.txt")
  echo "prior_test: frame 60 from frame 48: ${e0}% of height without --prior, ${e}% with ($mode)"
  if awk -v a="$e" -v b="$e0" 'BEGIN { exit !(a < b) }'; then ok; else bad "--prior $mode: $e% not below $e0%"; fi
done
if [ -x "$invf" ]; then
  # shellcheck disable=SC2086
  "$invf" fit --skeleton "$W" --camera $CAM --points "$w/pts.txt" --init "$w/kf48.txt" --prior $DB -o "$w/float.txt" 2>/dev/null ||
    bad "float fit --prior"
  ef=$(err "$w/float.txt"); ex=$(err "$w/eigen.txt")
  if awk -v a="$ef" -v b="$ex" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 0.5) }'; then ok
  else bad "float build $ef% against the fixed $ex%"; fi
fi
# track
ev=$b/eval_track
D2=$bd/dataset-2/dataset-2_walk_normal_001.bvh
TC=1222.27,160,120,320,240:710.5077,318.9021,1018.4735:4.1806,69.8130,-204.9210
"$inv" render "$D2" --camera $TC --frames 64:89 --textured --noise 2 -o "$w/walk.y4m" || bad "render"
awk '/^Frame Time/ { m = 1; next } m { if (f == 64 || f == 76 || f == 88) print f - 64, $0; f++ }' "$D2" > "$w/walk.kf"
"$inv" track "$w/walk.y4m" --skeleton "$D2" --camera $TC --keyframes "$w/walk.kf" -o "$w/walk_none.bvh" --quiet ||
  bad "track"
sum=$(md5sum < "$w/walk_none.bvh" | cut -d' ' -f1)
if [ "$sum" = 9d01fe8be849c2ae2c8e7dfb82cfd35e ]; then ok; else bad "without --prior the track changed (md5 $sum)"; fi
# shellcheck disable=SC2086
if "$inv" track "$w/walk.y4m" --skeleton "$D2" --camera $TC --keyframes "$w/walk.kf" -o "$w/walk_prior.bvh" --quiet \
    --prior $DB; then ok; else bad "track --prior"; fi
tml=$(grep -n "^Frame Time" "$D2" | cut -d: -f1)
{ head -n $((tml - 2)) "$D2"; echo "Frames: 25"; sed -n "${tml}p" "$D2"; sed -n "$((tml + 65)),$((tml + 89))p" "$D2"; } > "$w/walk_truth.bvh"
if [ "$(grep -c . "$w/walk_prior.bvh")" = "$(grep -c . "$w/walk_truth.bvh")" ]; then ok; else bad "track --prior: not 25 frames"; fi
if [ -x "$ev" ]; then
  l=$("$ev" "$w/walk_truth.bvh" "$w/walk_prior.bvh" --keyframes "$w/walk.kf" --label walk --camera $TC --targets none)
  l0=$("$ev" "$w/walk_truth.bvh" "$w/walk_none.bvh" --keyframes "$w/walk.kf" --label walk --camera $TC --targets none)
  pm=$(printf '%s\n' "$l" | sed -n '1s/.* mean=\([0-9.]*\)%.*| baseline.*/\1/p')
  bm=$(printf '%s\n' "$l" | sed -n '1s/.*| baseline mean=\([0-9.]*\)%.*/\1/p')
  nm=$(printf '%s\n' "$l0" | sed -n '1s/.* mean=\([0-9.]*\)%.*| baseline.*/\1/p')
  echo "prior_test: track, 25 frames: mean ${nm}% of height without --prior, ${pm}% with; keyframes alone ${bm}%"
  if awk -v a="$pm" -v b="$bm" 'BEGIN { exit !(a != "" && a < b) }'; then ok; else bad "track --prior: mean $pm% not below the keyframes' $bm%"; fi
fi
echo "prior_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
