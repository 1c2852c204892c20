#!/bin/sh
# tests/cli_test.sh - the command-line tool end to end: output formats the
# issues spell out, exit statuses, error messages naming the file and line,
# and no partial output file after an error.  Run by `make test` (through
# tests/run.sh) with IA_BUILD naming the build directory.  Last line:
# "N passed, N failed".
b=${IA_BUILD:-build}
inv="$b/invanim"
B_EX="$b/examples/"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ia_cli.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "cli_test: FAIL: $*" >&2; }
check() { if eval "$2"; then ok; else bad "$1"; fi; }

# A two-link arm along +X, rotated by Zrotation: closed-form positions.
cat > "$tmp/arm.bvh" <<'EOF'
HIERARCHY
ROOT Base
{
	OFFSET 0 0 0
	CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
	JOINT Upper Arm
	{
		OFFSET 10 0 0
		CHANNELS 3 Zrotation Yrotation Xrotation
		End Site
		{
			OFFSET 5 0 0
		}
	}
}
MOTION
Frames: 3
Frame Time: 0.04
1 2 3 0 0 0 0 0 0
1 2 3 90 0 0 0 0 0
0 0 0 0 0 0 90 0 0
EOF

# ---- fk: `frame joint x y z`, every joint and End Site, --every ----
"$inv" fk "$tmp/arm.bvh" > "$tmp/fk.txt" 2> "$tmp/err"
check "fk exit 0" '[ $? -eq 0 ]'
check "fk line count (3 frames x 3 nodes)" '[ "$(wc -l < "$tmp/fk.txt")" -eq 9 ]'
check "fk frame 0 end site" 'grep -q "^0 Upper Arm_end 16.000000 2.000000 3.000000$" "$tmp/fk.txt"'
check "fk frame 1 rotated 90 about Z" 'grep -q "^1 Upper Arm 1.000000 12.000000 3.000000$" "$tmp/fk.txt"'
check "fk frame 2 child rotation" 'grep -q "^2 Upper Arm_end 10.000000 5.000000 0.000000$" "$tmp/fk.txt"'
"$inv" fk "$tmp/arm.bvh" --every 2 > "$tmp/fk2.txt"
check "fk --every 2 keeps frames 0 and 2" '[ "$(cut -d" " -f1 "$tmp/fk2.txt" | sort -u | tr "\n" " ")" = "0 2 " ]'
sed 's/^1 2 3 90 0 0 0 0 0$/1 2 3 90 0 0 0 0/' "$tmp/arm.bvh" > "$tmp/short.bvh"
"$inv" fk "$tmp/short.bvh" > /dev/null 2> "$tmp/err"
check "fk wrong channel count: exit 1" '[ $? -eq 1 ]'
check "fk wrong channel count: names file and line" 'grep -q "short.bvh:20:" "$tmp/err"'
"$inv" fk "$tmp/arm.bvh" --every 0 > /dev/null 2>&1
check "fk --every 0: usage error" '[ $? -eq 2 ]'

# ---- flow: one `x y status err` per input point, in order ----
"$inv" demo -o "$tmp/demo.ppm" > "$tmp/demo.txt" 2>&1
check "demo runs" '[ $? -eq 0 ] && [ -s "$tmp/demo.ppm" ]'
cam="200,80,60,160,120:0,5,60:0,5,0"
"$inv" render "$tmp/arm.bvh" --camera "$cam" --textured -o "$tmp/arm.y4m" 2> "$tmp/err"
check "render exit 0" '[ $? -eq 0 ]'
check "render Y4M header" 'head -c 40 "$tmp/arm.y4m" | grep -q "^YUV4MPEG2 W160 H120"'
# Mono 160x120: each frame is "FRAME\n" plus 19200 bytes.
frames_of() { echo $(( ($(wc -c < "$1") - $(head -n 1 "$1" | wc -c)) / 19206 )); }
check "render 3 frames" '[ "$(frames_of "$tmp/arm.y4m")" -eq 3 ]'
"$inv" render "$tmp/arm.bvh" --camera "$cam" --frames 1:2 -o "$tmp/one.y4m" 2> /dev/null
check "render --frames 1:2 gives 1 frame" '[ "$(frames_of "$tmp/one.y4m")" -eq 1 ]'
"$inv" render "$tmp/short.bvh" --camera "$cam" -o "$tmp/none.y4m" 2> "$tmp/err"
check "render bad BVH: exit 1, no output left" '[ $? -eq 1 ] && [ ! -e "$tmp/none.y4m" ] && [ -z "$(ls "$tmp" | grep "none.y4m")" ]'
"$inv" render "$tmp/arm.bvh" --camera "200,80,60,160:0,5,60:0,5,0" -o "$tmp/none.y4m" 2> "$tmp/err"
check "bad --camera: usage error naming --camera" '[ $? -eq 2 ] && grep -q -- "--camera" "$tmp/err" && [ ! -e "$tmp/none.y4m" ]'
"$inv" render "$tmp/arm.bvh" --camera "200,80,60,160,120:0,5,0:0,5,0" -o "$tmp/none.y4m" 2> /dev/null
check "camera eye == target refused" '[ $? -ne 0 ] && [ ! -e "$tmp/none.y4m" ]'

