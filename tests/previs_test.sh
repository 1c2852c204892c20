#!/bin/sh
# tests/previs_test.sh - invanim previs end to end: the shot script's errors
# (each naming SCRIPT:LINE, exit 1, nothing written), then on the Bandai
# Namco motions of ../shared/data (skipped without them): the output lines,
# frames, sheet and cameras of the example scene; the framing targets
# measured from the written cameras and `invanim fk` by tests/previs_check.py
# (not from the solver's numbers); the planted-fault scripts each flagged at
# the right shot or cut and the clean ones nowhere; the float build's
# findings and cameras against the fixed build's.  Last line: "N passed, N
# failed".
b=${IA_BUILD:-build}
inv="$b/invanim"
invf="$b/invanim_float"
py=${PYTHON:-/usr/bin/python3}
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ia_previs.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0
skip=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "previs_test: FAIL: $*" >&2; }
check() { if eval "$2"; then ok; else bad "$1"; fi; }

# ---- script errors: the line and the word, exit 1, no output ----
err_case() { # NAME LINE PATTERN SCRIPT-TEXT
    printf '%s\n' "$4" > "$tmp/bad.txt"
    "$inv" previs "$tmp/bad.txt" -o "$tmp/bad.y4m" > /dev/null 2> "$tmp/err"
    rc=$?
    if [ "$rc" -eq 1 ]; then ok; else bad "$1: exit $rc, not 1"; fi
    if grep -q "bad.txt:$2: " "$tmp/err"; then ok; else bad "$1: names bad.txt:$2: $(cat "$tmp/err")"; fi
    if grep -q -- "$3" "$tmp/err"; then ok; else bad "$1: message $3: $(cat "$tmp/err")"; fi
    if [ ! -e "$tmp/bad.y4m" ]; then ok; else bad "$1: an output file"; fi
}
arm="$here/arm.bvh"
err_case "unknown keyword" 2 "unknown keyword 'camera'" "actor a $arm
camera 0 1"
err_case "unknown actor" 2 "unknown actor 'b'" "actor a $arm
shot 0 1 long b"
err_case "shot before its actor" 1 "unknown actor 'a'" "shot 0 1 long a
actor a $arm"
err_case "bad size" 2 "unknown SIZE 'wide'" "actor a $arm
shot 0 1 wide a"
err_case "bad number" 2 "END_S 'x1' is not a number" "actor a $arm
shot 0 x1 long a"
err_case "end before start" 3 "END_S '1' is not after START_S" "actor a $arm

shot 2 1 long a"
err_case "time order" 3 "before the previous shot's start" "actor a $arm
shot 2 3 long a
shot 1 2 long a"
err_case "bad angle" 2 "unknown angle 'side'" "actor a $arm
shot 0 1 long a angle side"
err_case "bad move" 2 "unknown move 'zoom'" "actor a $arm
shot 0 1 long a move zoom"
err_case "option without a value" 2 "'lens' needs a value" "actor a $arm
shot 0 1 long a lens"
err_case "lens out of range" 2 "lens '2' is out of range" "actor a $arm
shot 0 1 long a lens 2"
err_case "actor twice" 2 "actor 'a' is declared twice" "actor a $arm
actor a $arm"
err_case "bad at" 1 "at '3' is not X,Z" "actor a $arm at 3"
err_case "over itself" 2 "is the subject itself" "actor a $arm
shot 0 1 long a over a"
err_case "no shot" 2 "no shot line" "# nothing but
actor a $arm"
err_case "skeleton without a body" 1 "no pelvis with two legs" "actor a $arm
shot 0 1 long a"
err_case "missing motion" 1 "motion could not be read" "actor a $tmp/none.bvh
shot 0 1 long a"
"$inv" previs > /dev/null 2>&1
check "no script: usage error" '[ $? -eq 2 ]'
"$inv" previs "$tmp/bad.txt" -o "$tmp/x.y4m" --size 8x8 > /dev/null 2>&1
check "--size too small: usage error" '[ $? -eq 2 ]'

