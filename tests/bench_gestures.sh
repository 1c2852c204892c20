#!/bin/sh
# tests/bench_gestures.sh BUILD classify|watch - real footage, every number
# held out: ../shared/data/video/gestures (two people, three arm gestures,
# three trials each, 640x480 AVI, read through ffmpeg at 320x240 mono).
#
#   classify  leave one person out: learned from one person's 9 clips,
#             `invanim classify` on the other's 9; right / wrong / rejected
#             per direction and in all.
#   watch     streams: the other person's clips in a random order (seeds 1
#             and 2), each followed by 15-40 frames of its last frame
#             (tests/y4m_stream), through `invanim watch`; an action is
#             right when exactly one alarm with its label falls between its
#             first frame and 15 frames after its last, wrong when its
#             alarms are other or more; alarms outside every action are
#             extra.  Then the street (video/vtest, 795 frames at 320x240)
#             and 60 s of a still scene with sensor noise (sigma 2), with
#             each person's model: alarms (all false).
#
# Rows: `learn --box` (the cells over the motion box; its defaults were
# chosen on renders of Bandai Namco's styles, tests/bench_renders.sh, never
# on these clips), with --reject margin, the region cells as before (`learn`
# defaults), and (classify) `--box` checked by `classify --check`: a second
# model of the same clips on 8 KL axes without the magnitude channels,
# `--reject margin:1` (F = 1 untuned: a clip no nearer its class than the
# class's templates lie to another class's; that descriptor was picked
# looking at these clips, so this row is a training figure), and two rows
# whose check is chosen without the test person (tests/choose_check.sh):
#   --check (person A)  on the training person alone: leave one of their
#                       trials out, the descriptor with the widest gap
#                       between own-class and other-class scores, F midway;
#   --check (renders)   on the body model's renders (Bandai Namco's hand
#                       actions, learned from the normal style, scored on
#                       the other three and on dataset-1's seven other
#                       actions): F keeps 95% of the other styles' renders,
#                       the descriptor accepting fewest other actions.
# Each fold prints the check it used and the data that chose it.  Then
# `learn --box --size-band 3` (the size band, B = 3 chosen on the renders,
# tests/bench_renders.sh), alone and with the renders' check.
# Skips (exit 0) without the clips or without ffmpeg.
b=${1:-build}
mode=${2:-classify}
data=${IA_DATA:-../shared/data}
inv="$b/invanim"
G="$data/video/gestures"
if [ ! -d "$G" ]; then
  echo "bench_gestures: skipped: no $G"
  exit 0
fi
if ! command -v ffmpeg > /dev/null 2>&1; then
  echo "bench_gestures: skipped: ffmpeg not installed (it reads the AVI clips)"
  exit 0
fi
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ia_ges.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
for f in "$G"/PS7A?P?T?.avi; do
  ffmpeg -loglevel error -y -i "$f" -vf scale=320:240 -pix_fmt gray -strict -1 -f yuv4mpegpipe "$tmp/$(basename "$f" .avi).y4m" ||
    { echo "bench_gestures: ffmpeg could not read $f"; exit 1; }
done
label() { case $(basename "$1") in PS7A1*) echo sideways;; PS7A2*) echo wave;; PS7A3*) echo forward;; esac; }
clips() { ls "$tmp"/PS7A?P"$1"T?.y4m; }
learnp() { # learnp P TAG OPTS: a model from person P's clips
  p=$1; tag=$2; shift 2
  # shellcheck disable=SC2046
  "$inv" learn -o "$tmp/$tag.model" "$@" $(for f in $(clips "$p"); do echo "$f:$(label "$f")"; done) 2>/dev/null
}
OPTS_NEW="--box"
OPTS_OLD=""
OPTS_MARGIN="--box --reject margin"
OPTS_CHECK="--box --axes 8 --magnitude 0"
# the size band (learn --size-band), B = 3 the best over the renders of the
# three other styles (tests/bench_renders.sh): chosen without this footage
OPTS_SIZE="--box --size-band 3"
# shellcheck source=tests/choose_check.sh
. "$(dirname "$0")/choose_check.sh"
# the renders' choice, once (needs the Bandai clips; the rows say so if absent)
RCHK=""
if rs_have; then
  render_styles "$tmp/r" && check_scores_renders "$tmp/r" && RCHK=$(choose_check_renders - 2> "$tmp/rchk.log")
