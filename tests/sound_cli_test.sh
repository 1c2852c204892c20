#!/bin/sh
# tests/sound_cli_test.sh - motion from sound end to end: invanim ik (a
# motion's own joint positions solved back, bad position and map files),
# examples/dance/tang-to-bvh on one dance, invanim learn-sound and dance on
# it (the model file read back, bad model lines, a diverging model refused),
# a scenario switching models without a jump.  The dance parts skip
# without ../shared/data.  Last line: "N passed, N failed".
b=${IA_BUILD:-build}
inv="$b/invanim"
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
data=${IA_DATA:-$root/../shared/data}
tang="$data/audio-motion/tang2018"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ia_sound.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "sound_cli_test: FAIL: $*" >&2; }
check() { if eval "$2"; then ok; else bad "$1"; fi; }

# ---- ik: a moving arm's own positions back to its motion ----------------
cat > "$tmp/arm.bvh" <<'X'
HIERARCHY
ROOT Base
{
	OFFSET 0 0 0
	CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
	JOINT Upper
	{
		OFFSET 10 0 0
		CHANNELS 3 Zrotation Yrotation Xrotation
		JOINT Lower
		{
			OFFSET 8 0 0
			CHANNELS 3 Zrotation Yrotation Xrotation
			End Site
			{
				OFFSET 5 0 0
			}
		}
	}
}
MOTION
Frames: 4
Frame Time: 0.04
1 2 3 0 0 0 0 0 0 0 0 0
1.5 2 3 10 5 0 20 0 0 30 10 0
2 2.5 3 20 10 0 40 0 5 60 20 0
2.5 3 3.5 30 15 5 60 5 10 90 30 0
X
"$inv" fk "$tmp/arm.bvh" > "$tmp/arm.pos"
"$inv" ik "$tmp/arm.pos" --skeleton "$tmp/arm.bvh" -o "$tmp/arm_ik.bvh" > "$tmp/ik.out" 2> "$tmp/ik.err"
check "ik exit 0" '[ $? -eq 0 ]'
check "ik residual lines" 'grep -q "^residual Lower_end rms=" "$tmp/ik.out" && grep -q "^residual all rms=" "$tmp/ik.out"'
# the solved motion's joints where the given ones are (independently: invanim fk of the output)
"$inv" fk "$tmp/arm_ik.bvh" > "$tmp/arm_ik.pos"
check "ik positions back within 1e-4" 'paste "$tmp/arm.pos" "$tmp/arm_ik.pos" | awk "{d=(\$3-\$8)^2+(\$4-\$9)^2+(\$5-\$10)^2; if (d>m) m=d} END {exit !(m < 1e-8 && NR == 16)}"'
check "ik rms below 1e-4" 'awk "/^residual all/ {split(\$3,a,\"=\"); exit !(a[2] < 1e-4)}" "$tmp/ik.out"'
# a map renaming the positions
sed 's/ Base / p0 /; s/ Upper / p1 /; s/ Lower / p2 /; s/ Lower_end / p3 /' "$tmp/arm.pos" > "$tmp/arm_named.pos"
printf 'p0 Base\np1 Upper\np2 Lower\n# the end is left out\np3 -\n' > "$tmp/arm.map"
"$inv" ik "$tmp/arm_named.pos" --skeleton "$tmp/arm.bvh" --map "$tmp/arm.map" -o "$tmp/arm_map.bvh" > "$tmp/ik2.out"
check "ik --map" '[ $? -eq 0 ] && ! grep -q Lower_end "$tmp/ik2.out" && grep -q "^residual Lower rms=" "$tmp/ik2.out"'
# bad input: named line, exit 1, no output file
printf '0 Base 1 2 3\n0 Upper 11 2 x\n' > "$tmp/bad.pos"
"$inv" ik "$tmp/bad.pos" --skeleton "$tmp/arm.bvh" -o "$tmp/no.bvh" 2> "$tmp/err"
check "ik bad number" '[ $? -eq 1 ] && grep -q "bad.pos:2: z .x. is not a number" "$tmp/err" && [ ! -e "$tmp/no.bvh" ]'
printf '0 Base 1 2 3\n0 Elbow 1 2 3\n' > "$tmp/bad.pos"
"$inv" ik "$tmp/bad.pos" --skeleton "$tmp/arm.bvh" -o "$tmp/no.bvh" 2> "$tmp/err"
check "ik unknown node" '[ $? -eq 1 ] && grep -q "bad.pos:2: no node Elbow" "$tmp/err" && [ ! -e "$tmp/no.bvh" ]'
printf '0 Base 1 2 3\n2 Base 1 2 3\n' > "$tmp/bad.pos"
"$inv" ik "$tmp/bad.pos" --skeleton "$tmp/arm.bvh" -o "$tmp/no.bvh" 2> "$tmp/err"
check "ik frame order" '[ $? -eq 1 ] && grep -q "bad.pos:2: frame 2 after frame 0" "$tmp/err"'
printf 'p0 Base\np1 Elbow\n' > "$tmp/bad.map"
"$inv" ik "$tmp/arm_named.pos" --skeleton "$tmp/arm.bvh" --map "$tmp/bad.map" -o "$tmp/no.bvh" 2> "$tmp/err"
check "ik bad map" '[ $? -eq 1 ] && grep -q "bad.map:2: no node Elbow" "$tmp/err" && [ ! -e "$tmp/no.bvh" ]'
"$inv" ik "$tmp/arm.pos" --skeleton "$tmp/arm.bvh" -o "$tmp/arm.pos" 2> "$tmp/err"
check "ik output is an input" '[ $? -eq 1 ] && grep -q "also an input" "$tmp/err"'

