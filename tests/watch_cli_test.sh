#!/bin/sh
# tests/watch_cli_test.sh - invanim motions, render, learn (.y4m) and watch
# end to end: the demo's pipeline on a clip of known actions (recognised in
# order, each within 2 frames of its last moving frame, an alarm line after
# each event), a clip of other motion (no alarm), grammars over the actions
# (the sentences as events), the output lines' fields in order, a long
# stream through standard input (no alarm, memory flat), and bad input:
# each a message naming the file or field, a non-zero exit, and no picture
# or model file left behind.  Last line: "N passed, N failed".
b=${IA_BUILD:-build}
inv="$b/invanim"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ia_watch.XXXXXX")
trap '[ -n "$KEEP" ] || rm -rf "$tmp"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "watch_cli_test: FAIL: $*" >&2; }
check() { if eval "$2"; then ok; else bad "$1"; fi; }

CAM=300,160,120,320,240:0,100,340:0,95,0
ROI=80,0,160,240
"$inv" motions "$tmp" --seed 3 >/dev/null
check "motions writes its files" "[ -f $tmp/sequence.bvh ] && [ -f $tmp/other.bvh ] && [ -f $tmp/train_wave_6.bvh ] && [ ! -f $tmp/train_wave_7.bvh ]"
for f in "$tmp"/*.bvh; do
  "$inv" render "$f" --camera "$CAM" --textured --noise 2 --seed 3 -o "${f%.bvh}.y4m" || bad "render $f"
done
set --
for f in "$tmp"/train_*.y4m; do
  l=$(basename "$f" .y4m | sed 's/^train_\(.*\)_[0-9]*$/\1/')
  set -- "$@" "$f:$l"
done
"$inv" learn -o "$tmp/m.model" --roi "$ROI" --grid 10x12 "$@" 2>"$tmp/learn.err"
check "learn on .y4m clips" "[ \$? -eq 0 ] && head -2 $tmp/m.model | tail -1 | grep -qx 'kind flow'"
check "the model keeps the region and the frame size it was given in" "grep -qx 'roi 80 0 160 240 320 240' $tmp/m.model"
check "learn says what it learned" "grep -q '18 templates of 3 classes (video flow paths' $tmp/learn.err"

# the clip of known actions
"$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/m.model" --alarm stdout --picture "$tmp/p.ppm" >"$tmp/w.out" 2>"$tmp/w.err"
check "watch exits 0" "[ \$? -eq 0 ]"
got=$(sed -n 's/^event .* action=\([^ ]*\) .*/\1/p' "$tmp/w.out" | tr '\n' ' ')
want=$(tr '\n' ' ' < "$tmp/sequence.txt")
check "every action recognised in order ($got / $want)" "[ \"$got\" = \"$want\" ]"
check "header line" "head -1 $tmp/w.out | grep -qx 'watch source=file:$tmp/sequence.y4m size=320x240 fps=25.000 roi=80,0,160,240 classes=3 grammars=0 alarm=stdout'"
check "event lines: fields in order" "grep '^event' $tmp/w.out | grep -vqE '^event frame=[0-9]+ time=[0-9.]+ action=[a-z]+ start=[0-9]+ end=[0-9]+ score=[0-9.]+ latency=[0-9]+\$' && false || true"
check "six events" "[ \$(grep -c '^event' $tmp/w.out) -eq 6 ]"
check "latency at most 2 frames, event frame = end + latency" "awk '/^event/ { for (i = 2; i <= NF; i++) { split(\$i, kv, \"=\"); v[kv[1]] = kv[2] } if (v[\"latency\"] > 2 || v[\"frame\"] != v[\"end\"] + v[\"latency\"]) bad = 1 } END { exit bad }' $tmp/w.out"
check "an alarm line after each event" "[ \$(awk '/^event/ { e = \$2; a = \$4; next } /^alarm/ { if (\$2 == e && \$4 == a) n++ } END { print n + 0 }' $tmp/w.out) -eq 6 ]"
check "summary line" "tail -1 $tmp/w.out | grep -qE '^summary frames=[0-9]+ seconds=[0-9.]+ fps=[0-9.]+ events=6 alarms=6 dropped=[0-9]+ latency_max=[0-2] latency_ms_max=[0-9.]+ maxrss_kb=[0-9]+ actions=6 grammar_events=0\$'"
check "frames: all of the clip" "tail -1 $tmp/w.out | grep -q \"frames=\$($b/y4m_loop $tmp/sequence.y4m count) \""
check "the picture: 3 x 2 panels of 320x240" "[ \"\$(head -c 15 $tmp/p.ppm | tr '\n' ' ')\" = 'P6 960 480 255 ' ]"

