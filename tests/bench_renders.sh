#!/bin/sh
# tests/bench_renders.sh BUILD - the body model's renders through watch,
# across performance styles: Bandai Namco's six hand actions (raise-up and
# wave, left, right and both hands; 3 takes a style) rendered textured
# with sensor noise (sigma 2) by a camera in front of the performer at its
# first frame (invanim fk: the shoulders give the facing; 2 m away at 1.2 m
# height, f 300 px, 320x240).  A flow model learned from the 18 normal-style
# renders; each render of the active, feminine and youthful styles watched
# alone: right when it raises exactly its own action's alarm, rejected when
# none, wrong otherwise.  Negatives: dataset-1's actions with no
# counterpart (bow, call, guide, kick, punch, slash, walk-back) rendered
# the same way: their alarms are false.  With `--negatives`, the normal
# style's walks, turns and runs are learned as FILE:none too.  With
# `--check`, watch checks each match with a second model of the same
# renders on 8 KL axes without the magnitude channels, `--reject margin:1`.
#
# These folds chose the box mode's defaults (grid, axes, gate, threshold,
# hold): the box rows are training figures; the real footage
# (tests/bench_gestures.sh) is what they were held out on.
#
# Then the nested rows: for each tested style S the check is chosen with S
# left out (tests/choose_check.sh, choose_check_renders: learned from the
# normal renders, F the smallest keeping 95% of the two other styles'
# renders, the descriptor accepting fewest of the 7 other actions), each
# fold printing what it chose; with `warped`, the check also learns from
# the normal takes warped by `invanim warp` (--amplitude 1.33, then
# --speed 1.33: factors fixed beforehand, not tuned); `--magnitude 0` (the
# namer's shape alone, no size channel) was picked looking at all three
# styles, so that row is a training figure.  And the namer learned from
# the warped takes too.
# Skips (exit 0) without ../shared/data.
b=${1:-build}
data=${IA_DATA:-../shared/data}
inv="$b/invanim"
D="$data/mocap/bandai"
if [ ! -d "$D/dataset-2" ] || [ ! -d "$D/dataset-2-active" ] || [ ! -d "$D/dataset-2-styles" ]; then
  echo "bench_renders: skipped: no $D (the Bandai Namco clips in four styles)"
  exit 0