# ---- the dance data: one dance through ik, learn-sound, dance -----------
if [ ! -d "$tang/DANCE_W_24" ] || ! [ -x /usr/bin/python3 ]; then
  echo "sound_cli_test: skipped: the dance parts (no $tang or /usr/bin/python3)" >&2
else
  w24="$tang/DANCE_W_24/dance_mono16k.wav"
  w1="$tang/DANCE_W_1/dance_mono16k.wav"
  "$root/examples/dance/tang-to-bvh" "$tang/DANCE_W_24" "$tmp/w24.bvh" --invanim "$inv" > "$tmp/t2b.out"
  check "tang-to-bvh" '[ $? -eq 0 ] && grep -q "^Frames: 970" "$tmp/w24.bvh"'
  # the dance's positions are estimates (bone lengths vary ~10%): rms within 2% of the ~150 body
  check "tang-to-bvh residual" 'awk "/^residual all/ {split(\$3,a,\"=\"); exit !(a[2] < 3)}" "$tmp/t2b.out"'
  "$inv" learn-sound -o "$tmp/paper.model" "$tmp/w24.bvh:$w24" > "$tmp/ls.out"
  check "learn-sound paper" '[ $? -eq 0 ] && grep -q "^clips=1 frames=970 channels=54 damped=0" "$tmp/ls.out"'
  check "model versioned" 'head -1 "$tmp/paper.model" | grep -qx "invanim-sound-model 1"'
  "$inv" learn-sound -o "$tmp/full.model" "$tmp/w24.bvh:$w24" --motion-order 2 --beat > "$tmp/ls2.out"
  check "learn-sound full" '[ $? -eq 0 ] && grep -q "^clips=1 frames=970 channels=54 damped=" "$tmp/ls2.out"'
  # generation for music it did not learn (W_1's: 1439 frames at 25 fps, 57.6 s)
  "$inv" dance "$tmp/paper.model" "$w1" -o "$tmp/d1.bvh" > "$tmp/d.out"
  check "dance" '[ $? -eq 0 ] && grep -q "^frames=1439 seconds=57.56 models=1 changes=0" "$tmp/d.out" && grep -q "^Frames: 1439" "$tmp/d1.bvh"'
  "$inv" fk "$tmp/d1.bvh" --every 100 > /dev/null
  check "dance output reads back" '[ $? -eq 0 ]'
  "$inv" dance "$tmp/full.model" "$w1" -o "$tmp/d2.bvh" --skeleton "$tmp/w24.bvh" > /dev/null
  check "dance full, --skeleton" '[ $? -eq 0 ] && grep -q "^Frames: 1439" "$tmp/d2.bvh"'
  "$inv" dance "$tmp/full.model" "$w1" -o "$tmp/d3.bvh" --seed 0 > /dev/null
  check "dance deterministic for a seed" 'cmp -s "$tmp/d2.bvh" "$tmp/d3.bvh"'
  # every channel within the learned range (the root's horizontal position
  # held), rotations taken within half a turn of their circular mean in the
  # learned clip, as learn-sound takes them (the same joint rotations)
  cat > "$tmp/ranges.py" <<"PY"
import math, sys
def rows(p):
    on, r, rot = False, [], []
    for l in open(p):
        w = l.split()
        if not on and w and w[0] == "CHANNELS": rot += [c.endswith("rotation") for c in w[2:]]
        if l.startswith("Frame Time"): on = True; continue
        if on and l.strip(): r.append([float(v) for v in l.split()])
    return r, rot