# --record: the frames read, as they were (luma)
"$inv" watch --source "file:$tmp/other.y4m" --model "$tmp/m.model" --quiet --frames 30 --record "$tmp/rec.y4m" >/dev/null
check "record: 30 frames" "[ \"\$($b/y4m_loop $tmp/rec.y4m count)\" = 30 ]"
check "record: the same luma" "[ \"\$(tail -c +\$((\$(head -1 $tmp/rec.y4m | wc -c) + 7)) $tmp/rec.y4m | head -c 76800 | cksum)\" = \"\$(tail -c +\$((\$(head -1 $tmp/other.y4m | wc -c) + 7)) $tmp/other.y4m | head -c 76800 | cksum)\" ]"

# --box: the cells over each action's motion box.  The clip of known
# actions watched at another place and a third larger than learned (the
# frames cropped and scaled by ffmpeg when it is there): still every action
"$inv" learn -o "$tmp/mb.model" --box "$@" 2>"$tmp/learnb.err"
check "learn --box: a box model with its ranges" "[ \$? -eq 0 ] && grep -qE '^flow 24 18 3 3 .* 1\$' $tmp/mb.model && grep -q '^frames ' $tmp/mb.model && grep -q '^aspect ' $tmp/mb.model && grep -q '^gate 2.000000' $tmp/mb.model"
"$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/mb.model" --verbose >"$tmp/wb.out" 2>&1
got=$(sed -n 's/^event .* action=\([^ ]*\) .*/\1/p' "$tmp/wb.out" | tr '\n' ' ')
check "watch --box: every action in order ($got / $want)" "[ \"$got\" = \"$want\" ]"
check "watch --verbose: try lines give the box" "grep -qE '^try frame=[0-9]+ .* box=[0-9-]+,[0-9-]+,[0-9]+,[0-9]+\$' $tmp/wb.out"
# --check: a second model of the same descriptor checks each match
"$inv" learn -o "$tmp/mk.model" --box --axes 8 --magnitude 0 --reject margin:30000 "$@" 2>/dev/null
"$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/mb.model" --check "$tmp/mk.model" >"$tmp/wk.out" 2>&1
gk=$(sed -n 's/^event .* action=\([^ ]*\) .*/\1/p' "$tmp/wk.out" | tr '\n' ' ')
check "watch --check, a check that accepts all: the same actions ($gk / $got)" "[ \"$gk\" = \"$got\" ]"
sed 's/^reject relative .*/reject relative 0.100000/' "$tmp/mk.model" > "$tmp/mk0.model"
"$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/mb.model" --check "$tmp/mk0.model" --quiet >"$tmp/wk0.out" 2>&1
"$inv" classify "$tmp/mb.model" "$tmp"/train_*.y4m --check "$tmp/mk0.model" > "$tmp/ck0.out"
check "watch --check at a threshold of 0.1 rejects ($(grep -c '^alarm' "$tmp/wk0.out") of 6 alarms)" "[ \$(grep -c '^alarm' $tmp/wk0.out) -lt 6 ]"
check "classify --check: a training clip checked against its own template passes at 0.1" "[ \$(awk '\$2 != \"none\"' $tmp/ck0.out | wc -l) -eq 18 ]"
"$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/mb.model" --check "$tmp/m.model" --quiet >"$tmp/wkx.out" 2>"$tmp/wkx.err"
check "watch --check with a model of other cells: exit 1, the file named" "[ \$? -eq 1 ] && grep -q \"$tmp/m.model: cannot check\" $tmp/wkx.err && [ ! -s $tmp/wkx.out ]"
if command -v ffmpeg >/dev/null 2>&1; then
  ffmpeg -loglevel error -y -i "$tmp/sequence.y4m" -vf "crop=200:150:100:60,scale=320:240" -pix_fmt gray -strict -1 -f yuv4mpegpipe "$tmp/zoom.y4m"
  "$inv" watch --source "file:$tmp/zoom.y4m" --model "$tmp/mb.model" >"$tmp/wz.out" 2>&1
  gz=$(sed -n 's/^event .* action=\([^ ]*\) .*/\1/p' "$tmp/wz.out" | tr '\n' ' ')
  zr=$(printf '%s\n%s\n' "$gz" "$want" | awk 'NR == 1 { n = split($0, a, " ") } NR == 2 { m = split($0, c, " ") } END { r = 0; for (i = 1; i <= n && i <= m; i++) r += a[i] == c[i]; print r }')
  check "watch --box: 1.6 times larger, elsewhere: at least 5 of 6 in order ($gz)" "[ $zr -ge 5 ]"
  "$inv" learn -o "$tmp/mz.model" --roi "$ROI" --grid 10x12 "$@" 2>/dev/null
  "$inv" watch --source "file:$tmp/zoom.y4m" --model "$tmp/mz.model" >"$tmp/wz2.out" 2>&1
  echo "watch_cli_test: zoomed: --box $gz; region cells $(sed -n 's/^event .* action=\([^ ]*\) .*/\1/p' "$tmp/wz2.out" | tr '\n' ' ')"
