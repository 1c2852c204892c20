#!/bin/sh
# tests/bad_inputs.sh - `make test`'s run of tests/bad_inputs.tsv: every
# hostile or careless input there, each with its exit status and message,
# no output (nor temporary) left after a failure; then what signals do to
# outputs: SIGINT, SIGTERM and SIGHUP during `render` leave no temporary and
# no output, and SIGINT, SIGTERM, SIGHUP and SIGQUIT during `watch --record`
# commit what was recorded.  IA_BUILD names the build directory.  Last line:
# "N passed, N failed".
b=${IA_BUILD:-build}
inv="$b/invanim"
here=$(dirname "$0")
table="$here/bad_inputs.tsv"
d=$(mktemp -d "${TMPDIR:-/tmp}/ia_bad.XXXXXX")
trap 'rm -rf "$d"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "bad_inputs: FAIL: $*" >&2; }

# ---- fixtures ---------------------------------------------------------------
cp "$here/arm.bvh" "$d/arm.bvh"  # a two-link arm (cli_test.sh's)
cam=200,80,60,160,120:0,5,60:0,5,0
"$inv" render "$d/arm.bvh" --camera "$cam" --textured -o "$d/clip.y4m" 2>/dev/null || bad "fixture: render clip.y4m"
printf '0 1 2 3 0 0 0 0 0 0\n' > "$d/kf.txt"
printf 'Base 80 60\nUpper Arm_end 130 60\n' > "$d/clicks.txt"
printf '0 1 2 3\n' > "$d/kf_short.txt"
for f in clip.y4m arm.bvh kf.txt; do cp "$d/$f" "$d/$f.orig"; done
ln -s clip.y4m "$d/clip_link.y4m"
mkdir "$d/sub"
printf 'old\n' > "$d/sub/target.y4m"
ln -s sub/target.y4m "$d/out_link.y4m"
{ printf 'P5\n64 64\n255\n'; head -c 4096 /dev/zero | tr '\0' '\200'; } > "$d/f.pgm"

# sound models of a version this invanim does not read, or a key its version does not have
printf 'invanim-sound-model 3\nform drive\n' > "$d/v3_sound.model"
printf 'invanim-sound-model 1\nform drive\nsound-order 2\n' > "$d/v1_form_sound.model"

# strokes and models of them (hand-made ones with values past the limits)
printf '0 0\n1 1\n2 0\n3 1\n4 0\n' > "$d/s1.txt"
printf '0 0\n1 -1\n2 0\n3 -1\n4 0\n' > "$d/s2.txt"
printf '0 0\n0 1\n0 2\n0 3\n' > "$d/s3.txt"
for f in s1.txt; do cp "$d/$f" "$d/$f.orig"; done
"$inv" learn -o "$d/strokes.model" "$d/s1.txt:up" "$d/s2.txt:down" "$d/s3.txt:line" 2>/dev/null || bad "fixture: strokes.model"
cp "$d/strokes.model" "$d/strokes.model.orig"
smodel() { # FILE MATCH_LINE FIRST_ROW
  { printf 'invanim-model 1\nkind strokes\ndim 2\n%s\nreject none\nclass a\ntemplate 0\n%s\n' "$2" "$3"
    printf '1 0 0.6 0.8\n2 0 0.6 0.8\n3 0 0.6 0.8\n'; } > "$d/$1"
}
smodel big_value.model 'match 4 1 0.05 0' '5000 0 0.6 0.8'
smodel big_q16.model 'match 4 1 0.05 0' '40000 0 0.6 0.8'
smodel big_dir.model 'match 4 1 0.05 0' '0 0 3 0.8'
smodel neg_dirw.model 'match 4 1 -1 0' '0 0 0.6 0.8'