data="$here/../../shared/data/mocap/bandai/dataset-2"
if [ ! -f "$data/dataset-2_walk_normal_001.bvh" ]; then
    echo "previs_test: the scenes skipped (no ../shared/data/mocap/bandai)"
    skip=$((skip + 1))
    echo "previs_test: $pass passed, $fail failed, $skip skipped"
    [ "$fail" -eq 0 ]
    exit
fi

# ---- the example scene: lines, frames, sheet, cameras ----
scene="$here/../examples/previs/scene.txt"
"$inv" previs "$scene" -o "$tmp/scene.y4m" --size 320x180 --sheet "$tmp/sheet.ppm" --cameras "$tmp/cams.txt" \
    --report "$tmp/report.txt" > "$tmp/out.txt" 2> "$tmp/err"
check "scene: exit 0" '[ $? -eq 0 ]'
check "scene: 6 shot lines" '[ "$(grep -c "^shot [1-6] start=[0-9.]* end=[0-9.]* size=[a-z-]* subject=[a-z]* height=[0-9.]* headroom=-*[0-9.]* thirds=[0-9.]* out_of_frame=[0-9@none]* occluded=[0-9@none]* cut_at_joint=[a-z0-9@]*$" "$tmp/out.txt")" -eq 6 ]'
check "scene: 5 cut lines" '[ "$(grep -c "^cut [1-5] line=\(kept\|crossed\) jump=\(no\|yes\) direction=\(kept\|reversed\|none\) frame=[0-9]*$" "$tmp/out.txt")" -eq 5 ]'
check "scene: the summary last" 'tail -n 1 "$tmp/out.txt" | grep -q "^summary shots=6 cuts=5 frames=465 mean_length=2.58 spread=0.19 findings=0$"'
check "scene: --report is the printed assessment" 'cmp -s "$tmp/out.txt" "$tmp/report.txt"'
# 465 frames of 320x180 mono: the header line, then "FRAME\n" + pixels each
check "scene: 465 frames in the y4m" '[ $(( $(wc -c < "$tmp/scene.y4m") - $(head -n 1 "$tmp/scene.y4m" | wc -c) )) -eq $((465 * (6 + 320 * 180))) ]'
check "scene: y4m header" 'head -n 1 "$tmp/scene.y4m" | grep -q "^YUV4MPEG2 W320 H180 F30:1 .*Cmono"'
check "scene: sheet is a 3x2 grid of half frames" '[ "$(head -c 15 "$tmp/sheet.ppm" | tr "\n" " ")" = "P6 512 236 255 " ]'
check "scene: a camera line a frame" '[ "$(grep -c "^[0-9]* [0-9.]*,160.0000,90.0000,320,180:-*[0-9.]*,-*[0-9.]*,-*[0-9.]*:-*[0-9.]*,-*[0-9.]*,-*[0-9.]*$" "$tmp/cams.txt")" -eq 465 ]'
first=$(head -n 1 "$tmp/cams.txt" | cut -d" " -f2)
# the camera frames the actor where the script placed it, not where the
# file has it: render may find no body in view (exit 1, said so), but it
# must take the string (a malformed --camera is exit 2)
"$inv" render "$data/dataset-2_walk_normal_001.bvh" --camera "$first" --frames 0:1 -o "$tmp/one.y4m" 2> "$tmp/err"; rrc=$?
check "scene: a written camera is a --camera string render takes" '[ $rrc -eq 0 ] || { [ $rrc -eq 1 ] && grep -q "sees no part of the body" "$tmp/err"; }'

