#!/bin/sh
# tests/prim_cli_test.sh - learn-primitives and segment end to end on
# synthetic motion: the lattice format, the cuts of a motion whose
# acceleration maxima are known (a hand moving as a triangle wave reverses
# at frames 10, 30, ..., 190), exit statuses, errors naming the file and
# line, and no output file after an error.  Last line: "N passed, N failed".
b=${IA_BUILD:-build}
inv="$b/invanim"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ia_prim.XXXXXX")
trap '[ -n "$KEEP" ] || rm -rf "$tmp"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "prim_cli_test: FAIL: $*" >&2; }
check() { if eval "$2"; then ok; else bad "$1"; fi; }

# The skeleton of tests/test_prim.c; MODE swing: the hand's x a triangle
# wave (slope 6 per frame, reversals every 20 frames from frame 10), the
# body moving and turning; MODE hold: the hand still.
motion() { # MODE FRAMES
  cat <<'H'
HIERARCHY
ROOT Pelvis
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
  JOINT Spine
  {
    OFFSET 0 50 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Head
    {
      OFFSET 0 30 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 0 10 0
      }
    }
  }
  JOINT LegL
  {
    OFFSET 10 -5 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -80 0
    }
  }
  JOINT LegR
  {
    OFFSET -10 -5 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -80 0
    }
  }
  JOINT Hand
  {
    OFFSET 30 40 0
    CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 5 0 0
    }
  }
}
MOTION
H
  echo "Frames: $2"
  echo "Frame Time: 0.0333333333"
  awk -v mode="$1" -v n="$2" 'BEGIN {
    for (t = 0; t < n; t++) {
      ph = ((t - 10) % 40 + 40) % 40; tri = ph <= 20 ? 10 - ph : ph - 30;
      x = mode == "swing" ? 30 + 6 * tri : 70;
      printf "%g 0 %g %g 0 0 0 0 0 0 0 0 0 0 0 0 0 0 %g 40 0 0 0 0\n", 100 + 5 * t, -30 + 2 * t, 37 + 0.5 * t, x
    } }'
}
motion swing 200 > "$tmp/swing.bvh"
motion hold 60 > "$tmp/hold.bvh"
motion swing 120 > "$tmp/swing2.bvh"

"$inv" learn-primitives -o "$tmp/m.prim" "$tmp/swing.bvh:swing" "$tmp/hold.bvh:hold" > "$tmp/learn.txt" 2>&1
check "learn-primitives exit 0" '[ $? -eq 0 ]'
check "learn-primitives: the model file's first line" '[ "$(head -n 1 "$tmp/m.prim")" = "invanim-primitives 1" ]'
check "learn-primitives: swing has 11 segments" 'grep -q "^swing clips=1 segments=11 per-clip=11.000 templates=3$" "$tmp/learn.txt"'
check "learn-primitives: hold is one segment" 'grep -q "^hold clips=1 segments=1 per-clip=1.000 templates=1$" "$tmp/learn.txt"'
check "learn-primitives: no temporary left" '[ "$(ls "$tmp" | grep -c tmp)" -eq 0 ]'

"$inv" segment "$tmp/swing2.bvh" --primitives "$tmp/m.prim" > "$tmp/lat.txt" 2>&1
check "segment exit 0" '[ $? -eq 0 ]'
check "segment: cuts at the reversals 10, 30, ..., 110" \
  '[ "$(grep "^# segment" "$tmp/lat.txt" | sed "s/.*frames //" | tr "\n" " ")" = "0-9 10-29 30-49 50-69 70-89 90-109 110-119 " ]'
check "segment: one lattice line per segment" '[ "$(grep -vc "^#" "$tmp/lat.txt")" -eq 7 ]'
check "segment: symbol:likelihood pairs, model order" \
  '[ "$(grep -v "^#" "$tmp/lat.txt" | grep -Evc "^swing:[0-9]\.[0-9]{9}e[-+][0-9]+ hold:[0-9]\.[0-9]{9}e[-+][0-9]+$")" -eq 0 ]'
# Inner segments are swings: swing more likely than hold (compare log10).
check "segment: inner segments are most likely swing" \
  '[ "$(grep -v "^#" "$tmp/lat.txt" | sed -n "2,6p" | awk "{split(\$1,a,\":\"); split(a[2],x,\"e\"); split(\$2,b,\":\"); split(b[2],y,\"e\"); if (log(x[1])/log(10)+x[2] > log(y[1])/log(10)+y[2]) n++} END {print n+0}")" -eq 5 ]'