# pose clips: a small body (the pelvis has two legs), walking, kicking, and
# one whose root jumps 40000 units between two frames
gen_bvh() { # FILE FRAMES KIND
  awk -v n="$2" -v kind="$3" 'BEGIN {
    print "HIERARCHY"; print "ROOT Hips"; print "{"; print " OFFSET 0 0 0"
    print " CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
    split("Left Right", side, " ")
    for (s = 1; s <= 2; s++) {
      print " JOINT " side[s] "UpLeg"; print " {"; printf "  OFFSET %d 0 0\n", s == 1 ? 1 : -1
      print "  CHANNELS 3 Zrotation Xrotation Yrotation"
      print "  JOINT " side[s] "Leg"; print "  {"; print "   OFFSET 0 -4 0"
      print "   CHANNELS 3 Zrotation Xrotation Yrotation"
      print "   End Site"; print "   {"; print "    OFFSET 0 -4 0"; print "   }"; print "  }"; print " }"
    }
    print "}"; print "MOTION"; print "Frames: " n; print "Frame Time: 0.04"
    for (f = 0; f < n; f++) {
      t = f / 25.0; a = (kind == "kick") ? 70 * sin(3.1 * t) : 25 * sin(6.2 * t)
      z = (kind == "jump") ? (f < n / 2 ? -20000 : 20000) : 0.8 * f
      yaw = (kind == "kick") ? 2 * f : 0
      ka = (a > 0) ? a / 2 : 0; kb = (-a > 0) ? -a / 2 : 0
      printf "0 8 %.4f 0 0 %.4f  %.4f %.4f 0  %.4f %.4f 0  %.4f %.4f 0  %.4f %.4f 0\n", z, yaw, 5 * sin(t), a, 0, ka, 5 * cos(t), -a, 0, kb
    }
  }' > "$1"
}
gen_bvh "$d/walk1.bvh" 60 walk
gen_bvh "$d/walk2.bvh" 70 walk
gen_bvh "$d/kick1.bvh" 60 kick
gen_bvh "$d/kick2.bvh" 66 kick
gen_bvh "$d/jump.bvh" 40 jump
# (rotations: the encoding whose fixed and float builds agree to 1e-4 on
# these small bodies; the checks below are of the channels and the model)
"$inv" learn -o "$d/pose.model" --encoding rotations "$d/walk1.bvh:walk" "$d/walk2.bvh:walk" "$d/kick1.bvh:kick" "$d/kick2.bvh:kick" \
  2>/dev/null || bad "fixture: pose.model"
awk '/^axis / && !done { $3 = "30000"; done = 1 } { print }' "$d/pose.model" > "$d/big_axis.model"
awk '/^mean / { for (i = 2; i <= NF; i++) $i = "30000" } /^motion / { $2 = "30000"; $3 = "-30000" } { print }' \
  "$d/pose.model" > "$d/big_mean.model"
# (a speed scale of 2^-13, exact in Q16.16: the jump's speed channel in range)
awk '/^motion / { $3 = "0.00012207" } { print }' "$d/pose.model" > "$d/scaled.model"

# a flow model (two rendered takes of the built-in motions at 160x120)
mkdir "$d/mo"
"$inv" motions "$d/mo" --takes 1 >/dev/null 2>&1 || bad "fixture: motions"
for m in wave raise; do
  "$inv" render "$d/mo/train_${m}_1.bvh" --camera 150,80,60,160,120:0,100,340:0,95,0 --textured --noise 2 \
    -o "$d/mo/$m.y4m" 2>/dev/null || bad "fixture: render $m"
done
"$inv" learn -o "$d/flow.model" --grid 10x8 "$d/mo/wave.y4m:wave" "$d/mo/raise.y4m:raise" 2>/dev/null ||
  bad "fixture: flow.model"
sed 's/^flow [0-9]* [0-9]* /flow 256 256 /' "$d/flow.model" > "$d/big_grid.model"

# counts
awk 'BEGIN { print "HIERARCHY\nROOT Base\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"
             print "\tEnd Site\n\t{\n\t\tOFFSET 5 0 0\n\t}\n}\nMOTION\nFrames: 36000\nFrame Time: 0.008333333"
             for (f = 0; f < 36000; f++) printf "%d 0 0 0 0 0\n", f % 100 }' > "$d/long.bvh"
sed 's/^Frames: 3$/Frames: 2147483648/' "$d/arm.bvh" > "$d/huge_count.bvh"
sed 's/^Frames: 3$/Frames: 2.5/' "$d/arm.bvh" > "$d/frac_count.bvh"

# NUL bytes
printf '0 1 2 3 0 0 0 0 0 0\n2 1 2\0003 0 0 0 0 0 0\n' > "$d/kf_nul.txt"
printf 'Base 80 60\n# c\nUpper\000Arm_end 130 60\n' > "$d/clicks_nul.txt"
printf '10 10\n20\000 20\n' > "$d/pts_nul.txt"
printf "S -> 'a' 'b' [1.0]\n" > "$d/g.pcfg"
printf 'a:1\nb:0.5\000 a:1\n' > "$d/lat_nul.lat"
printf '0 0\n1\000 1\n2 0\n' > "$d/s_nul.txt"
printf 'Upper\000Arm 1\n' > "$d/shape_nul.txt"
# likelihoods and probabilities out of range
printf 'a:1e200000\nb:1\n' > "$d/lat_big.lat"
printf 'a:1\nb:1e-100000\n' > "$d/lat_tiny.lat"
printf "S -> 'a' [1e-100000] | 'b' [1.0]\n" > "$d/g_tiny.pcfg"
printf "S -> S [0.999] | 'a' [0.001]\n" > "$d/cycle.pcfg"
printf "S -> A 'b' [0.3] | 'b' [0.7]\nA -> 'a' [1.0]\nT -> 'c' [0.5] | U [0.5]\nU -> U 'x' [1.0]\n" > "$d/g_unreach.pcfg"