# Two frames of the rendered arm through flow: the PGM ports and the tracker.
"$inv" render "$tmp/arm.bvh" --camera "$cam" --textured --frames 0:1 -o "$tmp/f0.y4m" 2> /dev/null
printf 'P5\n160 120\n255\n' > "$tmp/f0.pgm"
tail -c 19200 "$tmp/f0.y4m" >> "$tmp/f0.pgm"
printf '80 60\n10 10\n# a comment\n\n150.5 100.25\n' > "$tmp/pts.txt"
"$inv" flow "$tmp/f0.pgm" "$tmp/f0.pgm" --points "$tmp/pts.txt" > "$tmp/flow.txt" 2> "$tmp/err"
check "flow exit 0" '[ $? -eq 0 ]'
check "flow one line per point" '[ "$(wc -l < "$tmp/flow.txt")" -eq 3 ]'
check "flow line format x y status err" '[ "$(awk "NF == 4 && (\$3 == 0 || \$3 == 1)" "$tmp/flow.txt" | wc -l)" -eq 3 ]'
"$inv" flow "$tmp/f0.pgm" "$tmp/f0.pgm" --repeat 2 < "$tmp/pts.txt" > /dev/null 2> "$tmp/err"
check "flow --repeat prints us_per_frame on stderr" 'grep -q "^us_per_frame=[0-9.]*$" "$tmp/err"'
printf '1 2\nx y\n' | "$inv" flow "$tmp/f0.pgm" "$tmp/f0.pgm" > /dev/null 2> "$tmp/err"
check "flow bad point line: exit 1 naming the line" '[ $? -eq 1 ] && grep -q "<stdin>:2" "$tmp/err"'
"$inv" flow "$tmp/nothere.pgm" "$tmp/f0.pgm" < /dev/null > /dev/null 2> "$tmp/err"
check "flow missing image: exit 1 naming the file" '[ $? -eq 1 ] && grep -q "nothere.pgm" "$tmp/err"'

# ---- fit: a keyframe line from clicked joints ----
"$inv" fk "$tmp/arm.bvh" --every 5 | cut -d' ' -f2- > "$tmp/w.txt"
# Project frame 0 (world = camera looks from z=60 at (0,5,0): x right, y down).
awk '{ n = $1; for (i = 2; i < NF - 2; i++) n = n " " $i;
       x = $(NF-2); y = $(NF-1); z = $NF; d = 60 - z;
       printf "%s %.3f %.3f\n", n, 80 + 200 * x / d, 60 - 200 * (y - 5) / d }' "$tmp/w.txt" > "$tmp/clicks.txt"
"$inv" fit --skeleton "$tmp/arm.bvh" --camera "$cam" --points "$tmp/clicks.txt" -o "$tmp/kf.txt" 2> "$tmp/err"
check "fit exit 0" '[ $? -eq 0 ]'
check "fit writes index + 9 channels" '[ "$(awk "{print NF}" "$tmp/kf.txt")" -eq 10 ]'
"$inv" fit --skeleton "$tmp/arm.bvh" --camera "$cam" --points "$tmp/clicks.txt" -o "$tmp/kf3.txt" --depth-search 2> "$tmp/err"
check "fit --depth-search: exit 0, its line on stderr" '[ $? -eq 0 ] && grep -q "^invanim fit: depth search: the body moved" "$tmp/err" && [ "$(awk "{print NF}" "$tmp/kf3.txt")" -eq 10 ]'
# heading restarts: one turn is the plain fit byte for byte; four keep the
# lowest reprojection error of the four and name every start's on stderr
"$inv" fit --skeleton "$tmp/arm.bvh" --camera "$cam" --points "$tmp/clicks.txt" -o "$tmp/kf.txt" 2> "$tmp/err0"
"$inv" fit --skeleton "$tmp/arm.bvh" --camera "$cam" --points "$tmp/clicks.txt" -o "$tmp/kft1.txt" --turns 1 2> /dev/null
check "fit --turns 1: the plain fit's line" 'cmp -s "$tmp/kf.txt" "$tmp/kft1.txt"'
"$inv" fit --skeleton "$tmp/arm.bvh" --camera "$cam" --points "$tmp/clicks.txt" -o "$tmp/kft4.txt" --turns 4 2> "$tmp/err"
rc4=$?
r0=$(sed -n 's/.*rms reprojection error \([0-9.]*\) px.*/\1/p' "$tmp/err0")
r4=$(sed -n 's/.*rms reprojection error \([0-9.]*\) px.*/\1/p' "$tmp/err")
lo=$(sed -n 's/^invanim fit: turns: kept [0-9.]* degrees;//p' "$tmp/err" | tr ',' '\n' |
  awk '$1 ~ /^[0-9.]+:$/ && $2 != "failed" { v = $2 + 0; if (!n++ || v < m) m = v } END { if (n >= 1) printf "%.3f", m }')