# ---- framing targets, measured independently ----
"$inv" previs "$here/previs/framing.txt" -o "$tmp/f.y4m" --size 320x180 --cameras "$tmp/fc.txt" > /dev/null 2>&1
check "framing scene: exit 0" '[ $? -eq 0 ]'
"$py" "$here/previs_check.py" "$inv" "$here/previs/framing.txt" "$tmp/fc.txt" > "$tmp/frame.txt"
"$py" "$here/previs_check.py" "$inv" "$scene" "$tmp/cams.txt" >> "$tmp/frame.txt"
cat "$tmp/frame.txt" | sed 's/^/previs framing: /'
check "framing: 20 shots measured (8 long, 6 medium, 6 close-up)" '[ "$(grep -c "size=\(long\|medium\|close-up\) " "$tmp/frame.txt")" -eq 20 ]'
awk '$3 == "size=long" { split($5, a, "="); split($6, lo, "="); split($7, hi, "=");
       if (a[2] != 1.000 || lo[2] < 0.60 || hi[2] > 0.95) { print "long: " $0; bad++ } }
     $3 == "size=medium" { split($8, h, "="); split($9, d, "=");
       if (h[2] > 0.10 || d[2] != 1.000) { print "medium: " $0; bad++ } }
     $3 == "size=close-up" { split($9, d, "="); split($10, o, "=");
       if (d[2] != 1.000 || o[2] != 1.000) { print "close-up: " $0; bad++ } }
     END { exit bad > 0 }' "$tmp/frame.txt" > "$tmp/misses.txt"
check "framing: long shots every joint in, body 60-95%; medium hips within 10% of the bottom, head in; close-ups head in, hips out" '[ $? -eq 0 ]'
cat "$tmp/misses.txt" >&2

# ---- planted faults: flagged where planted, nowhere else ----
flags() { # SCRIPT -> the findings, one a line: "shot K out|occluded|cut" / "cut K line|jump|direction"
    "$inv" previs "$1" -o "$tmp/fault.y4m" --size 320x180 > "$tmp/fault.txt" 2>&1 || echo "exit $?"
    awk '$1 == "shot" { for (i = 3; i <= NF; i++) if ($i ~ /^(out_of_frame|occluded|cut_at_joint)=/ && $i !~ /=none$/) { split($i, a, "=");
                                 sub(/@.*/, "", a[2]); print "shot " $2 " " a[1] (a[1] == "cut_at_joint" ? ":" a[2] : "") } }
         $1 == "cut" { if ($3 == "line=crossed") print "cut " $2 " line"; if ($4 == "jump=yes") print "cut " $2 " jump";
                       if ($5 == "direction=reversed") print "cut " $2 " direction" }' "$tmp/fault.txt" | tr '\n' ';'
}
check "clean: the example scene flagged nowhere" '[ "$(flags "$scene")" = "" ]'
check "clean: the passer-by flagged nowhere" '[ "$(flags "$here/previs/passerby.txt")" = "" ]'
check "fault: the line crossed at cut 5" '[ "$(flags "$here/previs/fault_line.txt")" = "cut 5 line;" ]'
check "fault: a jump cut at cut 5" '[ "$(flags "$here/previs/fault_jump.txt")" = "cut 5 jump;" ]'
check "fault: shot 1 cut at the knees" '[ "$(flags "$here/previs/fault_knee.txt")" = "shot 1 cut_at_joint:knee;" ]'
check "fault: shot 1 walks out of frame" '[ "$(flags "$here/previs/fault_out.txt")" = "shot 1 out_of_frame;" ]'
check "fault: the screen direction reversed at cut 1" '[ "$(flags "$here/previs/fault_direction.txt")" = "cut 1 direction;" ]'
check "occlusion: shot 1 hidden behind the other actor, shot 2 not" '[ "$(flags "$here/previs/occluded.txt")" = "shot 1 occluded;" ]'
"$inv" previs "$here/previs/fault_out.txt" -o "$tmp/fault.y4m" --size 320x180 | grep "^shot 1 " > "$tmp/out1.txt"
check "fault: walking out of frame starts at frame 58 (the head first outside)" 'grep -q "out_of_frame=[0-9]*@5[0-9] " "$tmp/out1.txt"'