(a, rot), (g, _) = rows(sys.argv[1]), rows(sys.argv[2])
mu = [math.degrees(math.atan2(sum(math.sin(math.radians(v)) for v in c), sum(math.cos(math.radians(v)) for v in c)))
      for c in zip(*a)]
def wrap(r):
    return [v - 360 * math.floor((v - mu[i] + 180) / 360) if rot[i] else v for i, v in enumerate(r)]
wa = [wrap(r) for r in a]
lo = [min(c) for c in zip(*wa)]; hi = [max(c) for c in zip(*wa)]
# --raw: the values as they are (a --no-wrap model), and the raw spread past a turn somewhere
if len(sys.argv) > 3:
    lo = [min(c) for c in zip(*a)]; hi = [max(c) for c in zip(*a)]
    if max(h - l for h, l, f in zip(hi, lo, rot) if f) <= 360: sys.exit(2)
    sys.exit(0 if all(lo[i] - 1e-4 <= v <= hi[i] + 1e-4 for r in g for i, v in enumerate(r)) else 1)
sys.exit(0 if all(lo[i] - 1e-4 <= v <= hi[i] + 1e-4 for r in g for i, v in enumerate(wrap(r))) and
         all(lo[i] - 1e-4 <= v <= hi[i] + 1e-4 for r in g for i, v in enumerate(r)) else 1)
PY
  check "dance within the learned ranges" '/usr/bin/python3 "$tmp/ranges.py" "$tmp/w24.bvh" "$tmp/d2.bvh"'
  # the rotations as they are (--no-wrap): the IK's angles drift past a turn, the model keeps them
  "$inv" learn-sound -o "$tmp/raw.model" "$tmp/w24.bvh:$w24" --no-wrap > /dev/null
  "$inv" dance "$tmp/raw.model" "$w1" -o "$tmp/draw.bvh" > /dev/null
  check "dance --no-wrap within the raw ranges" '/usr/bin/python3 "$tmp/ranges.py" "$tmp/w24.bvh" "$tmp/draw.bvh" --raw'
  check "wrapped model: every rotation channel within a turn" 'awk "/^channel / && \$3 ~ /rotation/ && \$13 - \$11 > 360 {bad=1} END {exit bad}" "$tmp/paper.model"'
  # the drive form with beat harmonics: version 2, read back, within the ranges
  "$inv" learn-sound -o "$tmp/drive.model" "$tmp/w24.bvh:$w24" --motion-order 2 --drive --harmonics 2 --no-onset > "$tmp/ls3.out"
  check "learn-sound --drive" '[ $? -eq 0 ] && grep -q "^clips=1 frames=970 channels=54 damped=" "$tmp/ls3.out"'
  check "drive model version 2" 'head -1 "$tmp/drive.model" | grep -qx "invanim-sound-model 2" && grep -qx "form drive" "$tmp/drive.model" && grep -qx "inputs power beat-cos beat-sin beat-cos2 beat-sin2" "$tmp/drive.model"'
  check "full eq. (10) model stays version 1" 'head -1 "$tmp/full.model" | grep -qx "invanim-sound-model 1"'
  "$inv" dance "$tmp/drive.model" "$w1" -o "$tmp/dd.bvh" > "$tmp/dd.out"
  check "dance drive" '[ $? -eq 0 ] && grep -q "^frames=1439 seconds=57.56 models=1 changes=0" "$tmp/dd.out"'
  check "dance drive within the learned ranges" '/usr/bin/python3 "$tmp/ranges.py" "$tmp/w24.bvh" "$tmp/dd.bvh"'
  # a bad model line (NAME MODEL SED-SCRIPT PATTERN): dance names it, exit 1, no output
  bad_model() {
    sed "$3" "$2" > "$tmp/bad.model"
    "$inv" dance "$tmp/bad.model" "$w1" -o "$tmp/no.bvh" 2> "$tmp/err"
    rc=$?
    pat=$4
    check "$1" '[ $rc -eq 1 ] && grep -q "$pat" "$tmp/err" && [ ! -e "$tmp/no.bvh" ]'
  }
  bad_model "version-2 key in a version-1 file" "$tmp/drive.model" 's/^invanim-sound-model 2/invanim-sound-model 1/' \
    "bad.model:4: form: not a key of invanim-sound-model 1"
  bad_model "inputs out of order named" "$tmp/drive.model" 's/^inputs .*/inputs power beat-cos2 beat-sin2/' \
    "bad.model:[0-9]*: inputs: expected .power., then .onset."
  "$inv" learn-sound -o "$tmp/no.model" "$tmp/w24.bvh:$w24" --harmonics 0 2> "$tmp/err"
  check "--harmonics 0 refused" '[ $? -eq 2 ] && grep -q -- "--harmonics: .0. is not an integer in 1..3" "$tmp/err" && [ ! -e "$tmp/no.model" ]'
  # bad model lines, each named; a diverging AR refused
  bad_model "model bad number" "$tmp/paper.model" 's/^power-scale .*/power-scale abc/' \
    "bad.model:7: power-scale .abc. is not a number"
  bad_model "model missing channel" "$tmp/paper.model" '/^channel 5 /d' \
    "bad.model:[0-9]*: channel 6 where channel 5 was expected"
  awk '/^channel 3 / {sub(/ b [^ ]+ [^ ]+/, " b 2.5 -1.0")} {print}' "$tmp/full.model" > "$tmp/bad.model"
  "$inv" dance "$tmp/bad.model" "$w1" -o "$tmp/no.bvh" 2> "$tmp/err"
  check "model diverging refused" '[ $? -eq 1 ] && grep -q "channel 3: its motion terms b diverge" "$tmp/err" && [ ! -e "$tmp/no.bvh" ]'
  head -c 1000 "$w1" > "$tmp/short.wav"
  "$inv" dance "$tmp/paper.model" "$tmp/short.wav" -o "$tmp/no.bvh" 2> "$tmp/err"
  check "truncated wav" '[ $? -eq 1 ] && grep -q "short.wav: RIFF header: size .* runs past the end" "$tmp/err" && [ ! -e "$tmp/no.bvh" ]'
  # a scenario: full, then an AR model without the beat from 10 s, then
  # full from 30 s, deterministic (smooth): no jump at the changes
  "$inv" learn-sound -o "$tmp/ar.model" "$tmp/w24.bvh:$w24" --motion-order 2 --sound-order 1 > /dev/null
  printf '# start end model\n0 10 full.model\n10 30 ar.model\n30 60 full.model\n' > "$tmp/scene.txt"
  "$inv" dance --scenario "$tmp/scene.txt" "$w1" -o "$tmp/sc.bvh" --innovation 0 > "$tmp/sc.out"
  check "scenario" '[ $? -eq 0 ] && grep -q "^frames=1439 seconds=57.56 models=2 changes=2" "$tmp/sc.out"'
  cat > "$tmp/nojump.py" <<"PY"