fi
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ia_ren.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
files() {
  case $1 in
    normal) ls "$D"/dataset-2/*.bvh;;
    active) ls "$D"/dataset-2-active/*.bvh;;
    *) ls "$D"/dataset-2-styles/*_"$1"_*.bvh;;
  esac
}
label() { basename "$1" | sed 's/dataset-[12]_//; s/_[a-z]*_00[0-9]\..*$//'; }
# the camera: in front of the performer's first frame, facing its chest
cam() {
  "$inv" fk "$1" | awk '$1 != 0 { exit } $2 == "Hips" { hx = $3; hz = $5 } $2 == "Shoulder_L" { lx = $3; lz = $5 } $2 == "Shoulder_R" { rx = $3; rz = $5 }
    END { fx = -(lz - rz); fz = lx - rx; l = sqrt(fx * fx + fz * fz); fx /= l; fz /= l
          printf "300,160,120,320,240:%.1f,120,%.1f:%.1f,120,%.1f", hx + 200 * fx, hz + 200 * fz, hx, hz }'
}
render() { "$inv" render "$1" --camera "$(cam "$1")" --textured --noise 2 -o "$2" || { echo "bench_renders: render $1 failed"; exit 1; }; }
mkdir -p "$tmp/v" "$tmp/n" "$tmp/w"
for s in normal active feminine youthful; do
  for f in $(files "$s" | grep -E 'raise-up|wave'); do render "$f" "$tmp/v/$(basename "$f" .bvh).y4m"; done
done
for u in bow call guide kick punch slash walk-back; do f="$D/dataset-1/dataset-1_${u}_normal_001.bvh"; render "$f" "$tmp/n/$(basename "$f" .bvh).y4m"; done
for f in $(files normal | grep -E '_walk|_run'); do render "$f" "$tmp/w/$(basename "$f" .bvh).y4m"; done
echo "== renders of the styles through invanim watch (trained on the 18 normal-style renders of the hand actions)"
printf '   %-32s %-22s %7s %6s %9s %12s\n' "learn" "tested on" right wrong rejected "negatives"
CHECK="--box --axes 8 --magnitude 0 --reject margin:1"
# watch_style S: style S's renders watched alone with $tmp/m.model and $chk:
# `right wrong rejected` (right: exactly its own action's alarm)
watch_style() {
  ws_r=0; ws_w=0; ws_j=0
  for f in "$tmp"/v/*_"$1"_*.y4m; do
    t=$(label "$f")
    # shellcheck disable=SC2086
    al=$("$inv" watch --source "file:$f" --model "$tmp/m.model" $chk --quiet | sed -n 's/^alarm .* action=\([^ ]*\) .*/\1/p' | tr '\n' ' ')
    if [ "$al" = "$t " ]; then ws_r=$((ws_r + 1)); elif [ -z "$al" ]; then ws_j=$((ws_j + 1)); else ws_w=$((ws_w + 1)); fi
  done
  echo "$ws_r $ws_w $ws_j"
}
# IA_RENDERS_PART=size: the size band's tables alone
if [ "${IA_RENDERS_PART:-all}" != size ]; then
for opts in "--box" "--box --reject margin" "--box --negatives" "" "--box --check"; do
  neg=""; chk=""
  case $opts in *--negatives*) neg=$(for f in "$tmp"/w/*.y4m; do echo "$f:none"; done); opts=--box;; esac
  case $opts in *--check*)
    opts=--box; chk="--check $tmp/k.model"
    # shellcheck disable=SC2046,SC2086
    "$inv" learn -o "$tmp/k.model" $CHECK $(for f in "$tmp"/v/*_normal_*.y4m; do echo "$f:$(label "$f")"; done) 2>/dev/null ||
      { echo "bench_renders: learn failed"; exit 1; };;
  esac
  # shellcheck disable=SC2046,SC2086
  "$inv" learn -o "$tmp/m.model" $opts $(for f in "$tmp"/v/*_normal_*.y4m; do echo "$f:$(label "$f")"; done) $neg 2>/dev/null ||
    { echo "bench_renders: learn failed"; exit 1; }
  na=0
  # shellcheck disable=SC2086
  for f in "$tmp"/n/*.y4m; do na=$((na + $("$inv" watch --source "file:$f" --model "$tmp/m.model" $chk --quiet | grep -c '^alarm'))); done
  tr=0; tw=0; tj=0
  name="${opts:-(defaults: region cells)}${neg:+, walks as none}${chk:+, watch --check}"
  for s in active feminine youthful; do
    # shellcheck disable=SC2046
    set -- $(watch_style "$s"); r=$1; w=$2; j=$3
    printf '   %-32s %-22s %5d/18 %6d %9d %12s\n' "$name" "normal -> $s" $r $w $j "$( [ $s = active ] && echo "$na alarms/7" )"
    tr=$((tr + r)); tw=$((tw + w)); tj=$((tj + j))
  done
  printf '   %-32s %-22s %5d/54 %6d %9d\n' "$name" "all three" $tr $tw $tj
done
echo "   (watch --check: a model of the same renders learned $CHECK)"

# shellcheck source=tests/choose_check.sh
. "$(dirname "$0")/choose_check.sh"
mkdir -p "$tmp/x"
for f in $(rs_files normal | grep -E 'raise-up|wave'); do
  o="$tmp/x/$(basename "$f" .bvh)"
  "$inv" warp "$f" -o "${o}_a.bvh" --amplitude 1.33 && rs_render "${o}_a.bvh" "${o}_a.y4m" &&
    "$inv" warp "$f" -o "${o}_s.bvh" --speed 1.33 && rs_render "${o}_s.bvh" "${o}_s.y4m" ||
    { echo "bench_renders: warping $f failed"; exit 1; }
done
WARPED=$(for f in "$tmp"/x/*.y4m; do echo "$f:$(basename "$f" | sed 's/dataset-2_//; s/_normal_.*$//')"; done)
NORMAL=$(for f in "$tmp"/v/*_normal_*.y4m; do echo "$f:$(label "$f")"; done)
echo "== renders, nested: each style's check chosen without it (F keeps 95% of the other two styles' renders)"
printf '   %-44s %-22s %7s %6s %9s %12s\n' "learn, check" "tested on" right wrong rejected "negatives"
for row in plain warped warped-mag0 namer-warped; do
  CS_EXTRA=""; case $row in warped*) CS_EXTRA=$WARPED;; esac
  case $row in plain|warped) check_scores_renders "$tmp" || { echo "bench_renders: scoring the check failed"; exit 1; };; esac
  case $row in
    plain) name="--box, check nested";;
    warped) name="--box, check nested, warped";;
    warped-mag0) name="--box --magnitude 0, check nested, warped";;
    namer-warped) name="--box learned with warped, no check";;
  esac
  mopt=""; [ "$row" = warped-mag0 ] && mopt="--magnitude 0"
  mx=""; [ "$row" = namer-warped ] && mx=$WARPED
  # shellcheck disable=SC2086
  "$inv" learn -o "$tmp/m.model" --box $mopt $NORMAL $mx 2>/dev/null || { echo "bench_renders: learn failed"; exit 1; }
  tr=0; tw=0; tj=0; tn=0
  for s in active feminine youthful; do
    chk=""
    if [ "$row" != namer-warped ]; then
      ck=$(choose_check_renders "$s" 2> /dev/null); co=${ck%%|*}; cf=$(echo "$ck" | cut -d'|' -f2)
      # shellcheck disable=SC2086
      "$inv" learn -o "$tmp/k.model" --box $co --reject "margin:$cf" $NORMAL $CS_EXTRA 2>/dev/null || { echo "bench_renders: learn failed"; exit 1; }
      chk="--check $tmp/k.model"
      echo "      fold normal -> $s: check learn --box $co --reject margin:$cf${CS_EXTRA:+ (with the warped takes)}, chosen on the other two styles' renders and the 7 other actions"
    fi
    na=0
    # the negatives with this fold's check (without one, once: the active line)
    # shellcheck disable=SC2086
    if [ -n "$chk" ] || [ "$s" = active ]; then
      for f in "$tmp"/n/*.y4m; do na=$((na + $("$inv" watch --source "file:$f" --model "$tmp/m.model" $chk --quiet | grep -c '^alarm'))); done
    fi
    # shellcheck disable=SC2046
    set -- $(watch_style "$s"); r=$1; w=$2; j=$3
    printf '   %-44s %-22s %5d/18 %6d %9d %12s\n' "$name" "normal -> $s" $r $w $j "$( [ -n "$chk" ] || [ "$s" = active ] && echo "$na alarms/7" )"
    tr=$((tr + r)); tw=$((tw + w)); tj=$((tj + j)); tn=$((tn + na))
  done
  printf '   %-44s %-22s %5d/54 %6d %9d %12s\n' "$name" "all three" $tr $tw $tj "$tn alarms/$( [ -n "$chk" ] && echo 21 || echo 7 )"
done
echo "   (negatives: alarms on dataset-1's 7 other actions, watched with each fold's check; they took part in choosing it)"
fi

# The size band (learn --size-band B, core section 25): the namer scores
# the shape alone and takes a class only when the clip's size (its
# magnitude channels' RMS) lies within that class's training sizes widened
# B times each way.  Each B of the grid (IA_BANDS, fixed beforehand) is
# measured on every style; then, nested, each tested style gets the B that
# does best on the other two styles (most right, then fewest wrong, then
# the smallest B), so the tested style never informs its own B.  Without a
# check, and with the check chosen on the real footage ($CHECK).
BANDS=${IA_BANDS:-"1.5 2 3"}
NORMAL=$(for f in "$tmp"/v/*_normal_*.y4m; do echo "$f:$(label "$f")"; done)
mkdir -p "$tmp/sb"
"$inv" learn -o "$tmp/k.model" $CHECK $NORMAL 2>/dev/null || { echo "bench_renders: learn failed"; exit 1; }
echo "== renders, size band: learn --box --size-band B (the shape scored, the size judged as a ratio)"
printf '   %-44s %-22s %7s %6s %9s %12s\n' "learn, check" "tested on" right wrong rejected "negatives"
for ck in none footage; do
  chk=""; [ $ck = footage ] && chk="--check $tmp/k.model"
  for B in $BANDS; do
    # shellcheck disable=SC2086
    "$inv" learn -o "$tmp/m.model" --box --size-band "$B" $NORMAL 2>/dev/null || { echo "bench_renders: learn failed"; exit 1; }
    na=0
    # shellcheck disable=SC2086
    for f in "$tmp"/n/*.y4m; do na=$((na + $("$inv" watch --source "file:$f" --model "$tmp/m.model" $chk --quiet | grep -c '^alarm'))); done
    echo "$na" > "$tmp/sb/$ck.$B.neg"
    for s in active feminine youthful; do watch_style "$s" > "$tmp/sb/$ck.$B.$s"; done
    name="--box --size-band $B${chk:+, check (footage)}"
    tr=0; tw=0; tj=0
    for s in active feminine youthful; do
      # shellcheck disable=SC2046
      set -- $(cat "$tmp/sb/$ck.$B.$s")
      printf '   %-44s %-22s %5d/18 %6d %9d %12s\n' "$name" "normal -> $s" "$1" "$2" "$3" "$( [ $s = active ] && echo "$na alarms/7" )"
      tr=$((tr + $1)); tw=$((tw + $2)); tj=$((tj + $3))
    done
    printf '   %-44s %-22s %5d/54 %6d %9d\n' "$name" "all three" $tr $tw $tj
  done
  tr=0; tw=0; tj=0; tn=0
  for s in active feminine youthful; do
    best=""; br=-1; bw=0
    for B in $BANDS; do
      r=0; w=0
      for o in active feminine youthful; do
        [ "$o" = "$s" ] && continue
        # shellcheck disable=SC2046
        set -- $(cat "$tmp/sb/$ck.$B.$o"); r=$((r + $1)); w=$((w + $2))
      done
      if [ $r -gt $br ] || { [ $r -eq $br ] && [ $w -lt $bw ]; }; then best=$B; br=$r; bw=$w; fi
    done
    # shellcheck disable=SC2046
    set -- $(cat "$tmp/sb/$ck.$best.$s"); na=$(cat "$tmp/sb/$ck.$best.neg")
    printf '   %-44s %-22s %5d/18 %6d %9d %12s\n' "--box --size-band nested${chk:+, check (footage)}" "normal -> $s" "$1" "$2" "$3" "$na alarms/7"
    echo "      fold normal -> $s: B = $best, chosen on the other two styles' renders ($br right, $bw wrong of 36)"
    tr=$((tr + $1)); tw=$((tw + $2)); tj=$((tj + $3)); tn=$((tn + na))
  done
  printf '   %-44s %-22s %5d/54 %6d %9d %12s\n' "--box --size-band nested${chk:+, check (footage)}" "all three" $tr $tw $tj "$tn alarms/21"
done
echo "   (negatives: alarms on dataset-1's 7 other actions; nested, each fold's B's, summed over the folds)"