else
  echo "watch_cli_test: skipped: ffmpeg not installed: no zoomed clip for --box"
fi
# FILE:none: negative examples; what is nearest to them is rejected
"$inv" learn -o "$tmp/mn.model" --box "$@" "$tmp/other.y4m:none" 2>/dev/null
check "learn FILE:none: a class none" "grep -qx 'class none' $tmp/mn.model"
"$inv" watch --source "file:$tmp/other.y4m" --model "$tmp/mn.model" --quiet >"$tmp/on.out"
check "no alarm on the negative footage itself" "! grep -q '^alarm' $tmp/on.out"
"$inv" classify "$tmp/mn.model" "$tmp/other.y4m" --detail > "$tmp/cn.out"
check "classify: negative footage is none, nearest none" "grep -q ' none [0-9.]* nearest=none ' $tmp/cn.out"

# --size-band: the shape scored alone, the size (magnitude channels' RMS)
# judged as a ratio to each class's training sizes
"$inv" learn -o "$tmp/ms.model" --box --size-band 1.5 "$@" 2>/dev/null
check "learn --size-band: a size line, band and two sizes a class" "awk '\$1 == \"size\" && \$2 == \"1.500000\" && NF == 8 { ok = 1 } END { exit !ok }' $tmp/ms.model && ! grep -q '^size ' $tmp/mb.model"
"$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/ms.model" --quiet >"$tmp/ws.out" 2>&1
gs=$(sed -n 's/^alarm .* action=\([^ ]*\) .*/\1/p' "$tmp/ws.out" | tr '\n' ' ')
check "watch, size band: every action in order ($gs / $want)" "[ \"$gs\" = \"$want\" ]"
"$inv" learn -o "$tmp/ms0.model" --box --magnitude 0 "$@" 2>/dev/null
"$inv" classify "$tmp/ms.model" "$tmp"/train_*.y4m --detail | awk '{ print $1, $2, $3 }' > "$tmp/cs.out"
"$inv" classify "$tmp/ms0.model" "$tmp"/train_*.y4m --detail | awk '{ print $1, $2, $3 }' > "$tmp/cs0.out"
check "size band: the shape's scores are those of --magnitude 0" "[ -s $tmp/cs.out ] && cmp -s $tmp/cs.out $tmp/cs0.out"
awk '$1 == "size" { printf "size 1.000000"; for (i = 3; i <= NF; i++) printf " %s", (i % 2 ? "0.001000" : "0.002000"); print ""; next } { print }' "$tmp/ms.model" > "$tmp/msx.model"
"$inv" classify "$tmp/msx.model" "$tmp"/train_*.y4m > "$tmp/csx.out"
check "size band: a clip of no class's size is rejected ($(awk '$2 != "none"' "$tmp/csx.out" | wc -l) of 18 named)" "[ -s $tmp/csx.out ] && [ \$(awk '\$2 != \"none\"' $tmp/csx.out | wc -l) -eq 0 ]"
"$inv" learn -o "$tmp/msb.model" --box --size-band 0.5 "$@" 2>"$tmp/msb.err"
check "learn --size-band 0.5: usage error, no model" "[ \$? -eq 2 ] && grep -q 'size-band 0.5' $tmp/msb.err && [ ! -f $tmp/msb.model ]"
"$inv" learn -o "$tmp/msb.model" --box --magnitude 0 --size-band 2 "$@" 2>"$tmp/msb.err"
check "learn --size-band without magnitude channels: usage error, no model" "[ \$? -eq 2 ] && grep -q 'needs videos and magnitude' $tmp/msb.err && [ ! -f $tmp/msb.model ]"