check "fit --turns 4: every start's error on stderr, the kept one the lowest, not above the plain fit's" \
  '[ "$rc4" -eq 0 ] && [ "$(awk "{print NF}" "$tmp/kft4.txt")" -eq 10 ] && [ -n "$lo" ] && [ "$lo" = "$r4" ] && awk -v a="$r4" -v b="$r0" "BEGIN { exit !(a <= b) }"'
"$inv" fit --skeleton "$tmp/arm.bvh" --camera "$cam" --points "$tmp/clicks.txt" -o "$tmp/kft5.txt" --turn 180 2> "$tmp/err"
check "fit --turn 180: exit 0, a keyframe" '[ $? -eq 0 ] && [ "$(awk "{print NF}" "$tmp/kft5.txt")" -eq 10 ]'
printf 'Nobody 1 2\n' > "$tmp/badclicks.txt"
"$inv" fit --skeleton "$tmp/arm.bvh" --camera "$cam" --points "$tmp/badclicks.txt" -o "$tmp/kf2.txt" 2> "$tmp/err"
check "fit unknown joint: exit 1 naming file:line, no output" '[ $? -eq 1 ] && grep -q "badclicks.txt:1" "$tmp/err" && [ ! -e "$tmp/kf2.txt" ]'

# ---- track: one BVH frame per video frame, tracked from keyframes ----
# An 8-frame swing of the arm, rendered textured; the keyframes are its own
# MOTION rows (frame index, then the row), as invanim fit writes them.
cat > "$tmp/swing.bvh" <<'EOF'
HIERARCHY
ROOT Base
{
	OFFSET 0 0 0
	CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
	JOINT Upper Arm
	{
		OFFSET 10 0 0
		CHANNELS 3 Zrotation Yrotation Xrotation
		End Site
		{
			OFFSET 5 0 0
		}
	}
}
MOTION
Frames: 8
Frame Time: 0.04
-5 2 0 0 0 0 0 0 0
-5 2 0 3 0 0 4 0 0
-5 2 0 6 0 0 8 0 0
-5 2 0 9 0 0 12 0 0
-5 2 0 12 0 0 16 0 0
-5 2 0 15 0 0 20 0 0
-5 2 0 18 0 0 24 0 0
-5 2 0 21 0 0 28 0 0
EOF
# `frame v1 v2 ...`: a BVH's MOTION rows numbered from 0.
motion_rows() { sed -n '/^Frame Time/,$p' "$1" | sed 1d | awk '{ print NR - 1, $0 }'; }
# Every row of $2 whose frame is in $1 equals that keyframe (to 1e-6); $3 rows compared.
rows_match() {
  awk -v want="$3" 'NR == FNR { k[$1] = $0; next }
    ($1 in k) { n++; split(k[$1], a); for (i = 2; i <= NF; i++) if (a[i] - $i > 1e-6 || $i - a[i] > 1e-6) bad++ }
    END { exit !(n == want && !bad) }' "$1" "$2"
}
# Capsules thick enough (about 6 px) to give the tracker texture to follow.
printf 'Upper Arm 2\nUpper Arm_end 1.5\n' > "$tmp/swing_shape.txt"
"$inv" render "$tmp/swing.bvh" --camera "$cam" --textured --shape "$tmp/swing_shape.txt" -o "$tmp/swing.y4m" 2> /dev/null
motion_rows "$tmp/swing.bvh" > "$tmp/truth.txt"
awk '$1 == 2 || $1 == 5' "$tmp/truth.txt" > "$tmp/kf.txt"
trk() { "$inv" track "$tmp/swing.y4m" --skeleton "$tmp/swing.bvh" --camera "$cam" --shape "$tmp/swing_shape.txt" "$@"; }
# Checks marked [core] need the lead's tracker (wip/track.inc): they test
# what it computes, not the plumbing.
trk --keyframes "$tmp/kf.txt" -o "$tmp/track.bvh" --overlay "$tmp/track_ov.y4m" > "$tmp/out" 2> "$tmp/err"
check "track exit 0" '[ $? -eq 0 ]'
check "track prints nothing on stdout" '[ ! -s "$tmp/out" ]'
check "track: one summary line per interval (backward, corrected, forward) and a total" \
  '[ "$(grep -c "^invanim track: frames " "$tmp/err")" -eq 3 ] && grep -q "^invanim track: 8 frames, 2 keyframes, 3 intervals" "$tmp/err"'
