#!/bin/sh
# tests/warp_test.sh BUILD - invanim warp against closed-form truths.
#
# A root (6 channels) and one joint turning about its Z axis only, by
# theta(f) = 10 + 20 sin(2 pi f / 20) degrees over 41 frames (two whole
# periods and one frame, so the mean angle is exactly 10).  For rotations
# about one axis the Karcher mean is the mean angle and the rotation-vector
# scaling scales the angle's deviation, so:
#   --amplitude 2        theta' = 10 + 40 sin(...)
#   --amplitude 0        every frame 10
#   --speed 2            21 frames, frame k = input frame 2k
#   --speed 0.5          81 frames, odd frames the mean of the two around
#   --amplitude 0 --window 0.7 (21 frames at 30 fps) the moving mean of the
#                        angle over f-10..f+10 (clipped to the clip)
# and in every case the root's channels (Xposition f, Yrotation 5 f) are
# the input's, resampled.  Amplitude 1 at speed 1 gives every value back.
b=${1:-build}
inv="$b/invanim"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ia_warp.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "warp_test: FAIL: $1" >&2; }
{
  printf 'HIERARCHY\nROOT Root\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n'
  printf '  JOINT Arm\n  {\n    OFFSET 0 10 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n'
  printf '    End Site\n    {\n      OFFSET 0 10 0\n    }\n  }\n}\nMOTION\nFrames: 41\nFrame Time: 0.0333333\n'
  awk 'BEGIN { for (f = 0; f <= 40; f++) printf "%d 0 0 0 0 %d %.6f 0 0\n", f, 5 * f, 10 + 20 * sin(2 * 3.14159265358979 * f / 20) }'
} > "$tmp/in.bvh"
rows() { sed -n '/^Frame Time/,$p' "$1" | tail -n +2; }
# the reading of a file's rows: the values warp --amplitude 1 must give back
rows "$tmp/in.bvh" > "$tmp/rows_in"
# check NAME OUT.bvh FRAMES AWK-EXPR-FOR-THETA(k) AWK-EXPR-FOR-ROOT-X(k): every row within 0.01
check() {
  n=$(rows "$2" | wc -l | tr -d ' ')
  [ "$n" = "$3" ] || { bad "$1: $n frames, wanted $3"; return; }
  grep -q "^Frames: $3\$" "$2" || { bad "$1: Frames: line not $3"; return; }
  if rows "$2" | awk -v name="$1" '
      function mm(k,  a, c, s, g) { a = k - 10 < 0 ? 0 : k - 10; c = k + 10 > 40 ? 40 : k + 10; s = 0; for (g = a; g <= c; g++) s += 10 + 20 * sin(2 * 3.14159265358979 * g / 20); return s / (c - a + 1) }
      function th(k) { return '"$4"' }
      function rx(k) { return '"$5"' }
      { k = NR - 1; e = 0
        d = $7 - th(k); if (d < 0) d = -d; if (d > e) e = d
        d = $1 - rx(k); if (d < 0) d = -d; if (d > e) e = d
        d = $6 - 5 * rx(k); if (d < 0) d = -d; if (d > e) e = d
        for (i = 8; i <= 9; i++) { d = $i; if (d < 0) d = -d; if (d > e) e = d }
        if (e > 0.01) { printf "%s: frame %d off by %.4f (%s)\n", name, k, e, $0; bad = 1; exit } }
      END { exit bad }' >&2; then ok; else bad "$1"; fi
}
PI=3.14159265358979
S="10 + 20 * sin(2 * $PI * (k) / 20)"
"$inv" warp "$tmp/in.bvh" -o "$tmp/a1.bvh" && check "amplitude 1, speed 1" "$tmp/a1.bvh" 41 "$S" "k"
if rows "$tmp/a1.bvh" | paste -d' ' - "$tmp/rows_in" | awk '{ h = NF / 2; for (i = 1; i <= h; i++) { d = $i - $(i + h); if (d < 0) d = -d; if (d > 1e-5) exit 1 } }'; then ok; else bad "amplitude 1, speed 1: not the input's values"; fi
"$inv" warp "$tmp/in.bvh" --amplitude 2 -o "$tmp/a2.bvh" && check "amplitude 2" "$tmp/a2.bvh" 41 "10 + 40 * sin(2 * $PI * k / 20)" "k"
"$inv" warp "$tmp/in.bvh" --amplitude 0 -o "$tmp/a0.bvh" && check "amplitude 0" "$tmp/a0.bvh" 41 "10" "k"
"$inv" warp "$tmp/in.bvh" --amplitude 0.5 -o "$tmp/a05.bvh" && check "amplitude 0.5" "$tmp/a05.bvh" 41 "10 + 10 * sin(2 * $PI * k / 20)" "k"
"$inv" warp "$tmp/in.bvh" --speed 2 -o "$tmp/s2.bvh" && check "speed 2" "$tmp/s2.bvh" 21 "10 + 20 * sin(2 * $PI * (2 * k) / 20)" "2 * k"
"$inv" warp "$tmp/in.bvh" --speed 0.5 -o "$tmp/s05.bvh" &&
  check "speed 0.5" "$tmp/s05.bvh" 81 "(k % 2 ? (10 + 20 * sin(2 * $PI * ((k - 1) / 2) / 20) + 10 + 20 * sin(2 * $PI * ((k + 1) / 2) / 20)) / 2 : 10 + 20 * sin(2 * $PI * (k / 2) / 20))" "k / 2"
"$inv" warp "$tmp/in.bvh" --speed 1.5 --amplitude 2 -o "$tmp/s15.bvh" &&
  check "amplitude 2, speed 1.5" "$tmp/s15.bvh" 27 "(1.5 * k == int(1.5 * k) ? 10 + 40 * sin(2 * $PI * (1.5 * k) / 20) : (10 + 40 * sin(2 * $PI * int(1.5 * k) / 20) + 10 + 40 * sin(2 * $PI * (int(1.5 * k) + 1) / 20)) / 2)" "1.5 * k"
"$inv" warp "$tmp/in.bvh" --amplitude 0 --window 0.7 -o "$tmp/w.bvh" &&
  check "amplitude 0, window 0.7 s" "$tmp/w.bvh" 41 "mm(k)" "k"
echo "warp_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