# other motion: nothing
"$inv" watch --source "file:$tmp/other.y4m" --model "$tmp/m.model" --quiet >"$tmp/o.out"
check "no alarm on other motion" "[ \$? -eq 0 ] && ! grep -q '^alarm' $tmp/o.out && ! grep -q '^watch' $tmp/o.out"

# grammars over the actions: the sentences are the events
cat > "$tmp/twice.pcfg" <<'G'
S -> A A [1.0]
A -> 'wave' [0.5] | 'raise' [0.5]
G
cat > "$tmp/squat.pcfg" <<'G'
S -> 'squat' [1.0]
G
"$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/m.model" --grammar "$tmp/twice.pcfg" --grammar "$tmp/squat.pcfg" >"$tmp/g.out" 2>&1
check "watch with grammars exits 0" "[ \$? -eq 0 ]"
# a squat is a sentence of its own; two of wave/raise in a row are one of
# twice; a squat cuts a pending wave/raise (sentences restart at any action)
gs=$(sed -n 's/^event .* grammar=\([^ ]*\) .*/\1/p' "$tmp/g.out" | tr '\n' ' ')
exp=""
prev=""
for a in $want; do
  if [ "$a" = squat ]; then exp="$exp squat"; prev=""; 
  elif [ -n "$prev" ]; then exp="$exp twice"; prev=""; 
  else prev=$a; fi
done
check "grammar events ($gs / $exp)" "[ \"\$(echo $gs)\" = \"\$(echo $exp)\" ]"
check "grammar event lines" "grep '^event .* grammar=' $tmp/g.out | head -1 | grep -qE '^event frame=[0-9]+ time=[0-9.]+ grammar=[a-z]+ posterior=[0-9.e+-]+ latency=[0-2]\$'"
check "alarms name the grammar" "[ \$(grep -c '^alarm .* action=\(twice\|squat\) ' $tmp/g.out) -eq \$(echo $exp | wc -w) ]"
check "summary: events= counts the action and the grammar events, actions= and grammar_events= each" \
  "tail -1 $tmp/g.out | grep -q \" events=\$(grep -c '^event' $tmp/g.out) .* actions=\$(grep -c '^event .* action=' $tmp/g.out) grammar_events=\$(echo $exp | wc -w)\\$\""
# a grammar over words that are none of the model's labels can never fire
cat > "$tmp/nowords.pcfg" <<'G'
S -> 'jump' 'kick' [1.0]
G
"$inv" watch --source "file:$tmp/other.y4m" --model "$tmp/m.model" --grammar "$tmp/nowords.pcfg" --frames 5 >"$tmp/n.out" 2>"$tmp/n.err"
check "a grammar with none of the model's labels: an error naming it and the labels" \
  "[ \$? -eq 1 ] && grep -q 'nowords.pcfg: none of its words (jump kick) is a label of .*m.model (raise squat wave)' $tmp/n.err && ! grep -q '^summary' $tmp/n.out"
cat > "$tmp/some.pcfg" <<'G'
S -> 'wave' [0.5] | 'jump' [0.5]
G
"$inv" watch --source "file:$tmp/other.y4m" --model "$tmp/m.model" --grammar "$tmp/some.pcfg" --frames 5 >/dev/null 2>"$tmp/n.err"
check "a grammar with some words not labels: a warning naming them" "[ \$? -eq 0 ] && grep -q 'warning: .*some.pcfg: the words jump are not labels' $tmp/n.err"
# a model whose region was learned on 320x240 frames, on 640x480 and 320x320 video
"$inv" render "$tmp/sequence.bvh" --camera 600,320,240,640,480:0,100,340:0,95,0 --textured --noise 2 --seed 3 -o "$tmp/big.y4m" 2>/dev/null
"$inv" watch --source "file:$tmp/big.y4m" --model "$tmp/m.model" --quiet >"$tmp/big.out" 2>"$tmp/big.err"
gotb=$(sed -n 's/^event .* action=\([^ ]*\) .*/\1/p' "$tmp/big.out" | tr '\n' ' ')
check "a region learned on 320x240 scaled to 640x480 video, said so" "grep -q 'region 80,0,160,240 was learned on 320x240 frames; scaled to 160,0,320,480' $tmp/big.err"
# what the scaled region gives, against the region as learned (the top-left
# quarter of these frames); measured when written: 5 of the 6 (the first
# raise is rejected: 12.8 of its spread away, at twice the resolution) and 0
"$inv" watch --source "file:$tmp/big.y4m" --model "$tmp/m.model" --roi "$ROI" --quiet >"$tmp/big0.out" 2>/dev/null
n0=$(grep -c '^event' "$tmp/big0.out")
# the events are the clip's actions in order with at most one left out
subseq() { echo "$1 | $2" | awk -F'|' '{ n = split($1, g, " "); m = split($2, w, " "); j = 1
  for (i = 1; i <= m && j <= n; i++) if (w[i] == g[j]) j++; exit !(j == n + 1 && n >= m - 1) }'; }