fi
# mkcheck P KIND: $tmp/kP.model, person P's clips learned with the check
# KIND chose (person: P's trials alone; renders: the renders); prints the
# fold's check and what chose it.
mkcheck() {
  if [ "$2" = person ]; then
    clips "$1" | while read -r f; do echo "$f $(label "$f") $(basename "$f" .y4m | sed 's/.*T//')"; done > "$tmp/plist"
    mk=$(choose_check "$tmp/plist" mid 2> "$tmp/pchk.log") || return 1
    src="person $1 alone, leave one of 3 trials out"
  else
    [ -n "$RCHK" ] || { echo "   (no renders: ../shared/data/mocap/bandai missing)"; return 1; }
    mk=$RCHK; src="renders: normal -> active+feminine+youthful, 7 other actions"
  fi
  mo=${mk%%|*}; mf=$(echo "$mk" | cut -d'|' -f2)
  # shellcheck disable=SC2086
  learnp "$1" "k$1" --box $mo --reject "margin:$mf" || return 1
  echo "      fold person $1 -> person $((3 - $1)): check learn --box $mo --reject margin:$mf, chosen on $src"
  if [ "$3" = verbose ]; then if [ "$2" = person ]; then cat "$tmp/pchk.log"; elif [ "$1" = 1 ]; then cat "$tmp/rchk.log"; fi; fi
}

if [ "$mode" = classify ]; then
  echo "== real footage, leave one person out: invanim classify (9 clips a direction)"
  printf '   %-26s %-28s %7s %6s %9s\n' "learn" "trained on -> tested on" right wrong rejected
  # the last row: --box names, a check model rejects (the same clips learned
  # with $OPTS_CHECK; the label kept when the clip's score for that class
  # over the class's margin is at most 1)
  for opts in "$OPTS_NEW" "$OPTS_MARGIN" "$OPTS_OLD" "--box, --check" "--box, --check (person A)" "--box, --check (renders)" "$OPTS_SIZE" "$OPTS_SIZE, --check (renders)"; do
    tr=0; tw=0; tj=0
    for p in 1 2; do
      q=$((3 - p))
      chk=""
      if [ "$opts" = "--box, --check" ]; then
        learnp "$p" "c$p" $OPTS_NEW && learnp "$p" "k$p" $OPTS_CHECK --reject margin:1 || { echo "bench_gestures: learn failed"; exit 1; }
        chk="--check $tmp/k$p.model"
      elif [ "${opts#*, --check (}" != "$opts" ]; then
        kind=person; [ "${opts#*, --check (renders)}" != "$opts" ] && kind=renders
        learnp "$p" "c$p" ${opts%%, --check*} || { echo "bench_gestures: learn failed"; exit 1; }
        mkcheck "$p" "$kind" verbose || continue 2
        chk="--check $tmp/k$p.model"
      else
        # shellcheck disable=SC2086
        learnp "$p" "c$p" $opts || { echo "bench_gestures: learn failed"; exit 1; }
      fi
      # shellcheck disable=SC2046,SC2086
      set -- $("$inv" classify "$tmp/c$p.model" $(clips "$q") $chk | while read -r f l s; do
        t=$(label "$f"); if [ "$l" = "$t" ]; then echo r; elif [ "$l" = none ]; then echo j; else echo w; fi; done |
        awk '{ c[$1]++ } END { printf "%d %d %d\n", c["r"], c["w"], c["j"] }')
      printf '   %-26s %-28s %5d/9 %6d %9d\n' "${opts:-(defaults: region cells)}" "person $p -> person $q" "$1" "$2" "$3"
      tr=$((tr + $1)); tw=$((tw + $2)); tj=$((tj + $3))
    done
    printf '   %-26s %-28s %4d/18 %6d %9d\n' "${opts:-(defaults: region cells)}" "both directions" $tr $tw $tj
  done
  echo "   (--check: learn $OPTS_CHECK --reject margin:1, the descriptor picked looking at this footage;"
  echo "    (person A), (renders): the check each fold printed, chosen without the test person)"
  exit 0
fi

Y="$b/y4m_stream"
[ -x "$Y" ] || { echo "bench_gestures: $Y missing (make $Y)"; exit 1; }
ffmpeg -loglevel error -y -i "$data/video/vtest/vtest.avi" -vf scale=320:240 -pix_fmt gray -strict -1 -f yuv4mpegpipe "$tmp/vtest.y4m" ||
  { echo "bench_gestures: ffmpeg could not read vtest.avi"; exit 1; }
