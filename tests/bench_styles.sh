#!/bin/sh
# tests/bench_styles.sh BUILD [--small|--synthetic] - pose clips across performance
# styles, every number held out: Bandai Namco dataset-2 in four styles
# (normal, active, feminine, youthful; 10 classes x 3 takes each).
#
# Folds: trained on normal, tested on each other style (3 folds); trained
# on three styles, tested on the fourth (4 folds).  Per fold: right, wrong
# and rejected of the 30 test clips, and how many of dataset-1's 7 actions
# with no counterpart (bow, call, guide, kick, punch, slash, walk-back) are
# accepted, at a rejection threshold set from the training data alone:
# `learn --reject auto:F`, each class's spread the mean of the classes'
# leave-one-out distances, F chosen by the folds inside the training
# styles (nested leave-one-style-out: trained on normal, F comes from the
# other normal-trained folds that do not test this fold's style; trained
# on three, F comes from the three folds of two of them against the third).
# The rule for F: the smallest value accepting all but 5% of the known clips
# of every inner fold.  The test style never informs its F.
#
# Rows for the defaults (joint positions, time weight 0.5, pooled spreads),
# for `--reject margin` (each class's score over its margin, its templates'
# mean distance to the nearest template of another class; F nested by the
# same rule) and for the encoding as it was (joint rotations, pure arc length, the
# per-class spreads, F = 3 times the worst leave-one-out, `--reject loo`).
# The encoding and the time weight were themselves chosen by looking at
# these folds (see tests/RESULTS.md): the table says so.
#
# A table where the eigenplane names each clip and a six-axis model
# checks it (classify --check), asserting at most 1 of 7 unknown actions
# accepted on every fold.
#
# --synthetic: that table alone (the threshold with a synthesised style).
#
# --small (make test): the normal -> active fold only, asserting 95% (the
# defaults) and at most 1 of 7 unknown actions (the check), and both with
# the synthesised style's F at A = 2 (what the full table's nested choice
# gives on every fold; calibrating takes minutes).
# Skips (exit 0) without ../shared/data.
b=${1:-build}
small=0
only=""
[ "$2" = "--small" ] && small=1
[ "$2" = "--synthetic" ] && only=syn
data=${IA_DATA:-../shared/data}
inv="$b/invanim"
D="$data/mocap/bandai"
pass=0
fail=0
if [ ! -d "$D/dataset-2" ] || [ ! -d "$D/dataset-2-active" ] || [ ! -d "$D/dataset-2-styles" ]; then
  echo "bench_styles: skipped: no $D (the Bandai Namco clips in four styles)"
  echo "bench_styles: 0 passed, 0 failed, 1 skipped"
  exit 0