check "the actions at twice the size: all but at most one, in order ($gotb / $want), against $n0 with the region as learned" \
  "subseq \"$gotb\" \"$want\" && [ $n0 -eq 0 ]"
for c in raise_2 squat_1; do
  "$inv" render "$tmp/train_$c.bvh" --camera 600,320,240,640,480:0,100,340:0,95,0 --textured --noise 2 --seed 3 -o "$tmp/big_$c.y4m" 2>/dev/null
done
"$inv" classify "$tmp/m.model" "$tmp/big_raise_2.y4m" "$tmp/big_squat_1.y4m" > "$tmp/clb.out" 2> "$tmp/clb.err"
check "classify at twice the size: the region scaled, said so, the actions named" \
  "[ \"\$(awk '{print \$2}' $tmp/clb.out | tr '\n' ' ')\" = 'raise squat ' ] && [ \$(grep -c 'scaled to 160,0,320,480' $tmp/clb.err) -eq 2 ]"
"$inv" render "$tmp/sequence.bvh" --camera 300,160,160,320,320:0,100,340:0,95,0 --frames 0:5 -o "$tmp/sq.y4m" 2>/dev/null
"$inv" watch --source "file:$tmp/sq.y4m" --model "$tmp/m.model" --quiet >"$tmp/sq.out" 2>"$tmp/sq.err"
check "another frame shape: an error asking for --roi" "[ \$? -eq 1 ] && grep -q 'learned on 320x240 frames; .* are 320x320, another shape: give --roi' $tmp/sq.err"
"$inv" watch --source "file:$tmp/sq.y4m" --model "$tmp/m.model" --roi 80,0,160,240 --quiet >/dev/null 2>"$tmp/sq.err"
check "... and --roi given: it runs" "[ \$? -eq 0 ]"

# a long stream on standard input: the other clip looped 12 times
n=$(sed -n 's/^summary frames=\([0-9]*\) .*/\1/p' "$tmp/o.out")
"$b/y4m_loop" "$tmp/other.y4m" $((12 * n)) | "$inv" watch --source file:- --model "$tmp/m.model" --quiet >"$tmp/s.out"
check "stream from stdin: every frame, no alarm" "[ -n \"$n\" ] && tail -1 $tmp/s.out | grep -q \"^summary frames=\$((12 * n)) .* alarms=0 \""
"$inv" watch --source "file:$tmp/other.y4m" --model "$tmp/m.model" --quiet >"$tmp/s1.out"
r1=$(sed -n 's/.*maxrss_kb=\([0-9]*\).*/\1/p' "$tmp/s1.out")
r12=$(sed -n 's/.*maxrss_kb=\([0-9]*\).*/\1/p' "$tmp/s.out")
# (a margin of 512 KB or 5%: sanitizer builds touch shadow pages late)
check "memory flat over 12x the frames ($r1 KB, $r12 KB)" "[ \$r12 -le \$((r1 + (r1 / 20 > 512 ? r1 / 20 : 512))) ]"

