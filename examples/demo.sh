#!/bin/sh
# make demo: the README's first command.  Usage: examples/demo.sh BUILD_DIR
#
# The live pipeline end to end on built-in data, with nothing but the
# invanim CLI: the body model performs three actions (invanim motions), each
# rendered textured with sensor noise as a camera would see it (invanim
# render); a flow model is learned from six takes of each (invanim learn);
# then invanim watch runs over a clip of the actions in a random order with
# alarms to stdout, and over a clip of other motion (a bow, a step aside, a
# head turn), which must raise none.  The recognised actions must come out
# in the clip's order.  A picture of the events' frames (tracked points,
# their flow, the action) is written to BUILD_DIR/demo_watch.ppm.
b=${1:-build}
I="$b/invanim"
d="$b/demo"
CAM=300,160,120,320,240:0,100,340:0,95,0
ROI=80,0,160,240
rm -rf "$d" && mkdir -p "$d" || exit 1
"$I" motions "$d" >/dev/null || exit 1
for f in "$d"/*.bvh; do
  "$I" render "$f" --camera "$CAM" --textured --noise 2 -o "${f%.bvh}.y4m" || exit 1
done
echo "demo: rendered $(ls "$d"/*.y4m | wc -l | tr -d ' ') clips at 320x240 (camera $CAM)"
set --
for f in "$d"/train_*.y4m; do
  l=$(basename "$f" .y4m | sed 's/^train_\(.*\)_[0-9]*$/\1/')
  set -- "$@" "$f:$l"
done
"$I" learn -o "$d/actions.model" --roi "$ROI" --grid 10x12 "$@" || exit 1
echo "demo: invanim watch --source file:$d/sequence.y4m --model $d/actions.model --alarm stdout"
"$I" watch --source "file:$d/sequence.y4m" --model "$d/actions.model" --alarm stdout \
  --picture "$b/demo_watch.ppm" > "$d/watch.out" || exit 1
cat "$d/watch.out"
got=$(sed -n 's/^event .* action=\([^ ]*\) .*/\1/p' "$d/watch.out" | tr '\n' ' ')
want=$(tr '\n' ' ' < "$d/sequence.txt")
echo "demo: the clip's actions:   $want"
echo "demo: recognised, in order: $got"
"$I" watch --source "file:$d/other.y4m" --model "$d/actions.model" --alarm stdout --quiet > "$d/other.out" || exit 1
false_alarms=$(grep -c '^alarm' "$d/other.out")
echo "demo: other motion (a bow, a step aside, a head turn): $false_alarms alarms"
echo "demo: view $b/demo_watch.ppm (ffmpeg -i $b/demo_watch.ppm demo.png converts it)"
if [ "$got" != "$want" ] || [ "$false_alarms" -ne 0 ]; then
  echo "demo: FAILED"
  exit 1
fi
echo "demo: ok: every action recognised in order, no false alarm"
