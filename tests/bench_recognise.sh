#!/bin/sh
# tests/bench_recognise.sh BUILD [--small] - issue 6's benchmarks, every
# figure measured side by side in this run:
#  1. the $1 unistroke logs, user-dependent, 1 and 3 examples per gesture:
#     the core's recogniser against the plain nearest-template baseline;
#  2. Bandai Namco dataset-2: trained on the normal style (10 classes x 3
#     takes), tested on the active style: accuracy, confusion matrix, the
#     eigenplane without the motion channels, and the DTW 1-NN baseline on
#     joint rotations;
#  3. unknown motions: the relative threshold set so no known active clip
#     (at most 1 in 100) is rejected, dataset-1's clips that are accepted;
#  4. instructions (callgrind) and static RAM of classifying a 200-frame clip.
# --small (make test): fewer $1 draws and subjects, no callgrind; asserts the
# targets.  Skips (exit 0) without ../shared/data.
b=${1:-build}
small=0
[ "$2" = "--small" ] && small=1
data=${IA_DATA:-../shared/data}
inv="$b/invanim"
fail=0
pass=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "bench_recognise: FAIL: $*" >&2; }
if [ ! -d "$data/strokes/dollar1" ] || [ ! -d "$data/mocap/bandai/dataset-2" ]; then
  echo "bench_recognise: skipped: no $data (the \$1 logs and Bandai Namco clips)"
  echo "bench_recognise: 0 passed, 0 failed, 1 skipped"
  exit 0
fi
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ia_rec.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

echo "== \$1 unistroke logs (user-dependent; 10 subjects x 16 gestures x 10)"
if [ $small -eq 1 ]; then
  "$b/bench_dollar" "$data/strokes/dollar1" --draws 20 --subjects 3 > "$tmp/d.txt"
else
  "$b/bench_dollar" "$data/strokes/dollar1" --draws 200 > "$tmp/d.txt"
fi
grep -v "^s[0-9]" "$tmp/d.txt"
acc() { sed -n "s/.*$1 (.*E=1 \([0-9.]*\)%  E=3 \([0-9.]*\)%.*/\1 \2/p" "$tmp/d.txt"; }
set -- $(sed -n 's/^  invanim.*E=1 \([0-9.]*\)%  E=3 \([0-9.]*\)%.*/\1 \2/p' "$tmp/d.txt") \
       $(sed -n 's/^  baseline.*E=1 \([0-9.]*\)%  E=3 \([0-9.]*\)%.*/\1 \2/p' "$tmp/d.txt")
if awk -v a="$1" -v b="$3" -v c="$2" -v d="$4" 'BEGIN { exit !(a > b && c >= d) }'; then ok; else bad "\$1: not above the baseline"; fi
if [ $small -eq 0 ]; then
  if awk -v a="$1" -v c="$2" 'BEGIN { exit !(a >= 99.3 && c >= 99.7) }'; then ok; else bad "\$1 targets"; fi
fi