check "track summary names the interval kinds" \
  'grep -q "frames 2\.\.0 (3, backward)" "$tmp/err" && grep -q "frames 2\.\.5 (4, corrected)" "$tmp/err" && grep -q "frames 5\.\.7 (3, forward)" "$tmp/err"'
"$inv" fk "$tmp/track.bvh" > "$tmp/trackfk.txt" 2> /dev/null
check "track output parses (fk): 8 frames x 3 nodes" '[ $? -eq 0 ] && [ "$(wc -l < "$tmp/trackfk.txt")" -eq 24 ]'
check "track output: Frames 8, the video's Frame Time" \
  'grep -q "^Frames: 8$" "$tmp/track.bvh" && grep -q "^Frame Time: 0.04$" "$tmp/track.bvh"'
check "track output keeps the hierarchy" '[ "$(sed -n "1,/^MOTION/p" "$tmp/track.bvh" | grep -c "CHANNELS")" -eq 2 ]'
motion_rows "$tmp/track.bvh" > "$tmp/trackrows.txt"
check "track: keyframe frames equal the keyframes" 'rows_match "$tmp/kf.txt" "$tmp/trackrows.txt" 2'
check "track --overlay: the input's header, 8 frames" \
  '[ "$(head -n 1 "$tmp/track_ov.y4m")" = "$(head -n 1 "$tmp/swing.y4m")" ] && [ "$(frames_of "$tmp/track_ov.y4m")" -eq 8 ]'
check "track --overlay draws (frames differ from the input)" '! cmp -s "$tmp/track_ov.y4m" "$tmp/swing.y4m"'
# [core] The tracked figure follows the video: every node of every frame
# within 0.5 units (1.7 px) of the truth across the view (x, y; the camera
# looks along -z) and within 1.5 units (10% of the arm) in 3-D.
"$inv" fk "$tmp/swing.bvh" > "$tmp/truthfk.txt"
check "track [core]: tracked nodes near the true ones" \
  'paste -d" " "$tmp/trackfk.txt" "$tmp/truthfk.txt" | awk "{ n = NF / 2; dx = \$(n-2) - \$(NF-2); dy = \$(n-1) - \$(NF-1); dz = \$n - \$NF;
     if (dx * dx + dy * dy > 0.25 || dx * dx + dy * dy + dz * dz > 2.25) bad++ } END { exit !(NR == 24 && !bad) }"'
trk --keyframes "$tmp/kf.txt" -o "$tmp/nc.bvh" --no-correction --rounds 1 --ground 0 --quiet > "$tmp/out" 2> "$tmp/err"
check "track --no-correction --rounds 1 --ground 0 --quiet: exit 0, silent" '[ $? -eq 0 ] && [ ! -s "$tmp/out" ] && [ ! -s "$tmp/err" ]'
motion_rows "$tmp/nc.bvh" > "$tmp/ncrows.txt"
check "track --no-correction: 8 rows, keyframe rows as given" \
  '[ "$(wc -l < "$tmp/ncrows.txt")" -eq 8 ] && rows_match "$tmp/kf.txt" "$tmp/ncrows.txt" 2'
awk '$1 == 0 || $1 == 7' "$tmp/truth.txt" > "$tmp/kf07.txt"
trk --keyframes "$tmp/kf07.txt" -o "$tmp/ends.bvh" 2> "$tmp/err"
check "track keyframes at both ends: one interval" '[ $? -eq 0 ] && [ "$(grep -c "^invanim track: frames " "$tmp/err")" -eq 1 ]'
motion_rows "$tmp/ends.bvh" > "$tmp/endsrows.txt"
check "track keyframes at both ends: 8 rows, both keyframes" \
  '[ "$(wc -l < "$tmp/endsrows.txt")" -eq 8 ] && rows_match "$tmp/kf07.txt" "$tmp/endsrows.txt" 2'
sed -n 4p "$tmp/truth.txt" > "$tmp/kf3.txt"
trk --keyframes "$tmp/kf3.txt" -o "$tmp/one.bvh" 2> "$tmp/err"
check "track one keyframe: backward and forward from it" \
  '[ $? -eq 0 ] && grep -q "frames 3\.\.0 (4, backward)" "$tmp/err" && grep -q "frames 3\.\.7 (5, forward)" "$tmp/err"'
