#!/bin/sh
# tests/cli_test.sh - the command-line tool end to end: output formats the
# issues spell out, exit statuses, error messages naming the file and line,
# and no partial output file after an error.  Run by `make test` (through
# tests/run.sh) with IA_BUILD naming the build directory.  Last line:
# "N passed, N failed".
b=${IA_BUILD:-build}
inv="$b/invanim"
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
printf 'Nobody 1 2\n' > "$tmp/badclicks.txt"
"$inv" fit --skeleton "$tmp/arm.bvh" --camera "$cam" --points "$tmp/badclicks.txt" -o "$tmp/kf2.txt" 2> "$tmp/err"
check "fit unknown joint: exit 1 naming file:line, no output" '[ $? -eq 1 ] && grep -q "badclicks.txt:1" "$tmp/err" && [ ! -e "$tmp/kf2.txt" ]'

# ---- help ----
for c in flow demo fk render fit; do
  "$inv" "$c" --help > "$tmp/h" 2>&1
  check "$c --help" '[ $? -eq 0 ] && grep -q "usage: invanim $c" "$tmp/h"'
done
"$inv" nosuchcommand > /dev/null 2>&1
check "unknown command: exit 2" '[ $? -eq 2 ]'

echo "cli_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
