#!/bin/sh
# newcomer_test.sh BUILD_DIR: the path from video to keyframes and the
# newcomer's complaints, end to end through the CLI.
#  - project -> fit -> keyframes round trip: a frame's joints projected to
#    clicks, fitted from the pose 0.2 s earlier, the result turned into BVH
#    and its joints compared with the truth's (built-in motion, and a CMU
#    clip when ../shared is there);
#  - fit --frame, the under-determined warning;
#  - keyframes: keyframe rows exact, rows between them interpolated;
#  - a camera that does not see the body: render, fit, track and project
#    refuse it, nothing written;
#  - motions with a missing directory.
b=${1:-build}
inv="$b/invanim"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0
check() {
  if eval "$2"; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "newcomer_test: FAIL: $1"; fi
}
DATA=${IA_DATA:-../shared/data}

# mean and max 3-D distance between the joints of two `invanim fk` outputs
# of one frame, as a percentage of the truth's height (max y - min y)
joint_err() {
  paste "$1" "$2" | awk '{ d = sqrt(($3-$8)^2 + ($4-$9)^2 + ($5-$10)^2); s += d; if (d > m) m = d; n++
    if (n == 1 || $9 < lo) lo = $9; if (n == 1 || $9 > hi) hi = $9 }
    END { h = hi - lo; printf "%.3f %.3f\n", 100 * s / n / h, 100 * m / h }'
}

# row N of a BVH's MOTION as a keyframe line with index N
bvh_row() {
  awk -v i="$2" 'm == 2 && NF { if (r == i) print i, $0; r++; next }
    m == 1 && /Frame Time/ { m = 2; next } /^MOTION/ { m = 1 }' "$1"
}

# round_trip TAG BVH CAMERA FRAME BACK MEAN_MAX: project FRAME, fit from
# FRAME - BACK, keyframes --only, fk; the mean joint error below MEAN_MAX %
round_trip() {
  t=$1 bvh=$2 cam=$3 f=$4 back=$5 lim=$6
  "$inv" project "$bvh" --camera "$cam" --frame "$f" -o "$tmp/$t.clicks" 2> "$tmp/$t.perr"
  r1=$?
  bvh_row "$bvh" $((f - back)) > "$tmp/$t.init"
  "$inv" fit --skeleton "$bvh" --camera "$cam" --points "$tmp/$t.clicks" --init "$tmp/$t.init" \
    --frame "$f" -o "$tmp/$t.kf" 2> "$tmp/$t.ferr"
  r2=$?
  "$inv" keyframes "$tmp/$t.kf" --skeleton "$bvh" --only -o "$tmp/$t.bvh" 2> "$tmp/$t.kerr"
  r3=$?
  "$inv" fk "$tmp/$t.bvh" | sed "s/^0 /$f /" > "$tmp/$t.fit.fk"
  "$inv" fk "$bvh" | awk -v f="$f" '$1 == f' > "$tmp/$t.true.fk"
  e=$(joint_err "$tmp/$t.fit.fk" "$tmp/$t.true.fk")
  init_e=$("$inv" fk "$bvh" | awk -v f=$((f - back)) '$1 == f' > "$tmp/$t.init.fk"; joint_err "$tmp/$t.init.fk" "$tmp/$t.true.fk")
  echo "newcomer_test: $t: frame $f from frame $((f - back)): $(wc -l < "$tmp/$t.clicks") clicks; mean, max joint error $e % of the height (the init: $init_e %)"
  check "$t: project, fit, keyframes exit 0" '[ $r1 -eq 0 ] && [ $r2 -eq 0 ] && [ $r3 -eq 0 ]'
  check "$t: the fit keeps --frame's index" '[ "$(cut -d" " -f1 "$tmp/$t.kf")" = "$f" ]'
  check "$t: every joint clicked, one line each" '[ "$(wc -l < "$tmp/$t.clicks")" -eq "$(wc -l < "$tmp/$t.true.fk")" ]'
  check "$t: no under-determined warning with every joint clicked" '! grep -q "warning" "$tmp/$t.ferr"'
  check "$t: the fit recovers the pose (mean joint error < $lim % of the height, the largest below the init's)" \
    'echo "$e $init_e" | awk -v l="$lim" "{ exit !(\$1 < l && \$2 < \$4) }"'
}