# A 4:2:0 input: the overlay keeps its chroma format.
"$inv" render "$tmp/swing.bvh" --camera "$cam" --textured --shape "$tmp/swing_shape.txt" --background "$tmp/swing.y4m" -o "$tmp/swing420.y4m" 2> /dev/null
"$inv" track "$tmp/swing420.y4m" --skeleton "$tmp/swing.bvh" --camera "$cam" --shape "$tmp/swing_shape.txt" --keyframes "$tmp/kf.txt" \
  -o "$tmp/t420.bvh" --overlay "$tmp/t420_ov.y4m" --quiet 2> /dev/null
check "track 4:2:0 input: overlay 4:2:0, 8 frames" \
  '[ $? -eq 0 ] && head -n 1 "$tmp/t420_ov.y4m" | grep -q "C420" && [ "$(wc -c < "$tmp/t420_ov.y4m")" -eq "$(wc -c < "$tmp/swing420.y4m")" ]'
# A video without an F tag takes the skeleton's Frame Time.
sed '1s/ F25:1//' "$tmp/swing.y4m" > "$tmp/nof.y4m"
sed 's/^Frame Time: 0.04$/Frame Time: 0.0333333/' "$tmp/swing.bvh" > "$tmp/swing30.bvh"
"$inv" track "$tmp/nof.y4m" --skeleton "$tmp/swing30.bvh" --camera "$cam" --shape "$tmp/swing_shape.txt" --keyframes "$tmp/kf07.txt" -o "$tmp/nof.bvh" --quiet 2> /dev/null
check "track: no F tag, the skeleton's Frame Time" '[ $? -eq 0 ] && grep -q "^Frame Time: 0.0333333$" "$tmp/nof.bvh"'

# Bad input: exit 1, the file and line named, neither output left behind.
# $1 name, $2 keyframe file, $3 message (grep -F), then more track arguments.
track_bad() {
  name=$1 kf=$2 msg=$3
  shift 3
  "$inv" track "${vid:-$tmp/swing.y4m}" --skeleton "$tmp/swing.bvh" --camera "${tcam:-$cam}" --keyframes "$kf" \
    -o "$tmp/trk_bad.bvh" --overlay "$tmp/trk_bad_ov.y4m" "$@" > "$tmp/out" 2> "$tmp/err"
  rc=$?
  if [ "$rc" -eq 1 ] && grep -qF -- "$msg" "$tmp/err" && [ ! -s "$tmp/out" ] &&
     [ -z "$(ls "$tmp" | grep "^trk_bad")" ]; then ok; else bad "track $name (exit $rc: $(cat "$tmp/err"))"; fi
}
{ sed -n 1p "$tmp/kf.txt"; sed -n 2p "$tmp/kf.txt" | sed 's/ [^ ]*$//'; } > "$tmp/kf_short.txt"
track_bad "keyframe with too few channels" "$tmp/kf_short.txt" "kf_short.txt:2: 8 channel values, the skeleton has 9"
{ cat "$tmp/kf.txt"; printf '# two extra values\n'; sed -n 1p "$tmp/truth.txt" | sed 's/$/ 0 0/'; } > "$tmp/kf_long.txt"
track_bad "keyframe with too many channels" "$tmp/kf_long.txt" "kf_long.txt:4: 11 channel values, the skeleton has 9"
{ sed -n 2p "$tmp/kf.txt"; sed -n 1p "$tmp/kf.txt"; } > "$tmp/kf_order.txt"
track_bad "keyframes out of order" "$tmp/kf_order.txt" "kf_order.txt:2: keyframe 2 is out of order (after keyframe 5 on line 1"
{ cat "$tmp/kf.txt"; echo; sed -n 2p "$tmp/kf.txt"; } > "$tmp/kf_dup.txt"
track_bad "duplicate keyframe" "$tmp/kf_dup.txt" "kf_dup.txt:4: frame 5 has a keyframe already (line 2)"
{ cat "$tmp/kf.txt"; sed -n 8p "$tmp/truth.txt" | sed 's/^7 /8 /'; } > "$tmp/kf_range.txt"
track_bad "keyframe past the video" "$tmp/kf_range.txt" "kf_range.txt:3: keyframe 8 is past the video's end ($tmp/swing.y4m has 8 frames, 0..7)"
{ sed -n 1p "$tmp/kf.txt"; sed -n 2p "$tmp/kf.txt" | sed 's/^5 /5x /'; } > "$tmp/kf_idx.txt"
track_bad "malformed frame index" "$tmp/kf_idx.txt" "kf_idx.txt:2: not a frame index: '5x'"
sed -n 1p "$tmp/kf.txt" | sed 's/^2 /-2 /' > "$tmp/kf_neg.txt"
track_bad "negative frame index" "$tmp/kf_neg.txt" "kf_neg.txt:1: not a frame index: '-2'"
sed -n 1p "$tmp/kf.txt" | sed 's/ 8 / 8.0.1 /' > "$tmp/kf_num.txt"
track_bad "malformed channel value" "$tmp/kf_num.txt" "kf_num.txt:1: not a number: '8.0.1'"
printf '# nothing here\n\n' > "$tmp/kf_empty.txt"
track_bad "no keyframe line" "$tmp/kf_empty.txt" "kf_empty.txt: no keyframe line"
tcam="200,80,60,80,60:0,5,60:0,5,0" track_bad "video size differs from the camera" "$tmp/kf.txt" \
  "swing.y4m: the video is 160x120, the camera 80x60"