import sys
on, r = False, []
for l in open(sys.argv[1]):
    if l.startswith("Frame Time"): on = True; continue
    if on and l.strip(): r.append([float(v) for v in l.split()])
step = [max(abs(a - b) for a, b in zip(r[t], r[t - 1])) for t in range(1, len(r))]
at = [step[250 - 1], step[750 - 1]]  # the changes: frames 250 and 750
rest = sorted(step)[int(0.99 * len(step))]
print("%s: largest channel step at the changes %.2f %.2f, 99th percentile elsewhere %.2f" % (sys.argv[2], at[0], at[1], rest))
sys.exit(0 if max(at) <= rest else 1)
PY
  check "scenario without a jump" '/usr/bin/python3 "$tmp/nojump.py" "$tmp/sc.bvh" scenario'
  # drive, paper's, drive: no jump either
  printf '0 10 drive.model\n10 30 paper.model\n30 60 drive.model\n' > "$tmp/scene2.txt"
  "$inv" dance --scenario "$tmp/scene2.txt" "$w1" -o "$tmp/sc2.bvh" --innovation 0 > "$tmp/sc2.out"
  check "scenario with a drive model" '[ $? -eq 0 ] && grep -q "^frames=1439 seconds=57.56 models=2 changes=2" "$tmp/sc2.out"'
  check "scenario with a drive model without a jump" '/usr/bin/python3 "$tmp/nojump.py" "$tmp/sc2.bvh" "scenario (drive)"'
  printf '0 10 full.model\n5 30 paper.model\n' > "$tmp/bad_scene.txt"
  "$inv" dance --scenario "$tmp/bad_scene.txt" "$w1" -o "$tmp/no.bvh" 2> "$tmp/err"
  check "scenario overlap named" '[ $? -eq 1 ] && grep -q "bad_scene.txt:2: the stretch 5..30 overlaps" "$tmp/err" && [ ! -e "$tmp/no.bvh" ]'
fi
echo "sound_cli_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