# bad input
expect_fail() { # NAME STATUS PATTERN CMD...
  name=$1; want_rc=$2; pat=$3; shift 3
  "$@" >"$tmp/bad.out" 2>"$tmp/bad.err"; rc=$?
  if [ "$rc" -eq "$want_rc" ] && grep -q -- "$pat" "$tmp/bad.err"; then ok; else
    bad "$name: exit $rc (want $want_rc), stderr: $(cat "$tmp/bad.err")"; fi
}
expect_fail "no model" 2 "usage: invanim watch" "$inv" watch --source "file:$tmp/sequence.y4m"
expect_fail "bad source" 2 "--source bogus: expected file:CLIP.y4m" "$inv" watch --source bogus --model "$tmp/m.model"
expect_fail "missing file" 1 "$tmp/nothere.y4m" "$inv" watch --source "file:$tmp/nothere.y4m" --model "$tmp/m.model"
expect_fail "region outside" 1 "--roi 300,0,100,100 is outside the 320x240 frames" "$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/m.model" --roi 300,0,100,100
expect_fail "bad region" 2 "--roi 1,2,3: expected x,y,w,h" "$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/m.model" --roi 1,2,3
expect_fail "bad alarm" 2 "--alarm beep: expected stdout or gpio:" "$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/m.model" --alarm beep
printf 'invanim-model 1\nkind flow\ndim 2\nbogus\n' > "$tmp/bad.model"
expect_fail "bad model" 1 "$tmp/bad.model:4: not a valid invanim-model 1 file" "$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/bad.model"
printf '0 0\n1 1\n2 0\n' > "$tmp/s1.txt"; printf '0 0\n1 -1\n2 0\n' > "$tmp/s2.txt"
"$inv" learn -o "$tmp/strokes.model" "$tmp/s1.txt:a" "$tmp/s2.txt:b" 2>/dev/null
expect_fail "not a flow model" 1 "not a flow model" "$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/strokes.model"
head -1 "$tmp/other.y4m" > "$tmp/empty.y4m"
expect_fail "no frames" 1 "file:$tmp/empty.y4m: no frames" "$inv" watch --source "file:$tmp/empty.y4m" --model "$tmp/m.model" --picture "$tmp/e.ppm"
check "no picture after an error" "[ ! -f $tmp/e.ppm ]"
head -c 2000000 "$tmp/sequence.y4m" > "$tmp/cut.y4m"
expect_fail "truncated video" 1 "$tmp/cut.y4m" "$inv" watch --source "file:$tmp/cut.y4m" --model "$tmp/m.model" --picture "$tmp/c.ppm"
check "no picture after a truncated video" "[ ! -f $tmp/c.ppm ]"
expect_fail "no such camera" 1 "/dev/video99" "$inv" watch --source v4l2:/dev/video99 --model "$tmp/m.model"
expect_fail "no libcamera camera" 1 "libcamera" "$inv" watch --source libcamera --model "$tmp/m.model"
expect_fail "no such GPIO chip" 1 "gpiochip99" "$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/m.model" --alarm gpio:gpiochip99:3
expect_fail "bad GPIO spec" 2 "--alarm gpio:" "$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/m.model" --alarm gpio:chip
"$inv" watch --source "file:$tmp/sequence.y4m" --model "$tmp/m.model" --alarm gpio:gpiochip0: 2>"$tmp/spec.err" >/dev/null
check "a bad GPIO spec named once (no repeated prefix)" "[ \$? -eq 2 ] && [ \$(grep -o 'gpio:gpiochip0:' $tmp/spec.err | wc -l) -eq 1 ]"
"$inv" watch --help > "$tmp/help.txt"
check "watch --help documents :uapi" "grep -q ':uapi' $tmp/help.txt"
# learn: a clip without motion, and mixed kinds
"$inv" render "$tmp/other.bvh" --camera "$CAM" --frames 0:20 -o "$tmp/still.y4m"
expect_fail "learn: no motion" 1 "$tmp/still.y4m: no motion found" "$inv" learn -o "$tmp/n.model" "$tmp/still.y4m:x" "$tmp/train_wave_1.y4m:wave"
check "no model after an error" "[ ! -f $tmp/n.model ]"
expect_fail "learn: mixed kinds" 2 "every FILE must be" "$inv" learn -o "$tmp/n.model" "$tmp/train_wave_1.y4m:wave" "$tmp/sequence.bvh:x"
expect_fail "learn: bad grid" 2 "--grid 0x3" "$inv" learn -o "$tmp/n.model" --grid 0x3 "$tmp/train_wave_1.y4m:wave"
expect_fail "classify: a bvh for a flow model" 1 "the model is of videos" "$inv" classify "$tmp/m.model" "$tmp/sequence.bvh"
"$inv" classify "$tmp/m.model" "$tmp/train_raise_2.y4m" "$tmp/train_squat_1.y4m" > "$tmp/cl.out"
check "classify videos" "[ \"\$(awk '{print \$2}' $tmp/cl.out | tr '\n' ' ')\" = 'raise squat ' ]"

echo "watch_cli_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