"$inv" motions "$tmp" > /dev/null || exit 1
CAM=300,160,120,320,240:0,100,340:0,95,0
round_trip builtin "$tmp/train_wave_1.bvh" "$CAM" 40 5 1.0
if [ -f "$DATA/mocap/cmu/01_01.bvh" ]; then
  round_trip cmu_01_01 "$DATA/mocap/cmu/01_01.bvh" "500,160,120,320,240:9.4,16,60:9.4,14,-17" 100 24 2.0
else
  echo "newcomer_test: cmu_01_01: skipped (no $DATA/mocap/cmu/01_01.bvh)"
fi

# the projection against fk's joints through a pinhole computed here in
# double precision (eye 0,100,340, target 0,95,0, f 300, centre 160,120)
"$inv" project "$tmp/train_wave_1.bvh" --camera "$CAM" --frame 40 > "$tmp/p40.txt" 2> /dev/null
"$inv" fk "$tmp/train_wave_1.bvh" | awk '$1 == 40' > "$tmp/fk40.txt"
perr=$(awk 'BEGIN { ex = 0; ey = 100; ez = 340; fx = 0; fy = -5; fz = -340; l = sqrt(fx*fx + fy*fy + fz*fz)
    fx /= l; fy /= l; fz /= l; rx = -fz; ry = 0; rz = fx; l = sqrt(rx*rx + rz*rz); rx /= l; rz /= l
    ux = ry*fz - rz*fy; uy = rz*fx - rx*fz; uz = rx*fy - ry*fx }
  FNR == NR { x[$2] = $3; y[$2] = $4; z[$2] = $5; next }
  { dx = x[$1] - ex; dy = y[$1] - ey; dz = z[$1] - ez; zc = dx*fx + dy*fy + dz*fz
    u = 160 + 300 * (dx*rx + dy*ry + dz*rz) / zc; v = 120 - 300 * (dx*ux + dy*uy + dz*uz) / zc
    e = sqrt((u - $2)^2 + (v - $3)^2); if (e > m) m = e; n++ }
  END { printf "%d %.4f\n", n, m }' "$tmp/fk40.txt" "$tmp/p40.txt")
echo "newcomer_test: project against a double-precision pinhole: $perr (joints, largest distance in px)"
check "project: every joint within 0.01 px of the pinhole" 'echo "$perr" | awk "{ exit !(\$1 == 20 && \$2 < 0.01) }"'
check "project: lines are 'joint x y'" 'awk "NF != 3 || \$2 !~ /^[0-9.]+\$/ || \$3 !~ /^[0-9.]+\$/ { bad = 1 } END { exit bad }" "$tmp/builtin.clicks"'

# ---- fit: the under-determined warning ----
grep '^RightForeArm_end ' "$tmp/builtin.clicks" > "$tmp/one.clicks"
"$inv" fit --skeleton "$tmp/train_wave_1.bvh" --camera "$CAM" --points "$tmp/one.clicks" -o "$tmp/one.kf" 2> "$tmp/err"
check "fit from one click: warns, naming how many joints it needed" \
  '[ $? -eq 0 ] && grep -q "warning: 1 clicked joint gives 2 coordinates for the [0-9]* pose parameters it moves; at least [0-9]* clicked joints are needed" "$tmp/err"'
check "fit without --frame: index 0 as before" '[ "$(cut -d" " -f1 "$tmp/one.kf")" = 0 ]'
"$inv" fit --skeleton "$tmp/train_wave_1.bvh" --camera "$CAM" --points "$tmp/one.clicks" --frame x -o "$tmp/x.kf" 2> "$tmp/err"
check "fit --frame x: usage error, nothing written" '[ $? -eq 2 ] && grep -q -- "--frame" "$tmp/err" && [ ! -e "$tmp/x.kf" ]'