"$inv" segment "$tmp/hold.bvh" --primitives "$tmp/m.prim" > "$tmp/lat2.txt" 2>&1
check "segment: a still motion is one segment, most likely hold" \
  '[ "$(grep -v "^#" "$tmp/lat2.txt" | awk "{split(\$1,a,\":\"); split(a[2],x,\"e\"); split(\$2,b,\":\"); split(b[2],y,\"e\"); print (log(y[1])/log(10)+y[2] > log(x[1])/log(10)+x[2]) ? \"hold\" : \"swing\"}")" = "hold" ]'
"$inv" segment "$tmp/swing2.bvh" --primitives "$tmp/m.prim" -o "$tmp/lat3.txt" > "$tmp/out3.txt" 2>&1
check "segment -o: exit 0, nothing on stdout" '[ $? -eq 0 ] && [ ! -s "$tmp/out3.txt" ]'
check "segment -o: the same lattice" 'cmp -s "$tmp/lat.txt" "$tmp/lat3.txt"'

# Errors.
"$inv" learn-primitives -o "$tmp/x.prim" "$tmp/nosuch.bvh:swing" > /dev/null 2> "$tmp/e1.txt"
check "learn: missing clip exit 1" '[ $? -eq 1 ]'
check "learn: missing clip named" 'grep -q "nosuch.bvh" "$tmp/e1.txt"'
check "learn: no output after an error" '[ ! -e "$tmp/x.prim" ] && [ "$(ls "$tmp" | grep -c tmp)" -eq 0 ]'
"$inv" learn-primitives -o "$tmp/x.prim" "$tmp/swing.bvh" > /dev/null 2>&1
check "learn: CLIP without :SYMBOL exit 2" '[ $? -eq 2 ]'
"$inv" learn-primitives -o "$tmp/x.prim" "$tmp/swing.bvh:sw ing" > /dev/null 2>&1
check "learn: bad symbol exit 2" '[ $? -eq 2 ]'
"$inv" learn-primitives "$tmp/swing.bvh:swing" > /dev/null 2>&1
check "learn: no -o exit 2" '[ $? -eq 2 ]'
sed '70s/.*/1 2 3/' "$tmp/swing.bvh" > "$tmp/badrow.bvh"
"$inv" learn-primitives -o "$tmp/x.prim" "$tmp/badrow.bvh:swing" > /dev/null 2> "$tmp/e2.txt"
check "learn: bad motion row exit 1" '[ $? -eq 1 ]'
check "learn: the bad row's line named" 'grep -q "badrow.bvh:70:" "$tmp/e2.txt"'
check "learn: still no output" '[ ! -e "$tmp/x.prim" ]'
sed 's/JOINT Hand/JOINT Hand2/' "$tmp/swing.bvh" > "$tmp/other.bvh"
"$inv" learn-primitives -o "$tmp/x.prim" "$tmp/swing.bvh:swing" "$tmp/other.bvh:hold" > /dev/null 2> "$tmp/e3.txt"
check "learn: clips of two skeletons exit 1" '[ $? -eq 1 ] && grep -q "another skeleton" "$tmp/e3.txt"'
"$inv" segment "$tmp/other.bvh" --primitives "$tmp/m.prim" > /dev/null 2> "$tmp/e4.txt"
check "segment: another skeleton exit 1" '[ $? -eq 1 ] && grep -q "another skeleton" "$tmp/e4.txt"'
sed '10s/^mean 0 /mean 0 x/' "$tmp/m.prim" > "$tmp/bad.prim"
"$inv" segment "$tmp/swing2.bvh" --primitives "$tmp/bad.prim" -o "$tmp/lat4.txt" > /dev/null 2> "$tmp/e5.txt"
check "segment: bad model exit 1" '[ $? -eq 1 ]'
check "segment: the model's line named" 'grep -q "bad.prim:10: not a number" "$tmp/e5.txt"'
check "segment: no lattice after an error" '[ ! -e "$tmp/lat4.txt" ]'
"$inv" segment "$tmp/swing2.bvh" > /dev/null 2>&1
check "segment: no --primitives exit 2" '[ $? -eq 2 ]'
"$inv" learn-primitives --help | grep -q "^usage: invanim learn-primitives"
check "learn-primitives --help" '[ $? -eq 0 ]'