echo "== Bandai Namco dataset-2: train normal (30 clips), test active (30 clips)"
D="$data/mocap/bandai"
tr=""
for f in "$D"/dataset-2/*.bvh; do l=$(basename "$f" .bvh | sed 's/dataset-2_//; s/_normal_00[0-9]//'); tr="$tr $f:$l"; done
te=""
for f in "$D"/dataset-2-active/*.bvh; do l=$(basename "$f" .bvh | sed 's/dataset-2_//; s/_active_00[0-9]//'); te="$te $f:$l"; done
# relative scores kept (a threshold far above them), set from the known clips below
"$inv" learn -o "$tmp/b.model" --reject rel:30000 $tr 2> "$tmp/learn.txt" || bad "learn"
sed 's/^invanim learn: /  /' "$tmp/learn.txt"
"$inv" classify "$tmp/b.model" "$D"/dataset-2-active/*.bvh --detail > "$tmp/c.txt" || bad "classify"
truth() { basename "$1" .bvh | sed 's/dataset-2_//; s/_active_00[0-9]//'; }
: > "$tmp/pairs.txt"
while read -r f lab score rest; do echo "$(truth "$f") $lab" >> "$tmp/pairs.txt"; done < "$tmp/c.txt"
n=$(wc -l < "$tmp/pairs.txt")
right=$(awk '$1 == $2' "$tmp/pairs.txt" | wc -l)
echo "  invanim (eigenplane + heading turned + forward speed, elastic match): $right of $n ($(awk -v a=$right -v n=$n 'BEGIN { printf "%.1f", 100 * a / n }')%)"
echo "  confusion (rows true, columns predicted, classes in model order):"
classes=$(sed -n 's/^class //p' "$tmp/b.model")
awk -v cl="$classes" 'BEGIN { n = split(cl, c, "\n"); for (i = 1; i <= n; i++) idx[c[i]] = i }
  { m[idx[$1], idx[$2]]++ }
  END { printf "    %-22s", ""; for (j = 1; j <= n; j++) printf " %2d", j; printf "\n";
        for (i = 1; i <= n; i++) { printf "    %2d %-19s", i, c[i]; for (j = 1; j <= n; j++) printf " %2d", m[i, j] + 0; printf "\n" } }' "$tmp/pairs.txt"
if awk -v a=$right -v n=$n 'BEGIN { exit !(n == 30 && a >= 0.95 * n) }'; then ok; else bad "Bandai normal->active below 95%"; fi
"$inv" learn -o "$tmp/b0.model" --no-motion --reject none $tr 2> /dev/null
"$inv" classify "$tmp/b0.model" "$D"/dataset-2-active/*.bvh > "$tmp/c0.txt"
r0=0
while read -r f lab score; do [ "$(truth "$f")" = "$lab" ] && r0=$((r0 + 1)); done < "$tmp/c0.txt"
echo "  the eigenplane alone (--no-motion): $r0 of $n"
"$b/dtw_baseline" $tr -- $te > "$tmp/dtw.txt"
echo "  baseline: $(tail -n 1 "$tmp/dtw.txt" | sed 's/dtw_baseline: /DTW 1-NN on joint rotations (Euler channels): /')"

echo "== unknown motions (dataset-1's clips; the threshold: the largest relative score of a known active clip)"
T=$(sed -n 's/.* relative=\([0-9.]*\) .*/\1/p' "$tmp/c.txt" | sort -g | tail -n 1)
"$inv" classify "$tmp/b.model" "$D"/dataset-1/*.bvh --detail > "$tmp/u.txt"
others="bow call guide kick punch slash walk-back"
acc_o=0; tot_o=0; acc_a=0; tot_a=0
while read -r f lab score nearest rel rest; do
  r=${rel#relative=}; name=$(basename "$f" .bvh | sed 's/dataset-1_//; s/_normal_00[0-9]//')
  in=$(awk -v r="$r" -v t="$T" 'BEGIN { print (r != "none" && r <= t) ? 1 : 0 }')
  tot_a=$((tot_a + 1)); acc_a=$((acc_a + in))
  case " $others " in *" $name "*) tot_o=$((tot_o + 1)); acc_o=$((acc_o + in)); kind="other action";; *) kind="a variant of a known class";; esac
  printf "  %-12s %-24s relative %-10s %s (%s)\n" "$name" "${nearest#nearest=}" "$r" "$([ $in = 1 ] && echo accepted || echo rejected)" "$kind"
done < "$tmp/u.txt"
echo "  threshold $T (0 of $n known active clips rejected): $acc_o of $tot_o other actions accepted; $acc_a of $tot_a dataset-1 clips in all"

if [ $small -eq 0 ] && command -v valgrind > /dev/null 2>&1; then
  echo "== classifying one 200-frame clip (10-class model; callgrind)"
  clip="$D/dataset-2-active/dataset-2_walk_active_001.bvh"
  "$b/bench_classify" "$tmp/b.model" "$clip" 200 | sed 's/^bench_classify: /  /'
  valgrind --tool=callgrind --collect-atstart=no --toggle-collect=classify_clip --callgrind-out-file="$tmp/cg" \
    "$b/bench_classify" "$tmp/b.model" "$clip" 200 2>&1 | sed -n 's/.*Collected : \([0-9]*\).*/  instructions: \1 (pose vectors, projection, motion channels, resampling, 30 elastic matches)/p'
elif [ $small -eq 0 ]; then
  echo "== callgrind: skipped (no valgrind)"
fi
echo "bench_recognise: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