# ---- the table ----------------------------------------------------------------
row=0
while IFS= read -r line; do
  case "$line" in ''|'#'*) continue ;; esac
  # (cut, not read: an empty column between two TABs stays a column)
  name=$(printf '%s\n' "$line" | cut -f1)
  want=$(printf '%s\n' "$line" | cut -f2)
  msg=$(printf '%s\n' "$line" | cut -f3)
  cmd=$(printf '%s\n' "$line" | cut -f4)
  check=$(printf '%s\n' "$line" | cut -s -f5)
  row=$((row + 1))
  o="$d/out_$row"
  sub() { printf '%s' "$1" | sed -e "s|{invf}|${inv}_float|g" -e "s|{inv}|$inv|g" -e "s|{d}|$d|g" -e "s|{o}|$o|g"; }
  c=$(sub "$cmd")
  m=$(sub "$msg")
  sh -c "$c" >"$d/row.out" 2>"$d/row.err"
  rc=$?
  why=""
  [ "$rc" -eq "$want" ] || why="exit $rc, want $want"
  if [ -n "$m" ] && ! grep -qF -- "$m" "$d/row.err"; then why="${why:+$why; }stderr lacks '$m'"; fi
  if [ "$rc" -ne 0 ] && { [ -e "$o" ] || ls "$d" | grep -q "^out_$row\."; }; then why="${why:+$why; }output left"; fi
  if [ -n "$check" ] && ! sh -c "$(sub "$check")" >/dev/null 2>&1; then why="${why:+$why; }check failed: $check"; fi
  if [ -z "$why" ]; then ok; else bad "$name: $why; stderr: $(head -c 300 "$d/row.err")"; fi
done < "$table"
[ "$row" -ge 50 ] && ok || bad "only $row rows read from $table"
# no temporary anywhere after all of it
left=$(find "$d" -name '*.tmp*' | head -n 3)
[ -z "$left" ] && ok || bad "temporaries left: $left"

# ---- signals ------------------------------------------------------------------
# (env --default-signal: a shell starts background jobs with SIGINT and
# SIGQUIT ignored, and an ignored signal stays ignored, as for nohup)
dflt="env --default-signal=INT,QUIT"
$dflt true 2>/dev/null || dflt=""
# render: a 36000-frame clip at 320x240 takes far longer than the 0.5 s
# before the signal; afterwards neither the output nor a temporary exists
for sig in INT TERM HUP; do
  $dflt "$inv" render "$d/long.bvh" --camera 300,160,120,320,240:0,5,60:0,5,0 -o "$d/sig_$sig.y4m" 2>/dev/null &
  pid=$!
  sleep 0.5
  kill -"$sig" "$pid"
  wait "$pid" 2>/dev/null
  rc=$?
  n=$(ls "$d" | grep -c "^sig_$sig\.y4m")
  if [ "$rc" -gt 128 ] && [ "$n" -eq 0 ]; then ok; else bad "render SIG$sig: exit $rc, $n files left"; fi
done
# watch --record from a stream that does not end: each signal commits
# what was recorded (every frame the summary counts)
frames() { echo $(( ($(wc -c < "$1") - $(head -n 1 "$1" | wc -c)) / 19206 )); }
for sig in INT TERM HUP QUIT; do
  mkfifo "$d/fifo_$sig"
  "$b/y4m_loop" "$d/mo/wave.y4m" 2000000 > "$d/fifo_$sig" 2>/dev/null &
  lpid=$!
  $dflt "$inv" watch --source file:- --model "$d/flow.model" --quiet --record "$d/rec_$sig.y4m" \
    < "$d/fifo_$sig" > "$d/rec_$sig.out" 2> "$d/rec_$sig.err" &
  wpid=$!
  sleep 1
  kill -"$sig" "$wpid"
  wait "$wpid"
  rc=$?
  kill "$lpid" 2>/dev/null
  wait "$lpid" 2>/dev/null
  nf=0
  [ -f "$d/rec_$sig.y4m" ] && nf=$(frames "$d/rec_$sig.y4m")
  seen=$(sed -n 's/^summary frames=\([0-9]*\) .*/\1/p' "$d/rec_$sig.out")
  tmps=$(ls "$d" | grep -c "^rec_$sig\.y4m\.tmp")
  if [ "$rc" = 0 ] && [ "$nf" -gt 0 ] && [ "$nf" = "$seen" ] && [ "$tmps" -eq 0 ]; then ok; else
    bad "watch --record SIG$sig: exit '$rc', $nf frames recorded, summary '$seen', $tmps temporaries; $(cat "$d/rec_$sig.err")"
  fi
done

echo "bad_inputs: $row rows of $table and the signals"
echo "bad_inputs: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
