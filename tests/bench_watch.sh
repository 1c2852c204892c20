#!/bin/sh
# make bench-watch: the live pipeline (issue 7's targets).
#
#   1. Recognition over 12 seeds of the built-in motions (invanim motions
#      --seed S): per seed, a model learned from 6 takes of each action,
#      then invanim watch on that seed's sequence (6 actions in a random
#      order: how many named right and in order) and on its other-motion
#      clip (false alarms); the worst latency.
#   2. Speed at 320x240 with the demo's region (160x240, 120 points):
#      frames per second (the best of 3 runs of the whole sequence), and
#      instructions per frame under callgrind (the difference of two runs,
#      so start-up does not count), when valgrind is installed.
#   3. Soak: 100,000 frames through standard input (the other-motion clip
#      looped, file:-): alarms (must be 0) and peak memory against a run of
#      1,000 frames.
# Usage: tests/bench_watch.sh BUILD_DIR [--quick]   (--quick: 3 seeds, 20,000-frame soak)
b=${1:-build}
I="$b/invanim"
quick=${2:-}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ia_bw.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
CAM=300,160,120,320,240:0,100,340:0,95,0
ROI=80,0,160,240
seeds="1 2 3 4 5 6 7 8 9 10 11 12"
soak=100000
[ "$quick" = --quick ] && { seeds="1 2 3"; soak=20000; }

echo "== bench-watch 1: recognition, seeds $seeds (6 training takes per action)"
right=0; total=0; inorder=0; nseq=0; falses=0; latmax=0
for s in $seeds; do
  d="$tmp/s$s"; mkdir -p "$d"
  "$I" motions "$d" --seed "$s" >/dev/null || exit 1
  for f in "$d"/*.bvh; do "$I" render "$f" --camera "$CAM" --textured --noise 2 --seed "$s" -o "${f%.bvh}.y4m" || exit 1; done
  set --
  for f in "$d"/train_*.y4m; do l=$(basename "$f" .y4m | sed 's/^train_\(.*\)_[0-9]*$/\1/'); set -- "$@" "$f:$l"; done
  "$I" learn -o "$d/m.model" --roi "$ROI" --grid 10x12 "$@" 2>/dev/null || exit 1
  "$I" watch --source "file:$d/sequence.y4m" --model "$d/m.model" >"$d/w.out" || exit 1
  "$I" watch --source "file:$d/other.y4m" --model "$d/m.model" >"$d/o.out" || exit 1
  got=$(sed -n 's/^event .* action=\([^ ]*\) .*/\1/p' "$d/w.out" | tr '\n' ' ')
  want=$(tr '\n' ' ' < "$d/sequence.txt")
  # actions named right: the longest common subsequence of got and want
  r=$(printf '%s\n%s\n' "$got" "$want" | awk 'NR==1{n=split($0,a," ")} NR==2{m=split($0,c," ")
      for(i=0;i<=n;i++)for(j=0;j<=m;j++)L[i,j]=0
      for(i=1;i<=n;i++)for(j=1;j<=m;j++)L[i,j]=(a[i]==c[j])?L[i-1,j-1]+1:(L[i-1,j]>L[i,j-1]?L[i-1,j]:L[i,j-1])
      print L[n,m]}')
  nw=$(echo $want | wc -w); ng=$(echo $got | wc -w)
  fa=$(grep -c '^alarm' "$d/o.out")
  lat=$(sed -n 's/.*latency_max=\([0-9]*\).*/\1/p' "$d/w.out")
  [ "$lat" -gt "$latmax" ] && latmax=$lat
  right=$((right + r)); total=$((total + nw)); falses=$((falses + fa)); nseq=$((nseq + 1))
  [ "$got" = "$want" ] && inorder=$((inorder + 1))
  printf '   seed %2d: %d/%d right (%d events), false alarms on other motion: %d; want [%s] got [%s]\n' "$s" "$r" "$nw" "$ng" "$fa" "$want" "$got"
done
echo "   actions named right: $right/$total; sequences exactly right: $inorder/$nseq; false alarms: $falses over $nseq other-motion clips; worst latency $latmax frames (target 2)"

echo "== bench-watch 2: speed at 320x240 (region 160x240, grid 10x12)"
d="$tmp/s$(echo $seeds | cut -d' ' -f1)"
best=0
for k in 1 2 3; do
  fps=$("$I" watch --source "file:$d/sequence.y4m" --model "$d/m.model" --quiet | sed -n 's/.* fps=\([0-9.]*\) .*/\1/p')
  best=$(awk -v a="$best" -v b="$fps" 'BEGIN { print (b > a) ? b : a }')
done
nf=$(sed -n 's/^summary frames=\([0-9]*\) .*/\1/p' "$d/w.out")
echo "   $nf frames: $best frames per second on one core (best of 3; reading the file included; target 200)"
if command -v valgrind >/dev/null 2>&1; then
  ir() { valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" "$I" watch --source "file:$d/sequence.y4m" --model "$d/m.model" --quiet --frames "$1" >/dev/null 2>"$tmp/cg.err"
         sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$tmp/cg.err"; }
  a=$(ir 20); z=$(ir "$nf")
  echo "   instructions per frame (callgrind, frames 20..$nf): $(( (z - a) / (nf - 20) ))"
else
  echo "   instructions per frame: skipped (no valgrind)"
fi

echo "== bench-watch 3: soak, $soak frames through standard input (the other-motion clip looped)"
o="$d/other.y4m"
"$b/y4m_loop" "$o" 1000 | "$I" watch --source file:- --model "$d/m.model" --quiet >"$tmp/short.out"
start=$(date +%s)
"$b/y4m_loop" "$o" "$soak" | "$I" watch --source file:- --model "$d/m.model" --quiet >"$tmp/soak.out"
secs=$(( $(date +%s) - start ))
r1=$(sed -n 's/.*maxrss_kb=\([0-9]*\).*/\1/p' "$tmp/short.out")
rn=$(sed -n 's/.*maxrss_kb=\([0-9]*\).*/\1/p' "$tmp/soak.out")
tail -1 "$tmp/soak.out" | sed 's/^/   /'
al=$(sed -n 's/.* alarms=\([0-9]*\) .*/\1/p' "$tmp/soak.out")
fr=$(sed -n 's/^summary frames=\([0-9]*\) .*/\1/p' "$tmp/soak.out")
echo "   $fr frames in ${secs}s: alarms $al (target 0); peak memory $rn KB against $r1 KB after 1,000 frames"
status=0
[ "$fr" = "$soak" ] && [ "$al" -eq 0 ] && [ "$rn" -le $((r1 + 512)) ] || { echo "   soak: FAILED"; status=1; }
exit $status