head -n 1 "$tmp/swing.y4m" > "$tmp/empty.y4m"
vid="$tmp/empty.y4m" track_bad "empty video" "$tmp/kf.txt" "empty.y4m: no frames"
head -c 100000 "$tmp/swing.y4m" > "$tmp/cut.y4m"
vid="$tmp/cut.y4m" track_bad "truncated video" "$tmp/kf.txt" "cut.y4m: frame 5 truncated"
track_bad "missing keyframe file" "$tmp/nothere.txt" "nothere.txt:"
# Bad usage: exit 2, nothing written.
trk --keyframes "$tmp/kf.txt" > /dev/null 2> "$tmp/err"
check "track without -o: usage error" '[ $? -eq 2 ] && grep -q -- "-o" "$tmp/err"'
trk --keyframes "$tmp/kf.txt" -o "$tmp/trk_bad.bvh" --rounds 0 2> /dev/null
check "track --rounds 0: usage error, no output" '[ $? -eq 2 ] && [ ! -e "$tmp/trk_bad.bvh" ]'
trk --keyframes "$tmp/kf.txt" -o "$tmp/trk_bad.bvh" --camera "1,2,3" 2> "$tmp/err"
check "track bad --camera: usage error naming --camera" '[ $? -eq 2 ] && grep -q -- "--camera" "$tmp/err" && [ ! -e "$tmp/trk_bad.bvh" ]'