# ---- invanim camera: one still camera over a whole motion ----
walk="$data/dataset-2_walk_normal_001.bvh"
wave="$data/dataset-2_wave-right-hand_normal_001.bvh"
cmu="$here/../../shared/data/mocap/cmu"
still() { # NAME MOTION CHECK-AWK ARGS...
    n=$1; m=$2; want=$3; shift 3
    c=$("$inv" camera "$m" "$@" 2> "$tmp/err")
    if [ -z "$c" ]; then bad "camera $n: no camera: $(cat "$tmp/err")"; return; fi
    "$py" "$here/previs_check.py" "$inv" --camera "$c" "$m" > "$tmp/still.txt"
    echo "previs camera $n: $(cat "$tmp/still.txt") ($c)"
    if awk "{ for (i = 2; i <= NF; i++) { split(\$i, a, \"=\"); v[a[1]] = a[2] } } END { exit !($want) }" "$tmp/still.txt"; then ok
    else bad "camera $n: $want: $(cat "$tmp/still.txt")"; fi
}
still "walk long (10 m, seen from its left)" "$walk" 'v["all_in"] == 1'
still "wave long" "$wave" 'v["all_in"] == 1 && v["body_min"] >= 0.60 && v["body_max"] <= 0.95' --shot long
still "wave medium" "$wave" 'v["head_in"] == 1 && v["hips_from_bottom_max"] <= 0.10' --shot medium
still "wave close-up" "$wave" 'v["head_in"] == 1 && v["hips_out"] == 1' --shot close-up
for f in 01_01 131_01; do
    [ -f "$cmu/$f.bvh" ] && still "CMU $f long" "$cmu/$f.bvh" 'v["all_in"] == 1 && v["body_max"] <= 0.95' --side 60
done
"$inv" camera "$walk" --side 30 > "$tmp/c.txt" 2> "$tmp/err"
check "camera: a walk toward the camera is an error, not blank frames" '[ $? -eq 1 ] && [ ! -s "$tmp/c.txt" ] && grep -q "no still camera from side 30 holds every frame" "$tmp/err"'
"$inv" render "$wave" --camera "$("$inv" camera "$wave" --size 160x120)" --frames 0:1 -o "$tmp/w.y4m" 2> "$tmp/err"
check "camera: render draws the body with it (3% of the frame or more)" '[ $? -eq 0 ] && [ "$(tail -c 19200 "$tmp/w.y4m" | od -An -v -tu1 | tr -s " " "\n" | grep -cv "^64$")" -gt 576 ]'
"$inv" camera "$wave" --shot wide > /dev/null 2>&1
check "camera: --shot wide is a usage error" '[ $? -eq 2 ]'

# ---- the float build (the oracle): the same findings, cameras within 1 cm ----
if [ -x "$invf" ]; then
    "$invf" previs "$scene" -o "$tmp/sf.y4m" --size 320x180 --cameras "$tmp/camsf.txt" > "$tmp/outf.txt" 2>&1
    check "float: exit 0" '[ $? -eq 0 ]'
    check "float: the same findings line by line" '[ "$(sed "s/ height=.* out_of/ out_of/" "$tmp/out.txt")" = "$(sed "s/ height=.* out_of/ out_of/" "$tmp/outf.txt")" ]'
    grep "^shot" "$tmp/out.txt" > "$tmp/s1.txt"
    grep "^shot" "$tmp/outf.txt" > "$tmp/s2.txt"
    paste -d" " "$tmp/s1.txt" "$tmp/s2.txt" | awk '{ for (i = 7; i <= 9; i++) { split($i, a, "="); split($(i + 12), b, "=");
        d = a[2] - b[2]; if (d < 0) d = -d; if (d > m) m = d } } END { exit !(NR == 6 && m <= 0.02) }'
    check "float: height, headroom and thirds within 0.02 of the fixed build's" '[ $? -eq 0 ]'
    paste -d" " "$tmp/cams.txt" "$tmp/camsf.txt" | tr ',:' '  ' | awk '{ for (i = 7; i <= 12; i++) { d = $i - $(i + 12); if (d < 0) d = -d; if (d > m) m = d } }
        END { printf "previs float: the largest eye/target difference %.3f cm over %d frames\n", m, NR; exit m > 1.0 }'
    check "float: eyes and targets within 1 cm of the fixed build's" '[ $? -eq 0 ]'
fi

echo "previs_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