"$Y" -o "$tmp/still.y4m" --frames 1800 --noise 2 --seed 3 "$tmp/PS7A1P1T1.y4m" || exit 1
echo "== real footage, streams: invanim watch on the other person's 9 clips in a random order, 15-40 still frames after each"
printf '   %-26s %-22s %-5s %6s %6s %7s %6s %10s %9s\n' "learn" "model -> stream" seed right wrong missed extra latest "vtest+still"
for opts in "$OPTS_NEW" "$OPTS_MARGIN" "$OPTS_OLD" "--box, --check" "--box, --check (person A)" "--box, --check (renders)" "$OPTS_SIZE" "$OPTS_SIZE, --check (renders)"; do
  sr=0; sw=0; sm=0; se=0; fa=0
  for p in 1 2; do
    q=$((3 - p))
    set --
    if [ "$opts" = "--box, --check" ]; then
      learnp "$p" "w$p" $OPTS_NEW && learnp "$p" "k$p" $OPTS_CHECK --reject margin:1 || { echo "bench_gestures: learn failed"; exit 1; }
      set -- --check "$tmp/k$p.model"
    elif [ "${opts#*, --check (}" != "$opts" ]; then
      kind=person; [ "${opts#*, --check (renders)}" != "$opts" ] && kind=renders
      learnp "$p" "w$p" ${opts%%, --check*} || { echo "bench_gestures: learn failed"; exit 1; }
      mkcheck "$p" "$kind" || continue 2
      set -- --check "$tmp/k$p.model"
    else
      # shellcheck disable=SC2086
      learnp "$p" "w$p" $opts || { echo "bench_gestures: learn failed"; exit 1; }
    fi
    chk="$*"
    # shellcheck disable=SC2086
    nv=$("$inv" watch --source "file:$tmp/vtest.y4m" --model "$tmp/w$p.model" $chk --quiet | grep -c '^alarm')
    # shellcheck disable=SC2086
    ns=$("$inv" watch --source "file:$tmp/still.y4m" --model "$tmp/w$p.model" $chk --quiet | grep -c '^alarm')
    fa=$((fa + nv + ns))
    for seed in 1 2; do
      # shellcheck disable=SC2046
      "$Y" -o "$tmp/s.y4m" --seed "$seed" $(for f in $(clips "$q"); do echo "$f:$(label "$f")"; done) > "$tmp/s.truth" || exit 1
      # shellcheck disable=SC2086
      "$inv" watch --source "file:$tmp/s.y4m" --model "$tmp/w$p.model" $chk > "$tmp/s.out" || exit 1
      set -- $(awk 'FNR == NR { if ($1 == "action") { n++; lab[n] = $2; split($3, a, "="); f[n] = a[2]; split($4, c, "="); l[n] = c[2] } next }
        $1 == "alarm" { split($2, a, "="); na++; fr[na] = a[2]; split($4, c, "="); al[na] = c[2] }
        END { late = 0
          for (i = 1; i <= n; i++) { k = 0; ok = 0
            for (j = 1; j <= na; j++) if (fr[j] >= f[i] && fr[j] <= l[i] + 15) { used[j] = 1; k++; if (al[j] == lab[i]) { ok++; if (fr[j] - l[i] > late) late = fr[j] - l[i] } }
            if (k == 1 && ok == 1) r++; else if (k == 0) m++; else w++ }
          for (j = 1; j <= na; j++) if (!used[j]) e++
          printf "%d %d %d %d %d\n", r, w, m, e, late }' "$tmp/s.truth" "$tmp/s.out")
      printf '   %-26s %-22s %-5s %4d/9 %6d %7d %6d %10s %9s\n' "${opts:-(defaults: region cells)}" "person $p -> person $q" "$seed" \
        "$1" "$2" "$3" "$4" "$5" "$( [ "$seed" = 1 ] && echo "$nv+$ns" )"
      sr=$((sr + $1)); sw=$((sw + $2)); sm=$((sm + $3)); se=$((se + $4))
    done
  done
  printf '   %-26s %-22s %-5s %3d/36 %6d %7d %6d %10s %9s\n' "${opts:-(defaults: region cells)}" "both, both seeds" "" $sr $sw $sm $se "" "$fa"
done
echo "   (latest: frames from an action's last frame to its alarm, the most in the stream; vtest+still: alarms, all false;"
echo "    --check: watch --check with a model learned $OPTS_CHECK --reject margin:1, picked looking at this footage;"
echo "    (person A), (renders): the check each fold printed, chosen without the test person)"
# speed of the box mode at 320x240 (the whole frame, its 24 x 18 grid): the
# best of 3 runs over the last stream, file reading included
best=0
learnp 2 w2b --box || exit 1
for k in 1 2 3; do
  fps=$("$inv" watch --source "file:$tmp/s.y4m" --model "$tmp/w2b.model" --quiet | sed -n 's/.* fps=\([0-9.]*\) .*/\1/p')
  best=$(awk -v a="$best" -v b="$fps" 'BEGIN { print (b > a) ? b : a }')
done
echo "   speed, --box at 320x240 (24 x 18 points over the whole frame): $best frames per second on one core (best of 3, file reading included)"
if command -v valgrind > /dev/null 2>&1; then
  nfr=$("$b/y4m_loop" "$tmp/s.y4m" count)
  ir() { valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" "$inv" watch --source "file:$tmp/s.y4m" --model "$tmp/w2b.model" --quiet --frames "$1" > /dev/null 2> "$tmp/cg.err"
         sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$tmp/cg.err"; }
  a=$(ir 20); z=$(ir "$nfr")
  echo "   instructions per frame, --box at 320x240: $(( (z - a) / (nfr - 20) )) (callgrind, frames 20..$nfr of the stream, decisions included)"
fi