# ---- parse: the tea ceremony (the paper's Table 2), lattices, errors ----
tea=examples/tea
"$inv" parse $tea/usucha.pcfg $tea/koicha.pcfg --string "h r k" --tree > "$tmp/p.txt" 2> "$tmp/err"
check "parse exit 0" '[ $? -eq 0 ]'
check "parse usucha line" 'grep -qx "examples/tea/usucha.pcfg inside=0 viterbi=0 prefix=0 log10_inside=-inf log10_viterbi=-inf log10_prefix=-inf" "$tmp/p.txt"'
check "parse koicha line" 'grep -qx "examples/tea/koicha.pcfg inside=1.000000000e+00 viterbi=1.000000000e+00 prefix=1.000000000e+00 log10_inside=0.000000 log10_viterbi=0.000000 log10_prefix=0.000000" "$tmp/p.txt"'
check "parse koicha tree" 'grep -qx "(S (A h r) k)" "$tmp/p.txt"'
check "parse no tree for usucha" 'grep -qx "no parse" "$tmp/p.txt"'
check "parse best line last" '[ "$(tail -n 1 "$tmp/p.txt")" = "best=examples/tea/koicha.pcfg posterior=1.000000000e+00" ]'
check "parse: no warning on known symbols" '[ ! -s "$tmp/err" ]'
"$inv" parse $tea/usucha.pcfg $tea/koicha.pcfg --string "h x k" > "$tmp/p.txt" 2> "$tmp/err"
check "parse: nothing matches: best=none, said on stderr, exit 0" '[ $? -eq 0 ] && [ "$(tail -n 1 "$tmp/p.txt")" = "best=none posterior=0" ] && grep -q "no grammar parses the input" "$tmp/err"'
check "parse: an unknown symbol warned, by position" 'grep -q "warning: --string: symbol 2 .x. is a word of none of the grammars" "$tmp/err" && [ "$(grep -c warning "$tmp/err")" -eq 1 ]'
printf "h:0.9 zz:0.1\nr:1\nk:1 zz:0.5\n" > "$tmp/zz.lat"
"$inv" parse $tea/usucha.pcfg $tea/koicha.pcfg --lattice "$tmp/zz.lat" > "$tmp/p.txt" 2> "$tmp/err"
check "parse lattice: an unknown symbol warned once, its first line named" 'grep -q "zz.lat:1: .zz. is a word of none" "$tmp/err" && [ "$(grep -c warning "$tmp/err")" -eq 1 ] && grep -q "^best=examples/tea/koicha.pcfg " "$tmp/p.txt"'
# log10 fields against the printed values: 0.9 * 1 * 1 of koicha's h r k
check "parse lattice: log10_inside is the inside's log" 'awk "/koicha.pcfg inside=/ { split(\$2, a, \"=\"); split(\$5, b, \"=\"); d = log(a[2]) / log(10) - b[2]; exit !(d * d < 1e-12) }" "$tmp/p.txt"'
"$inv" parse $tea/usucha.pcfg $tea/koicha.pcfg --lattice $tea/usucha_noisy.lat --online > "$tmp/p.txt" 2> "$tmp/err"
check "parse --online lines" '[ "$(grep -c "^k=" "$tmp/p.txt")" -eq 4 ]'
check "parse --online k=2 koicha ahead" 'grep -qx "k=2 examples/tea/koicha.pcfg prefix=4.200000000e-01 posterior=5.999999999e-01" "$tmp/p.txt" || grep -qx "k=2 examples/tea/koicha.pcfg prefix=4.200000000e-01 posterior=6.000000000e-01" "$tmp/p.txt"'
check "parse lattice: usucha wins the whole" 'grep -q "^best=examples/tea/usucha.pcfg posterior=1.0*e+00$" "$tmp/p.txt"'
printf "S -> 'a' [0.5] | 'b' [0.4]\n" > "$tmp/bad.pcfg"
"$inv" parse "$tmp/bad.pcfg" --string "a" > "$tmp/p.txt" 2> "$tmp/err"
check "parse bad grammar: exit 1, file and line, sum named" '[ $? -eq 1 ] && grep -q "bad.pcfg:1: the probabilities of .S. sum to 0.9" "$tmp/err" && [ ! -s "$tmp/p.txt" ]'
printf "S -> A [1.0]\n\nA -> A 'x' [1.0]\n" > "$tmp/bad.pcfg"
"$inv" parse "$tmp/bad.pcfg" --string "x" > /dev/null 2> "$tmp/err"
check "parse unproductive: the first one, S on line 1" '[ $? -eq 1 ] && grep -q "bad.pcfg:1: nonterminal .S. is unproductive" "$tmp/err"'
printf "h:0.5 k:0.5\n\nk:x\n" > "$tmp/bad.lat"
"$inv" parse $tea/usucha.pcfg --lattice "$tmp/bad.lat" > /dev/null 2> "$tmp/err"
check "parse bad lattice: exit 1, line 3" '[ $? -eq 1 ] && grep -q "bad.lat:3: likelihood .x. of .k." "$tmp/err"'
printf "h:0.5 k\n" > "$tmp/bad.lat"
"$inv" parse $tea/usucha.pcfg --lattice "$tmp/bad.lat" > /dev/null 2> "$tmp/err"
check "parse lattice pair without a colon" '[ $? -eq 1 ] && grep -q "bad.lat:1: .k. is not symbol:likelihood" "$tmp/err"'
"$inv" parse $tea/usucha.pcfg > /dev/null 2>&1
check "parse without input: usage error" '[ $? -eq 2 ]'
"$inv" parse $tea/usucha.pcfg --string "h k" --lattice $tea/usucha_noisy.lat > /dev/null 2>&1
check "parse with both inputs: usage error" '[ $? -eq 2 ]'
"$inv" parse $tea/nothere.pcfg --string "h k" > /dev/null 2> "$tmp/err"
check "parse missing grammar file named" '[ $? -eq 1 ] && grep -q "nothere.pcfg" "$tmp/err"'
# 10,000 symbols of S -> S 'x' | 'x': p q^(n-1) far below double's range, printed
printf "S -> S 'x' [0.3] | 'x' [0.7]\n" > "$tmp/lr.pcfg"
awk 'BEGIN { for (i = 0; i < 10000; i++) print "x:1" }' > "$tmp/long.lat"
"$inv" parse "$tmp/lr.pcfg" --lattice "$tmp/long.lat" > "$tmp/p.txt" 2> "$tmp/err"
# log10(0.7) + 9999 log10(0.3) = -5228.4195: 3.80648377e-5229 (0.3 in a 32-bit
# mantissa, raised to the 9999th power, leaves 1.5e-6 relative)
check "parse 10000 symbols: no underflow" 'grep -q "inside=3.8064[89][0-9]*e-5229 " "$tmp/p.txt"'
"$B_EX"tea > "$tmp/tea.txt" 2>&1
check "tea example: koicha from the noisy lattice, one alarm" '[ $? -eq 0 ] && grep -q "alarm koicha raised at segment 3" "$tmp/tea.txt" && [ "$(grep -c "alarm" "$tmp/tea.txt")" -eq 3 ]'