fi
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ia_sty.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
STYLES="normal active feminine youthful"
UNK="bow call guide kick punch slash walk-back"
files() {
  case $1 in
    normal) ls "$D"/dataset-2/*.bvh;;
    active) ls "$D"/dataset-2-active/*.bvh;;
    *) ls "$D"/dataset-2-styles/*_"$1"_*.bvh;;
  esac
}
label() { basename "$1" .bvh | sed 's/dataset-2_//; s/_[a-z]*_00[0-9]$//'; }
args() { for s in "$@"; do for f in $(files "$s"); do printf '%s:%s\n' "$f" "$(label "$f")"; done; done; }
unknowns() { for u in $UNK; do echo "$D/dataset-1/dataset-1_${u}_normal_001.bvh"; done; }

# scores TAG "LEARN OPTS" TEST_STYLE TRAIN_STYLES...: relative scores of the
# test style's clips (file truth nearest relative) and of the unknowns
scores() {
  s_tag=$1; s_opts=$2; s_te=$3; shift 3
  # shellcheck disable=SC2046,SC2086
  "$inv" learn -o "$tmp/$s_tag.model" $s_opts --reject "$mode:30000" $(args "$@") 2>/dev/null || { echo "bench_styles: learn $s_tag failed" >&2; return 1; }
  # shellcheck disable=SC2046
  "$inv" classify "$tmp/$s_tag.model" $(files "$s_te") --detail |
    while read -r f l s n r rest; do echo "K $(label "$f") ${n#nearest=} ${r#relative=}"; done > "$tmp/$s_tag.k"
}
# needF TAG: the smallest F accepting all but 5% of the known clips named
# right (the ones named wrong are errors whatever F is)
needF() {
  awk '$2 == $3 { v[++m] = $4 } END {
         if (!m) { print "inf"; exit }
         need = m - int(m * 0.05)
         for (i = 1; i <= m; i++) for (j = i + 1; j <= m; j++) if (v[j] + 0 < v[i] + 0) { t = v[i]; v[i] = v[j]; v[j] = t }
         printf "%.4f\n", v[need] * 1.0001 }' "$tmp/$1.k"
}
maxF() { awk 'BEGIN { m = 0 } { if ($1 == "inf") m = "inf"; else if (m != "inf" && $1 > m) m = $1 } END { print m }'; }

# the folds: trained on normal -> each other style, on three -> the fourth
fold_list() {
  if [ $small -eq 1 ]; then echo "normal:active"; return; fi
  for s in active feminine youthful; do printf ' normal:%s' "$s"; done
  for s in $STYLES; do tr=""; for t in $STYLES; do [ "$t" != "$s" ] && tr="$tr,$t"; done; printf ' %s:%s' "${tr#,}" "$s"; done
  echo
}
# inner_folds TEST TRAIN...: the folds inside the training styles
inner_folds() {
  i_te=$1; shift
  if [ $# -eq 1 ]; then
    for s in active feminine youthful; do [ "$s" != "$i_te" ] && printf ' %s:%s' "$1" "$s"; done
  else
    for s in "$@"; do in2=""; for t in "$@"; do [ "$t" != "$s" ] && in2="$in2,$t"; done; printf ' %s:%s' "${in2#,}" "$s"; done
  fi
  echo
}
run_table() {
  name=$1; opts=$2; fixed=$3  # fixed: a --reject value used as it is instead of the nested F
  mode=${4:-auto}             # the nested F's rule: auto (pooled spreads) or margin
  echo "== $name (learn $opts${fixed:+ --reject $fixed})"
  printf '   %-36s %-14s %-40s %5s %5s %5s %9s\n' "trained on -> tested on" "--reject" "F tuned on (inner folds)" right wrong rej "unk acc"
  folds=$(fold_list)
  sr=0; sw=0; sj=0; su=0; sn=0; nf=0
  for fold in $folds; do
    tr=$(echo "${fold%%:*}" | tr ',' ' '); te=${fold#*:}
    inner=$(inner_folds "$te" $tr) # never the test style
    if [ -n "$fixed" ]; then
      F=$fixed; inner=""
    else
      for f in $inner; do
        itr=$(echo "${f%%:*}" | tr ',' ' '); ite=${f#*:}
        itag=$(echo "$name-$f" | tr ',:' '__' | tr -d ' ')
        [ -e "$tmp/$itag.k" ] || scores "$itag" "$opts" "$ite" $itr || return 1
        needF "$itag"
      done > "$tmp/needs"
      F=$(maxF < "$tmp/needs")
      [ "$F" = inf ] && F=30000
      F="$mode:$F"
    fi
    # the fold itself, learned with that threshold
    otag=$(echo "$name-$fold-o" | tr ',:' '__' | tr -d ' ')
    # shellcheck disable=SC2046,SC2086
    "$inv" learn -o "$tmp/$otag.model" $opts --reject "$F" $(args $tr) 2>/dev/null || { echo "bench_styles: learn failed" >&2; return 1; }
    "$inv" classify "$tmp/$otag.model" $(files "$te") --detail |
      while read -r f l s n r rest; do echo "K $(label "$f") $l"; done > "$tmp/$otag.k"
    # shellcheck disable=SC2046
    ua=$("$inv" classify "$tmp/$otag.model" $(unknowns) | awk '$2 != "none"' | wc -l | tr -d ' ')
    set -- $(awk '{ n++; if ($2 == $3) r++; else if ($3 == "none") j++; else w++ } END { printf "%d %d %d %d\n", r, w, j, n }' "$tmp/$otag.k")
    if [ -n "$inner" ]; then tuned=$(echo $inner | tr ' ' '\n' | sed 's/:/->/' | tr ',\n' '+ '); else tuned="(fixed)"; fi
    printf '   %-36s %-14s %-40s %2d/%-2d %5d %5d %6d/7\n' "$(echo $tr | tr ' ' '+') -> $te" "$F" "$tuned" "$1" "$4" "$2" "$3" "$ua"
    sr=$((sr + $1)); sw=$((sw + $2)); sj=$((sj + $3)); su=$((su + ua)); sn=$((sn + $4)); nf=$((nf + 1))
    if [ "$name" = defaults ]; then
      if awk -v r="$1" -v n="$4" 'BEGIN { exit !(r >= 0.95 * n) }'; then pass=$((pass + 1)); else
        fail=$((fail + 1)); echo "bench_styles: FAIL: $tr -> $te below 95%" >&2; fi
    fi
  done
  awk -v r=$sr -v w=$sw -v j=$sj -v u=$su -v n=$sn -v k=$nf 'BEGIN {
    printf "   %-36s %-14s %-40s %5.1f%% %4.1f%% %4.1f%% %5.2f/7 (means over %d folds)\n", "mean", "", "", 100*r/n, 100*w/n, 100*j/n, u/k, k }'
}

# The eigenplane names, six axes check (classify --check): model A learned
# with the defaults and no rejection names each clip; model B (the same
# clips, --axes 6, `--reject margin:F`) rejects it when its score for that
# class over the class's margin passes F.  F nested by the same rule, on
# B's scores of the inner folds.
cscores() {
  c_tag=$1; c_te=$2; shift 2
  # shellcheck disable=SC2046
  "$inv" learn -o "$tmp/$c_tag.a" --reject none $(args "$@") 2>/dev/null &&
  # shellcheck disable=SC2046
  "$inv" learn -o "$tmp/$c_tag.b" $CHECK --reject margin:30000 $(args "$@") 2>/dev/null || { echo "bench_styles: learn $c_tag failed" >&2; return 1; }
  # shellcheck disable=SC2046
  "$inv" classify "$tmp/$c_tag.a" $(files "$c_te") --detail --check "$tmp/$c_tag.b" |
    while read -r f l s n r sec fr ch rest; do echo "K $(label "$f") ${n#nearest=} ${ch#check=}"; done > "$tmp/$c_tag.k"
}
CHECK="--axes 6"
# check_needs FOLD...: the F each inner fold needs (its check scores computed once)
check_needs() {
  for f in "$@"; do
    itr=$(echo "${f%%:*}" | tr ',' ' '); ite=${f#*:}
    itag=$(echo "chk-$f" | tr ',:' '__' | tr -d ' ')
    [ -e "$tmp/$itag.k" ] || cscores "$itag" "$ite" $itr || return 1
    needF "$itag"
  done
}
run_check_table() {
  cfixed=$1   # a margin F used as it is (1: a clip no nearer its class than the class lies to another; untuned)
  name="eigenplane names, six axes check"
  echo "== $name (learn --reject none; classify --check B, B: learn $CHECK --reject margin:${cfixed:-F})"
  printf '   %-36s %-14s %-40s %5s %5s %5s %9s\n' "trained on -> tested on" "B --reject" "F tuned on (inner folds)" right wrong rej "unk acc"
  folds=$(fold_list)
  sr=0; sw=0; sj=0; su=0; sn=0; nf=0; cpass=0
  for fold in $folds; do
    tr=$(echo "${fold%%:*}" | tr ',' ' '); te=${fold#*:}
    inner=$(inner_folds "$te" $tr)
    check_needs $inner > "$tmp/needs" || return 1
    F=$(maxF < "$tmp/needs")
    [ "$F" = inf ] && F=30000
    [ -n "$cfixed" ] && F=$cfixed
    otag=$(echo "chk-$fold-o-$cfixed" | tr ',:' '__' | tr -d ' ')
    # shellcheck disable=SC2046
    "$inv" learn -o "$tmp/$otag.a" --reject none $(args $tr) 2>/dev/null &&
    # shellcheck disable=SC2046,SC2086
    "$inv" learn -o "$tmp/$otag.b" $CHECK --reject "margin:$F" $(args $tr) 2>/dev/null || { echo "bench_styles: learn failed" >&2; return 1; }
    # shellcheck disable=SC2046
    "$inv" classify "$tmp/$otag.a" $(files "$te") --check "$tmp/$otag.b" |
      while read -r f l s; do echo "K $(label "$f") $l"; done > "$tmp/$otag.k"
    # shellcheck disable=SC2046
    ua=$("$inv" classify "$tmp/$otag.a" $(unknowns) --check "$tmp/$otag.b" | awk '$2 != "none"' | wc -l | tr -d ' ')
    set -- $(awk '{ n++; if ($2 == $3) r++; else if ($3 == "none") j++; else w++ } END { printf "%d %d %d %d\n", r, w, j, n }' "$tmp/$otag.k")
    tuned=$(echo $inner | tr ' ' '\n' | sed 's/:/->/' | tr ',\n' '+ ')
    [ -n "$cfixed" ] && tuned="(fixed: untuned)"
    printf '   %-36s %-14s %-40s %2d/%-2d %5d %5d %6d/7\n' "$(echo $tr | tr ' ' '+') -> $te" "margin:$F" "$tuned" "$1" "$4" "$2" "$3" "$ua"
    sr=$((sr + $1)); sw=$((sw + $2)); sj=$((sj + $3)); su=$((su + ua)); sn=$((sn + $4)); nf=$((nf + 1))
    # what this table asserts: at most 1 of 7 unknown actions accepted on every fold
    if [ "$ua" -le 1 ]; then cpass=$((cpass + 1)); pass=$((pass + 1)); else
      fail=$((fail + 1)); echo "bench_styles: FAIL: checked $tr -> $te accepts $ua of 7 unknown actions" >&2; fi
  done
  awk -v r=$sr -v w=$sw -v j=$sj -v u=$su -v n=$sn -v k=$nf 'BEGIN {
    printf "   %-36s %-14s %-40s %5.1f%% %4.1f%% %4.1f%% %5.2f/7 (means over %d folds)\n", "mean", "", "", 100*r/n, 100*w/n, 100*j/n, u/k, k }'
}

# A synthesised vigorous style for the check's threshold (the body model
# makes motion no camera saw).  The inner folds hold styles gentler than
# some unseen ones; so F is also asked to accept a style the training data
# never show: every training take warped by `invanim warp --amplitude A`
# (each joint's swing about its mean rotation over the clip, A times as
# far), checked by models learned without that take (leave one take out).
# A is chosen on real styles, never the test one: over the three styles
# other than the test style, each two against the third, the smallest A
# of AGRID whose synthetic style (warped takes of the two) needs at least
# the F the third real style needs.  The fold's F: the larger of the inner
# folds' F and what its own training styles' synthetic style needs.
AGRID=${IA_AGRID:-"1.5 2 2.5 3"}  # IA_AGRID: another grid, to see how the choice moves
ASMALL=2  # --small: the A the full table chooses for every fold (calibrate is minutes)
# sscores TAG A STYLES...: check scores of the warped held-out takes
sscores() {
  ss_tag=$1; ss_a=$2; shift 2
  : > "$tmp/$ss_tag.k"
  mkdir -p "$tmp/warp$ss_a"
  for ss_k in 001 002 003; do
    ss_tr=""; ss_te=""
    for ss_f in $(for ss_s in "$@"; do files "$ss_s"; done); do
      case $ss_f in
        *_$ss_k.bvh)
          ss_o="$tmp/warp$ss_a/$(basename "$ss_f")"
          [ -e "$ss_o" ] || "$inv" warp "$ss_f" --amplitude "$ss_a" -o "$ss_o" || { echo "bench_styles: warp $ss_f failed" >&2; return 1; }
          ss_te="$ss_te $ss_o";;
        *) ss_tr="$ss_tr $ss_f:$(label "$ss_f")";;
      esac
    done
    # shellcheck disable=SC2086
    "$inv" learn -o "$tmp/$ss_tag.a" --reject none $ss_tr 2>/dev/null &&
    # shellcheck disable=SC2086
    "$inv" learn -o "$tmp/$ss_tag.b" $CHECK --reject margin:30000 $ss_tr 2>/dev/null || { echo "bench_styles: learn $ss_tag failed" >&2; return 1; }
    # shellcheck disable=SC2086
    "$inv" classify "$tmp/$ss_tag.a" $ss_te --detail --check "$tmp/$ss_tag.b" |
      while read -r f l s n r sec fr ch rest; do echo "K $(label "$f") ${n#nearest=} ${ch#check=}"; done >> "$tmp/$ss_tag.k"
  done
}
# calibrate TEST: A for folds testing TEST (chosen without it)
calibrate() {
  ca_te=$1; ca_rest=""
  for ca_s in $STYLES; do [ "$ca_s" != "$ca_te" ] && ca_rest="$ca_rest $ca_s"; done
  for ca_a in $AGRID; do
    ca_ok=1
    for ca_s in $ca_rest; do
      ca_tr=""; for ca_t in $ca_rest; do [ "$ca_t" != "$ca_s" ] && ca_tr="$ca_tr $ca_t"; done
      ca_rtag="chk-$(echo $ca_tr | tr ' ' '_')_$ca_s"
      [ -e "$tmp/$ca_rtag.k" ] || cscores "$ca_rtag" "$ca_s" $ca_tr || return 1
      ca_stag=$(echo "syn-$ca_a-$ca_tr" | tr ' .' '__')
      [ -e "$tmp/$ca_stag.k" ] || sscores "$ca_stag" "$ca_a" $ca_tr || return 1
      awk -v r="$(needF "$ca_rtag")" -v y="$(needF "$ca_stag")" 'BEGIN { exit !(y + 0 >= r + 0) }' || ca_ok=0
    done
    [ $ca_ok -eq 1 ] && { echo "$ca_a"; return 0; }
  done
  echo "$ca_a"
}
run_syn_table() {
  name="eigenplane names, six axes check, F also from a synthesised vigorous style"
  echo "== $name (learn --reject none; classify --check B, B: learn $CHECK --reject margin:F)"
  printf '   %-36s %-5s %-14s %-40s %5s %5s %5s %9s\n' "trained on -> tested on" "A" "B --reject" "F tuned on" right wrong rej "unk acc"
  folds=$(fold_list)
  sr=0; sw=0; sj=0; su=0; sn=0; nf=0
  for fold in $folds; do
    tr=$(echo "${fold%%:*}" | tr ',' ' '); te=${fold#*:}
    if [ $small -eq 1 ]; then A=$ASMALL; else A=$(calibrate "$te") || return 1; fi
    inner=$(inner_folds "$te" $tr)
    check_needs $inner > "$tmp/needs" || return 1
    stag=$(echo "syn-$A-$tr" | tr ' .' '__')
    [ -e "$tmp/$stag.k" ] || sscores "$stag" "$A" $tr || return 1
    needF "$stag" >> "$tmp/needs"
    F=$(maxF < "$tmp/needs")
    [ "$F" = inf ] && F=30000
    otag=$(echo "chk-$fold-o-" | tr ',:' '__' | tr -d ' ')
    # shellcheck disable=SC2046
    [ -e "$tmp/$otag.a" ] || "$inv" learn -o "$tmp/$otag.a" --reject none $(args $tr) 2>/dev/null || { echo "bench_styles: learn failed" >&2; return 1; }
    # shellcheck disable=SC2046,SC2086
    "$inv" learn -o "$tmp/$otag.bs" $CHECK --reject "margin:$F" $(args $tr) 2>/dev/null || { echo "bench_styles: learn failed" >&2; return 1; }
    # shellcheck disable=SC2046
    "$inv" classify "$tmp/$otag.a" $(files "$te") --check "$tmp/$otag.bs" |
      while read -r f l s; do echo "K $(label "$f") $l"; done > "$tmp/$otag.ks"
    # shellcheck disable=SC2046
    ua=$("$inv" classify "$tmp/$otag.a" $(unknowns) --check "$tmp/$otag.bs" | awk '$2 != "none"' | wc -l | tr -d ' ')
    set -- $(awk '{ n++; if ($2 == $3) r++; else if ($3 == "none") j++; else w++ } END { printf "%d %d %d %d\n", r, w, j, n }' "$tmp/$otag.ks")
    tuned="$(echo $inner | tr ' ' '\n' | sed 's/:/->/' | tr ',\n' '+ ')+ warped $(echo $tr | tr ' ' '+')"
    printf '   %-36s %-5s %-14s %-40s %2d/%-2d %5d %5d %6d/7\n' "$(echo $tr | tr ' ' '+') -> $te" "$A" "margin:$F" "$tuned" "$1" "$4" "$2" "$3" "$ua"
    sr=$((sr + $1)); sw=$((sw + $2)); sj=$((sj + $3)); su=$((su + ua)); sn=$((sn + $4)); nf=$((nf + 1))
    # what this table asserts: 95% right and at most 1 of 7 unknown actions on every fold
    if [ "$ua" -le 1 ] && awk -v r="$1" -v n="$4" 'BEGIN { exit !(r >= 0.95 * n) }'; then pass=$((pass + 1)); else
      fail=$((fail + 1)); echo "bench_styles: FAIL: synthesised-style F: $tr -> $te: $1/$4 right, $ua of 7 unknown actions" >&2; fi
  done
  awk -v r=$sr -v w=$sw -v j=$sj -v u=$su -v n=$sn -v k=$nf 'BEGIN {
    printf "   %-36s %-5s %-14s %-40s %5.1f%% %4.1f%% %4.1f%% %5.2f/7 (means over %d folds)\n", "mean", "", "", "", 100*r/n, 100*w/n, 100*j/n, u/k, k }'
}

if [ "$only" = syn ]; then
  run_syn_table || exit 1
  echo "bench_styles: $pass passed, $fail failed"
  exit 0
fi
run_table defaults "" || exit 1
run_check_table || exit 1
[ $small -eq 0 ] && { run_check_table 1 || exit 1; }
[ $small -eq 0 ] && { run_table "class margins" "" "" margin || exit 1; }
[ $small -eq 0 ] && { run_table "as before" "--encoding rotations --time-weight 0" loo || exit 1; }
run_syn_table || exit 1
echo "bench_styles: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