# ---- keyframes: rows exact at the keyframes, interpolated between ----
{ bvh_row "$tmp/train_wave_1.bvh" 10 | sed 's/^10 /2 /'; bvh_row "$tmp/train_wave_1.bvh" 40 | sed 's/^40 /6 /'; } > "$tmp/two.kf"
"$inv" keyframes "$tmp/two.kf" --skeleton "$tmp/train_wave_1.bvh" -o "$tmp/two.bvh" 2> "$tmp/err"
check "keyframes: exit 0, a BVH of 7 frames (0..6)" '[ $? -eq 0 ] && grep -q "^Frames: 7" "$tmp/two.bvh"'
rows() { awk 'm == 2 && NF { print; next } m == 1 && /Frame Time/ { m = 2 } /^MOTION/ { m = 1 }' "$1"; }
rows "$tmp/two.bvh" > "$tmp/two.rows"
# same numbers to Q16.16 (half a step, 8e-6: the keyframe file has 4 decimals,
# the BVH 6): row R of A, row S of B
same_row() { awk -v r="$2" -v s="$4" 'FNR == 1 { f++ } f == 1 && FNR == r { n = split($0, a) } f == 2 && FNR == s { m = split($0, c) }
  END { if (n == 0 || n != m) exit 1; for (k = 1; k <= n; k++) if ((a[k] - c[k])^2 > 8e-6^2) exit 1 }' "$1" "$3"; }
cut -d" " -f2- "$tmp/two.kf" > "$tmp/two.vals"
check "keyframes: frames 0..2 hold the first keyframe, 6 is the second, exactly" \
  'same_row "$tmp/two.rows" 1 "$tmp/two.vals" 1 && same_row "$tmp/two.rows" 3 "$tmp/two.vals" 1 && same_row "$tmp/two.rows" 7 "$tmp/two.vals" 2'
# frame 4 is halfway: its root position the mean of the keyframes' (linear)
check "keyframes: the middle frame's root position is the keyframes' mean" \
  'paste -d" " "$tmp/two.rows" | awk "NR == 3 { for (k = 1; k <= 3; k++) a[k] = \$k } NR == 7 { for (k = 1; k <= 3; k++) c[k] = \$k } NR == 5 { for (k = 1; k <= 3; k++) m[k] = \$k } END { for (k = 1; k <= 3; k++) if ((m[k] - (a[k] + c[k]) / 2)^2 > 1e-8) exit 1 }"'
# the middle frame's joints lie between the keyframes' (slerp of each joint)
"$inv" fk "$tmp/two.bvh" > "$tmp/two.fk"
check "keyframes: the interpolated wrist moves monotonically between the keyframes" \
  'awk "\$2 == \"RightForeArm_end\" && \$1 >= 2 { y[\$1] = \$4 } END { s = y[6] > y[2] ? 1 : -1; for (i = 3; i <= 6; i++) if (s * (y[i] - y[i-1]) < 0) exit 1 }" "$tmp/two.fk"'
{ bvh_row "$tmp/train_wave_1.bvh" 40 | sed 's/^40 /6 /'; bvh_row "$tmp/train_wave_1.bvh" 10 | sed 's/^10 /2 /'; } > "$tmp/rev.kf"
"$inv" keyframes "$tmp/rev.kf" --skeleton "$tmp/train_wave_1.bvh" -o "$tmp/rev.bvh" 2> "$tmp/err"
check "keyframes out of order: the file and line named, nothing written" \
  '[ $? -eq 1 ] && grep -q "rev.kf:2:" "$tmp/err" && [ ! -e "$tmp/rev.bvh" ]'
"$inv" keyframes "$tmp/rev.kf" --skeleton "$tmp/train_wave_1.bvh" --only -o "$tmp/rev.bvh" 2> "$tmp/err"
check "keyframes --only: any order, one row each" '[ $? -eq 0 ] && grep -q "^Frames: 2" "$tmp/rev.bvh"'
echo "0 1 2 3" > "$tmp/short.kf"
"$inv" keyframes "$tmp/short.kf" --skeleton "$tmp/train_wave_1.bvh" -o "$tmp/short.bvh" 2> "$tmp/err"
check "keyframes with too few values: the line named" '[ $? -eq 1 ] && grep -q "short.kf:1:" "$tmp/err" && [ ! -e "$tmp/short.bvh" ]'

# ---- a camera that does not see the body ----
AWAY=300,160,120,320,240:0,100,340:0,100,700
"$inv" render "$tmp/train_wave_1.bvh" --camera "$AWAY" -o "$tmp/away.y4m" 2> "$tmp/err"
check "render: a camera looking away is an error, nothing written" \
  '[ $? -eq 1 ] && grep -q "sees no part of the body" "$tmp/err" && [ ! -e "$tmp/away.y4m" ]'
"$inv" render "$tmp/train_wave_1.bvh" --camera "$AWAY" --stick -o "$tmp/away.y4m" 2> "$tmp/err"
check "render --stick: the same" '[ $? -eq 1 ] && [ ! -e "$tmp/away.y4m" ]'
"$inv" render "$tmp/train_wave_1.bvh" --camera "300,160,120,320,240:0,100,340:200,95,0" --frames 0:2 -o "$tmp/edge.y4m" 2> "$tmp/err"
check "render: a body partly in view still renders" '[ $? -eq 0 ] && [ -s "$tmp/edge.y4m" ]'
"$inv" project "$tmp/train_wave_1.bvh" --camera "$AWAY" --frame 3 -o "$tmp/away.txt" 2> "$tmp/err"
check "project: no joint in view is an error, nothing written" '[ $? -eq 1 ] && grep -q "no joint is in view" "$tmp/err" && [ ! -e "$tmp/away.txt" ]'
"$inv" fit --skeleton "$tmp/train_wave_1.bvh" --camera "$AWAY" --points "$tmp/builtin.clicks" -o "$tmp/away.kf" 2> "$tmp/err"
check "fit: a camera that does not see the initial pose is an error" '[ $? -eq 1 ] && grep -q "sees no joint of the initial pose" "$tmp/err" && [ ! -e "$tmp/away.kf" ]'
awk '{ print $1, $2 + 1000, $3 }' "$tmp/builtin.clicks" > "$tmp/off.clicks"
"$inv" fit --skeleton "$tmp/train_wave_1.bvh" --camera "$CAM" --points "$tmp/off.clicks" -o "$tmp/off.kf" 2> "$tmp/err"
check "fit: clicks all outside the image are an error" '[ $? -eq 1 ] && grep -q "none of the .* clicked points is inside" "$tmp/err" && [ ! -e "$tmp/off.kf" ]'
"$inv" render "$tmp/train_wave_1.bvh" --camera "$CAM" --frames 0:3 -o "$tmp/three.y4m" 2> /dev/null
bvh_row "$tmp/train_wave_1.bvh" 0 > "$tmp/k0.kf"
"$inv" track "$tmp/three.y4m" --skeleton "$tmp/train_wave_1.bvh" --camera "$AWAY" --keyframes "$tmp/k0.kf" -o "$tmp/away.bvh" --quiet 2> "$tmp/err"
check "track: a camera that does not see a keyframe is an error naming its line" \
  '[ $? -eq 1 ] && grep -q "k0.kf:1: --camera: the camera sees no joint of keyframe 0" "$tmp/err" && [ ! -e "$tmp/away.bvh" ]'

# ---- render --background: BVH frame f over video frame f (looping) ----
# a 5-frame mono background, frame i all gray 20 i + 10; tests/arm.bvh's
# motion repeated to 12 frames; the output's first luma byte is background
bgv() { printf 'YUV4MPEG2 W32 H24 F25:1 Cmono\n'; i=0
  while [ $i -lt 5 ]; do printf 'FRAME\n'; head -c 768 /dev/zero | tr '\0' "\\$(printf %o $((i * 20 + 10)))"; i=$((i + 1)); done; }
bgv > "$tmp/bg.y4m"
awk '/^Frames:/ { print "Frames: 12"; next } m && NF { row[n++] = $0; next } { print } /^Frame Time/ { m = 1 }
  END { for (i = 0; i < 12; i++) print row[i % n] }' tests/arm.bvh > "$tmp/arm12.bvh"
first_luma() { od -An -tu1 -j $(( $(head -1 "$1" | wc -c) + 6 )) -N1 "$1" | tr -d ' '; }
all_luma() { # the first luma byte of every frame
  hl=$(head -1 "$1" | wc -c); n=$(( ($(wc -c < "$1") - hl) / (6 + 32 * 24 * 3 / 2) )); k=0
  while [ $k -lt $n ]; do od -An -tu1 -j $(( hl + k * (6 + 1152) + 6 )) -N1 "$1" | tr -d ' \n'; printf ' '; k=$((k + 1)); done; }
BGCAM=40,16,12,32,24:0,5,60:0,5,0
"$inv" render "$tmp/arm12.bvh" --camera "$BGCAM" --background "$tmp/bg.y4m" --frames 3:4 -o "$tmp/bg3.y4m" 2> "$tmp/err"
check "render --background --frames 3:4: over video frame 3" '[ $? -eq 0 ] && [ "$(first_luma "$tmp/bg3.y4m")" = 70 ]'
"$inv" render "$tmp/arm12.bvh" --camera "$BGCAM" --background "$tmp/bg.y4m" --frames 7:8 -o "$tmp/bg7.y4m" 2> "$tmp/err"
check "render --background --frames 7:8: over video frame 2 (7 mod its 5)" '[ $? -eq 0 ] && [ "$(first_luma "$tmp/bg7.y4m")" = 50 ]'
"$inv" render "$tmp/arm12.bvh" --camera "$BGCAM" --background "$tmp/bg.y4m" --frames 1:12 --step 4 -o "$tmp/bgs.y4m" 2> "$tmp/err"
check "render --background --step 4 from 1: video frames 1, 0, 4 (1, 5, 9 mod 5)" '[ "$(all_luma "$tmp/bgs.y4m")" = "30 10 90 " ]'
"$inv" render "$tmp/arm12.bvh" --camera "$BGCAM" --background "$tmp/bg.y4m" -o "$tmp/bga.y4m" 2> "$tmp/err"
check "render --background, every frame: 0..4 then looping" '[ "$(all_luma "$tmp/bga.y4m")" = "10 30 50 70 90 10 30 50 70 90 10 30 " ]'

# ---- motions: a missing directory is named ----
"$inv" motions "$tmp/nosuchdir" > /dev/null 2> "$tmp/err"
check "motions: a missing directory named (not a temporary file)" \
  '[ $? -eq 1 ] && grep -q "motions: $tmp/nosuchdir: No such file or directory (DIR must be an existing directory" "$tmp/err" && ! grep -q "temporary" "$tmp/err"'

# ---- help: what each command says about itself ----
for c in flow demo motions render project keyframes fit track watch parse recognize learn classify; do
  "$inv" "$c" --help > "$tmp/h" 2>&1
  check "$c --help: exit 0, usage and an exit-status section" '[ $? -eq 0 ] && grep -q "usage: invanim $c" "$tmp/h" && grep -q "^Exit status:" "$tmp/h"'
done
"$inv" --help > "$tmp/h"
check "invanim --help lists project and keyframes" 'grep -q "^  project " "$tmp/h" && grep -q "^  keyframes " "$tmp/h"'
check "invanim --help: flow takes PPM, learn and classify take .y4m" 'grep -q "^  flow .*PGM/PPM" "$tmp/h" && grep -q "^  learn .*\.y4m" "$tmp/h" && grep -q "^  classify .*\.y4m" "$tmp/h"'
"$inv" demo --help > "$tmp/h"
check "invanim demo --help says it is not make demo" 'grep -q "not .make demo." "$tmp/h"'

# ---- --camera auto[:SHOT]: the still camera invanim camera gives ----
mkdir -p "$tmp/am" && "$inv" motions "$tmp/am" > /dev/null 2>&1
am="$tmp/am/train_wave_1.bvh"
acam=$("$inv" camera "$am" --shot medium 2> /dev/null)
"$inv" render "$am" --camera auto:medium -o "$tmp/auto.y4m" 2> "$tmp/auto.err"; arc=$?
"$inv" render "$am" --camera "$acam" -o "$tmp/auto_explicit.y4m" 2> /dev/null
check "render --camera auto:medium is invanim camera --shot medium's camera (the same frames, the string on stderr)" \
  '[ $arc -eq 0 ] && [ -n "$acam" ] && cmp -s "$tmp/auto.y4m" "$tmp/auto_explicit.y4m" && grep -q -- "--camera auto:medium: $acam\$" "$tmp/auto.err"'
"$inv" render "$am" --camera auto --frames 10:20 -o "$tmp/auto2.y4m" 2> /dev/null; a2=$?
lcam=$("$inv" camera "$am" --frames 10:20 2> /dev/null)
"$inv" render "$am" --camera "$lcam" --frames 10:20 -o "$tmp/auto2e.y4m" 2> /dev/null
check "render --camera auto frames --frames' range (a long shot by default)" '[ $a2 -eq 0 ] && cmp -s "$tmp/auto2.y4m" "$tmp/auto2e.y4m"'
"$inv" render "$am" --camera auto:wide -o "$tmp/auto3.y4m" 2> "$tmp/auto3.err"; a3=$?
check "--camera auto:wide: exit 2, the sizes named, nothing written" '[ $a3 -eq 2 ] && grep -q "not a shot size" "$tmp/auto3.err" && [ ! -e "$tmp/auto3.y4m" ]'
"$inv" project "$am" --camera auto:medium --frame 40 -o "$tmp/auto.clicks" 2> /dev/null
"$inv" fit --skeleton "$am" --camera auto:medium --points "$tmp/auto.clicks" --frame 40 -o "$tmp/auto.kf" 2> /dev/null; a4=$?
"$inv" track "$tmp/auto.y4m" --skeleton "$am" --camera auto:medium --keyframes "$tmp/auto.kf" -o "$tmp/auto_t.bvh" --quiet 2> /dev/null; a5=$?
check "project, fit and track take --camera auto:medium too" '[ $a4 -eq 0 ] && [ -s "$tmp/auto.kf" ] && [ $a5 -eq 0 ] && [ -s "$tmp/auto_t.bvh" ]'

# ---- invanim.c: its table of contents lists every section, in order ----
toc=$(awk '/^ \* Sections/ { t = 1; next } t && /^ \*\// { exit } t && /^ \* +[0-9]+\. / { sub(/^ \* +/, ""); sub(/\..*/, ""); printf "%s ", $0 }' invanim.c)
secs=$(awk 'prev ~ /^\/\* =+$/ && /^ \* [0-9]+\. / { sub(/^ \* /, ""); sub(/\..*/, ""); printf "%s ", $0 } { prev = $0 }' invanim.c)
check "invanim.c: the table of contents ($toc) lists the sections ($secs)" '[ -n "$secs" ] && [ "$toc" = "$secs" ]'
nomark=$(awk 'prev ~ /^\/\* =+$/ && /^ \* [0-9]+\. / { n = $2; h = ""; inh = 1 } inh { h = h $0 } inh && /=+ \*\/$/ { if (h !~ /paper|chapter|eq\.|Fig\.|Table/) printf "%s", n; inh = 0 } { prev = $0 }' invanim.c)
check "invanim.c: every section's header says what of the paper it implements (or that it is not from it)${nomark:+; not: $nomark}" '[ -z "$nomark" ]'

echo "newcomer_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