# ---- learn / classify / plot: 2-D trajectories ----
stroke() { # shape seed scale -> x y lines
  awk -v shape="$1" -v seed="$2" -v sc="$3" 'BEGIN { srand(seed); n = 60 + int(rand() * 40);
    for (i = 0; i < n; i++) { t = i / (n - 1);
      if (shape == "circle") { x = cos(6.2832 * t); y = sin(6.2832 * t) }
      else { x = 2 * t - 1; y = (t < 0.5) ? 1 - 4 * t : 4 * t - 3 }
      printf "%.3f %.3f\n", 100 + sc * x + rand() * 2, 100 + sc * y + rand() * 2 } }'
}
for k in 1 2 3; do
  stroke circle $k $((40 + 10 * k)) > "$tmp/circle$k.txt"
  stroke v $((10 + k)) $((30 + 12 * k)) > "$tmp/v$k.txt"
done
"$inv" learn -o "$tmp/m.model" "$tmp/circle1.txt:circle" "$tmp/circle2.txt:circle" "$tmp/v1.txt:v" "$tmp/v2.txt:v" 2> "$tmp/err"
check "learn exit 0" '[ $? -eq 0 ] && head -n 1 "$tmp/m.model" | grep -qx "invanim-model 1"'
"$inv" classify "$tmp/m.model" "$tmp/circle3.txt" "$tmp/v3.txt" > "$tmp/c.txt" 2> "$tmp/err"
check "classify: FILE LABEL score lines" '[ $? -eq 0 ] && [ "$(wc -l < "$tmp/c.txt")" -eq 2 ] && grep -q "^$tmp/circle3.txt circle [0-9]*\.[0-9]\{6\}$" "$tmp/c.txt" && grep -q "^$tmp/v3.txt v " "$tmp/c.txt"'
awk 'BEGIN { for (i = 0; i < 80; i++) { t = i / 79 * 12.566; printf "%.3f %.3f\n", 100 + 3 * t * cos(t), 100 + 3 * t * sin(t) } }' > "$tmp/spiral.txt"
"$inv" classify "$tmp/m.model" "$tmp/spiral.txt" > "$tmp/c.txt" 2> /dev/null
check "classify: an unknown shape is none" 'grep -q " none " "$tmp/c.txt"'
"$inv" plot "$tmp/m.model" "$tmp/circle3.txt:circle" "$tmp/v3.txt" -o "$tmp/p.svg" 2> "$tmp/err"
check "plot writes an SVG with a polyline per file" '[ $? -eq 0 ] && [ "$(grep -c "<polyline" "$tmp/p.svg")" -eq 2 ] && grep -q "</svg>" "$tmp/p.svg"'
printf "1 2\n3 x\n" > "$tmp/bad.txt"
"$inv" learn -o "$tmp/bad.model" "$tmp/circle1.txt:circle" "$tmp/bad.txt:v" 2> "$tmp/err"
check "learn bad trajectory: file and line, no model" '[ $? -eq 1 ] && grep -q "bad.txt:2:" "$tmp/err" && [ ! -e "$tmp/bad.model" ]'
"$inv" learn -o "$tmp/bad.model" "$tmp/circle1.txt:circle" "$tmp/arm.bvh:arm" 2> "$tmp/err"
check "learn mixed kinds: usage error" '[ $? -eq 2 ] && [ ! -e "$tmp/bad.model" ]'
"$inv" learn -o "$tmp/bad.model" "$tmp/circle1.txt" 2> /dev/null
check "learn without a label: usage error" '[ $? -eq 2 ]'
head -n 8 "$tmp/m.model" > "$tmp/cut.model"
"$inv" classify "$tmp/cut.model" "$tmp/v3.txt" > /dev/null 2> "$tmp/err"
check "classify truncated model: named" '[ $? -eq 1 ] && grep -q "cut.model:" "$tmp/err"'
"$inv" learn -o "$tmp/arm.model" "$tmp/arm.bvh:a" "$tmp/arm.bvh:b" 2> "$tmp/err"
check "learn from pose clips" '[ $? -eq 0 ] && grep -qx "kind poses" "$tmp/arm.model"'
"$inv" classify "$tmp/arm.model" "$tmp/arm.bvh" > "$tmp/c.txt" 2> "$tmp/err"
check "classify a pose clip" '[ $? -eq 0 ] && grep -q "^$tmp/arm.bvh [ab] 0.000000$" "$tmp/c.txt"'

# ---- help ----
for c in flow demo fk render fit track parse learn classify plot; do
  "$inv" "$c" --help > "$tmp/h" 2>&1
  check "$c --help" '[ $? -eq 0 ] && grep -q "usage: invanim $c" "$tmp/h"'
done
"$inv" nosuchcommand > /dev/null 2>&1
check "unknown command: exit 2" '[ $? -eq 2 ]'

echo "cli_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
