#!/bin/sh
# tests/eval_track_test.sh - eval_track's split of each node's error along
# the camera's viewing ray (depth=) and across it (across=), and of the
# largest one (max_depth=, max_across=), on a closed form: a two-bone body
# 20 units tall seen from 10^6 units up +Z, moved by known amounts.  Run
# by `make test` (tests/run.sh); last line "N passed, N failed".
b=${IA_BUILD:-build}
ev="$b/eval_track"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ia_evt.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "eval_track_test: FAIL: $*" >&2; }
check() { if eval "$2"; then ok; else bad "$1"; fi; }
# field NAME PART FILE: NAME='s value in part PART (1 tracked, 2 baseline)
field() {
  awk -v k="$1" -v p="$2" -F' [|] ' 'NR == 1 { n = split($p, f, " ")
    for (i = 1; i <= n; i++) if (index(f[i], k "=") == 1) { v = substr(f[i], length(k) + 2); gsub(/[%a-z]+$/, "", v); print v; exit } }' "$3"
}
# near A B: |A - B| <= 0.002
near() { awk -v a="$1" -v b="$2" 'BEGIN { d = a - b; exit !(a != "" && d <= 0.002 && d >= -0.002) }'; }

# body MOVE: the body with every frame's root moved by MOVE (x y z)
body() {
  cat <<'EOF'
HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.0333333
EOF
  for r in 0 10 20; do echo "$1 0 0 0 $r 0 0"; done
}
body "0 0 0" > "$tmp/truth.bvh"
body "2 0 0" > "$tmp/x2.bvh"
body "0 0 3" > "$tmp/z3.bvh"
body "2 0 3" > "$tmp/xz.bvh"
printf '0 0 0 0 0 0 0 0 0 0\n2 0 0 0 0 0 0 20 0 0\n' > "$tmp/kf.txt"
cam="100,160,120,320,240:0,10,1000000:0,10,0"

# Across: 2 units of 20 is 10%, nothing along the ray.
"$ev" "$tmp/truth.bvh" "$tmp/x2.bvh" --keyframes "$tmp/kf.txt" --targets none --camera "$cam" > "$tmp/o" 2> "$tmp/err"
check "x move: exit 0" '[ $? -eq 0 ]'
check "x move: mean 10%" 'near "$(field mean 1 "$tmp/o")" 10'
check "x move: across 10%" 'near "$(field across 1 "$tmp/o")" 10'
check "x move: depth 0" 'near "$(field depth 1 "$tmp/o")" 0'
# The baseline is the keyframes of the truth: exact at the keyframes, and
# frame 1's slerp midway is the truth's own rotation.
check "baseline: depth and across 0" 'near "$(field depth 2 "$tmp/o")" 0 && near "$(field across 2 "$tmp/o")" 0'
# Along the ray: 3 units toward the eye is 15%.
"$ev" "$tmp/truth.bvh" "$tmp/z3.bvh" --keyframes "$tmp/kf.txt" --targets none --camera "$cam" > "$tmp/o" 2> "$tmp/err"
check "z move: depth 15%" 'near "$(field depth 1 "$tmp/o")" 15'
check "z move: across 0" 'near "$(field across 1 "$tmp/o")" 0'
# An eye off to the side (+X): the same two moves swap their parts.
"$ev" "$tmp/truth.bvh" "$tmp/x2.bvh" --keyframes "$tmp/kf.txt" --targets none --camera "100,160,120,320,240:1000000,10,0:0,10,0" > "$tmp/o" 2> "$tmp/err"
check "eye on +X, x move: depth 10%, across 0" 'near "$(field depth 1 "$tmp/o")" 10 && near "$(field across 1 "$tmp/o")" 0'
# The max's own split (max_depth=, max_across=): both moves at once, every
# node 15% along the ray and 10% across it, the max sqrt(15^2 + 10^2).
"$ev" "$tmp/truth.bvh" "$tmp/xz.bvh" --keyframes "$tmp/kf.txt" --targets none --camera "$cam" > "$tmp/o" 2> "$tmp/err"
check "x and z move: max 18.03%" '[ "$(field max 1 "$tmp/o")" = "18.03" ]'
check "x and z move: max_depth 15%, max_across 10%" '[ "$(field max_depth 1 "$tmp/o")" = "15.00" ] && [ "$(field max_across 1 "$tmp/o")" = "10.00" ]'
"$ev" "$tmp/truth.bvh" "$tmp/x2.bvh" --keyframes "$tmp/kf.txt" --targets none --camera "$cam" > "$tmp/o" 2> "$tmp/err"
check "x move: max_depth 0, max_across 10%" '[ "$(field max_depth 1 "$tmp/o")" = "0.00" ] && [ "$(field max_across 1 "$tmp/o")" = "10.00" ]'
# Without --camera the line has neither field (its other fields unchanged).
"$ev" "$tmp/truth.bvh" "$tmp/x2.bvh" --keyframes "$tmp/kf.txt" --targets none > "$tmp/o2" 2> "$tmp/err"
check "no --camera: no depth or across" '! grep -q "depth=\|across=" "$tmp/o2"'
check "no --camera: same mean" '[ "$(field mean 1 "$tmp/o2")" = "10.000" ]'
# A malformed camera: exit 2, the option named, nothing on stdout.
for c in "1,2,3" "100,160,120,320,240:0,10,1000000:0,10,0x" "100,160,120,320,240:0,10:0,10,0" "100;160,120,320,240:0,10,1000000:0,10,0"; do
  "$ev" "$tmp/truth.bvh" "$tmp/x2.bvh" --keyframes "$tmp/kf.txt" --camera "$c" > "$tmp/o" 2> "$tmp/err"
  check "bad --camera '$c': exit 2, named, no output" '[ $? -eq 2 ] && grep -q -- "--camera" "$tmp/err" && [ ! -s "$tmp/o" ]'
done
echo "eval_track_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