# recognize: a swinging motion against "swings" and "holds".
printf "S -> SW [1.0]\nSW -> 'swing' SW [0.8] | 'swing' [0.2]\n" > "$tmp/swings.pcfg"
printf "S -> H [1.0]\nH -> 'hold' H [0.8] | 'hold' [0.2]\n" > "$tmp/holds.pcfg"
"$inv" recognize "$tmp/swing2.bvh" --primitives "$tmp/m.prim" "$tmp/holds.pcfg" "$tmp/swings.pcfg" > "$tmp/rec.txt" 2>&1
check "recognize exit 0" '[ $? -eq 0 ]'
check "recognize: the segment lines" '[ "$(grep -c "^# segment [0-9]* frames " "$tmp/rec.txt")" -eq 7 ]'
check "recognize: a result line per grammar, parse's format" \
  '[ "$(grep -Ec "^$tmp/(holds|swings).pcfg inside=[0-9.e+-]+ viterbi=[0-9.e+-]+ prefix=[0-9.e+-]+ log10_inside=[0-9.inf-]+ log10_viterbi=[0-9.inf-]+ log10_prefix=[0-9.inf-]+$" "$tmp/rec.txt")" -eq 2 ]'
check "recognize: the likelihoods' logs: log10_inside of swings above 0 (a density past 1) matches inside=" \
  'awk "\$1 ~ /swings.pcfg\$/ { split(\$2, a, \"=\"); split(\$5, b, \"=\"); d = log(a[2]) / log(10) - b[2]; exit !(d * d < 1e-10) }" "$tmp/rec.txt"'
printf "S -> 'jump' [1.0]\n" > "$tmp/jump.pcfg"
"$inv" recognize "$tmp/swing2.bvh" --primitives "$tmp/m.prim" "$tmp/jump.pcfg" > "$tmp/recj.txt" 2> "$tmp/recj.err"
check "recognize: a grammar of no primitive warned; nothing parses: best=none" \
  '[ $? -eq 0 ] && grep -q "warning: .*jump.pcfg: none of its words is a primitive" "$tmp/recj.err" && grep -qx "best=none posterior=0" "$tmp/recj.txt" && grep -q "no grammar parses the motion" "$tmp/recj.err"'
check "recognize: best=swings" 'grep -q "^best=$tmp/swings.pcfg posterior=" "$tmp/rec.txt"'
"$inv" segment "$tmp/swing2.bvh" --primitives "$tmp/m.prim" -o "$tmp/lat5.txt" && \
  "$inv" parse "$tmp/holds.pcfg" "$tmp/swings.pcfg" --lattice "$tmp/lat5.txt" > "$tmp/parse.txt" 2>&1
# The lattice file carries 10 digits, ia_prob about 9.6: compare 8.
r8() { sed -E 's/([0-9]\.[0-9]{7})[0-9]{2}e/\1e/g'; }
check "recognize prints what segment | parse prints (8 digits)" \
  '[ "$(grep -v "^#" "$tmp/rec.txt" | r8)" = "$(r8 < "$tmp/parse.txt")" ]'
"$inv" recognize "$tmp/swing2.bvh" --primitives "$tmp/m.prim" "$tmp/holds.pcfg" "$tmp/swings.pcfg" --online > "$tmp/rec2.txt" 2>&1
check "recognize --online: k=K lines per segment and grammar" \
  '[ "$(grep -Ec "^k=[1-7] $tmp/(holds|swings).pcfg prefix=[0-9.e+-]+ posterior=[0-9.e+-]+$" "$tmp/rec2.txt")" -eq 14 ]'
check "recognize --online: after segment 1 comes k=1" '[ "$(sed -n 2p "$tmp/rec2.txt" | cut -d" " -f1)" = "k=1" ]'
printf "S -> 'swing' [0.5]\n" > "$tmp/bad.pcfg"
"$inv" recognize "$tmp/swing2.bvh" --primitives "$tmp/m.prim" "$tmp/bad.pcfg" > "$tmp/rec3.txt" 2> "$tmp/e6.txt"
check "recognize: bad grammar exit 1, nothing printed" '[ $? -eq 1 ] && [ ! -s "$tmp/rec3.txt" ]'
check "recognize: the grammar's line named" 'grep -q "bad.pcfg:1:" "$tmp/e6.txt"'
"$inv" recognize "$tmp/swing2.bvh" "$tmp/swings.pcfg" > /dev/null 2>&1
check "recognize: no --primitives exit 2" '[ $? -eq 2 ]'

echo "prim_cli_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
