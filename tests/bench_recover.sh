#!/bin/sh
# make bench-recover: hidden limbs recovered from a motion database (the
# paper's chapter 5.1) on the Bandai Namco clips.
#
#   sh tests/bench_recover.sh [BUILD] [--tune] [--small]
#
# Held out, leave one style out: each take of each action in each of the
# four styles (normal: dataset-2, active: dataset-2-active, feminine and
# youthful: dataset-2-styles) has its legs hidden (UpperLeg_L,UpperLeg_R
# and everything below) for the whole clip, and is recovered by `invanim
# recover` from a database of the same action's takes in the three other
# styles (never the clip itself, nor its style); the same with the arms
# hidden (UpperArm_L,UpperArm_R) on the walks and runs.  Methods: eigen,
# match (windowed, smoothed), the per-frame nearest pose without smoothing
# (match --window 0 --smooth 0), the database's mean pose, and eigen and
# match with --ground (feet on the ground); each scored by eval_recover
# (the hidden joints' mean error relative to the root, % of body height,
# and the jitter against the truth's).  Ends with the issue's targets as
# PASS/FAIL lines (error at most half the mean pose's; jitter within 1.5x
# the truth's).
#
# --tune: the grid the defaults were chosen on, on other clips: dataset-1's
# walk and run (another session, one take each), legs hidden, database
# every dataset-2 take of that action in all four styles; for --ground
# also dataset-1's bye and byebye (standing waves) against every dataset-2
# take of wave-right-hand and wave-both-hands.
# --tune-augment: the augmentation's grid only (below), on other clips
# than the held-out ones: dataset-1's walk and run, legs and arms
# hidden, database the action's dataset-2 takes of the three styles other
# than the clip's (normal) plus their warps at each set of factors.
#
# Augmented database (the columns "aug"): the database's takes (never the
# clip's own nor its style's) each also warped by `invanim warp` at each
# factor of IA_RECOVER_AUGMENT (amplitude, or amplitude:speed; default
# "0.8", chosen by --tune-augment), the warps cached in BUILD/bench_recover/aug.
# --nested-augment: arms hidden on the walks, runs and turns, the factors
# chosen per held-out style by leave one style out within the other three
# (each of their takes recovered from the two remaining styles' takes and
# their warps, match --ground), then the held-out style's takes recovered
# from the three others' and their warps at the chosen factors.
# --small: the make-test case (one walk, legs hidden, the match against the
# mean pose).  Skipped (exit 0) when the data is absent (IA_DATA, default
# ../shared/data).  Work files: BUILD/bench_recover.
b=build
tune=0
small=0
tuneaug=0
nested=0
for a in "$@"; do
  case "$a" in
    --tune) tune=1 ;;
    --tune-augment) tuneaug=1 ;;
    --nested-augment) nested=1 ;;
    --small) small=1 ;;
    -*) echo "bench-recover: unknown option $a" >&2; exit 2 ;;
    *) b=$a ;;
  esac
done
data=${IA_DATA:-../shared/data}
bd=$data/mocap/bandai
if [ ! -d "$bd/dataset-2" ] || [ ! -d "$bd/dataset-2-styles" ] || [ ! -d "$bd/dataset-2-active" ]; then
  echo "bench-recover: skipped (no Bandai Namco clips under $bd)"
  exit 0
fi
w=$b/bench_recover
mkdir -p "$w" || exit 1
# copies, so a rebuild during the bench does not pull the tool away
cp "$b/invanim" "$w/invanim" && cp "$b/eval_recover" "$w/eval_recover" || exit 1
inv=$w/invanim
ev=$w/eval_recover
LEGS=UpperLeg_L,UpperLeg_R
ARMS=UpperArm_L,UpperArm_R

clipdir() { # style -> directory
  case $1 in
    normal) echo "$bd/dataset-2" ;;
    active) echo "$bd/dataset-2-active" ;;
    *) echo "$bd/dataset-2-styles" ;;
  esac
}
takes() { # action style -> its files
  ls "$(clipdir "$2")"/dataset-2_"$1"_"$2"_0*.bvh 2>/dev/null
}
others() { # action style -> the other styles' takes
  for o in normal active feminine youthful; do [ "$o" = "$2" ] || takes "$1" "$o"; done
}
AUG=${IA_RECOVER_AUGMENT-0.8}
mkdir -p "$w/aug" || exit 1
augment() { # factors files... -> the files and their warps at each factor (A or A:S)
  f=$1; shift
  for d in "$@"; do
    echo "$d"
    for x in $f; do
      amp=${x%%:*}; sp=1; case $x in *:*) sp=${x#*:} ;; esac
      o=$w/aug/$(basename "$d" .bvh)_a${amp}_s$sp.bvh
      [ -s "$o" ] || "$inv" warp "$d" -o "$o" --amplitude "$amp" --speed "$sp" || { echo "bench-recover: warp $d failed" >&2; exit 1; }
      echo "$o"
    done
  done
}
# one recovery: truth hidden method-args... -> "error ratio" (or "fail")
score() {
  t=$1; h=$2; shift 2
  if "$inv" recover "$t" --database $DB --hidden "$h" -o "$w/rec.bvh" "$@" 2>"$w/err.txt"; then
    "$ev" "$t" "$w/rec.bvh" "$h" | awk '{print $2, $10}'
  else
    echo "fail"
    sed 's/^/  /' "$w/err.txt" >&2
  fi
}

if [ $small = 1 ]; then
  t=$(takes walk normal | head -n 1)
  DB=$(others walk normal)
  m=$(score "$t" $LEGS --method match)
  z=$(score "$t" $LEGS --method mean)
  echo "recover small: walk normal legs: match $m, mean pose $z (error %height, jitter ratio)"
  echo "$m $z" | awk '{ exit !($1 < $3 && $2 < 2.0) }' || { echo "recover small: FAIL (match not better than the mean pose)"; exit 1; }
  exit 0
fi

if [ $tune = 1 ]; then
  d1=$bd/dataset-1
  echo "tuning on dataset-1 walk and run, legs hidden, database: dataset-2 all styles of the action"
  printf '%-28s %14s %14s\n' "setting" "walk err/jit" "run err/jit"
  run_grid() { # label args...
    label=$1; shift
    line=$(printf '%-28s' "$label")
    for a in walk run; do
      DB=$(for o in normal active feminine youthful; do takes $a $o; done)
      r=$(score "$d1/dataset-1_${a}_normal_001.bvh" $LEGS "$@")
      line="$line $(printf '%14s' "$(echo $r | tr ' ' '/')")"
    done
    echo "$line"
  }
  run_grid "mean" --method mean
  for s in 0 2 8 32 128; do run_grid "match smooth $s" --method match --smooth $s; done
  for wn in 0 2 5 8 12; do for s in 2 8 32; do run_grid "match window $wn smooth $s" --method match --window $wn --smooth $s; done; done
  for k in 2 4 6 8 12; do for r in 0 1 4 16; do run_grid "eigen dims $k ridge $r" --method eigen --dims $k --ridge $r; done; done
  for s in 0 2 8 32; do run_grid "eigen dims 12 ridge 1 sm $s" --method eigen --smooth $s; done
  echo "--ground, legs hidden, also on dataset-1's standing waves"
  printf '%-40s %14s %14s %14s %14s\n' "setting" "walk err/jit" "run err/jit" "bye err/jit" "byebye err/jit"
  ground_grid() { # label args...
    label=$1; shift
    line=$(printf '%-40s' "$label")
    for pair in walk:walk run:run bye:wave-right-hand byebye:wave-both-hands; do
      c=${pair%%:*}; a=${pair#*:}
      DB=$(for o in normal active feminine youthful; do takes $a $o; done)
      r=$(score "$d1/dataset-1_${c}_normal_001.bvh" $LEGS "$@")
      line="$line $(printf '%14s' "$(echo $r | tr ' ' '/')")"
    done
    echo "$line"
  }
  for m in mean match eigen; do ground_grid "$m" --method $m; done
  for m in match eigen; do
    for l in 0.05 0.2 0.5; do for v in 0.2 0.5 1; do
      ground_grid "$m ground damping $l speed $v" --method $m --ground --ground-damping $l --ground-speed $v
    done; done
    for h in 0.01 0.05; do ground_grid "$m ground height $h" --method $m --ground --ground-height $h; done
  done
  exit 0
fi

if [ $tuneaug = 1 ]; then
  d1=$bd/dataset-1
  echo "augmentation on dataset-1's walks and runs (one take each), database: the action's dataset-2 takes of active, feminine, youthful + their warps"
  printf '%-22s %6s' "factors" "frames"
  for p in legs arms; do for m in match eigen; do printf ' %14s' "$p $m-g"; done; done
  printf ' %14s\n' "mean of 4"
  for f in "" "0.9 1.1" "0.85 1.15" "0.8 1.2" "0.7 1.3" "0.6 1.4" "0.5 1.5" "0.8" "0.7" "1.2" "1.3" "1.2 1.4" "0.8 0.9 1.1 1.2" "0.8 1.2 1.4" "0.7 1.3 1.6" "0.6 0.8 1.2 1.4" \
           "1:0.8 1:1.25" "0.8 1.2 1:0.8 1:1.25" "0.7 1.3 1:0.8 1:1.25" "0.7:0.8 1.3:1.25" "0.7:1.25 1.3:0.8" "0.8:1.25 1.2:0.8"; do
    tot=0; line=""; sum=0; cnt=0
    for p in legs arms; do
      case $p in legs) h=$LEGS ;; arms) h=$ARMS ;; esac
      for m in match eigen; do
        es=0; js=0; n=0
        for a in walk run; do
          DB=$(augment "$f" $(others $a normal)) || exit 1
          [ $p = legs ] && [ $m = match ] && tot=$((tot + $(cat $DB | awk '/^Frames:/ { s += $2 } END { print s }')))
          for k in 001; do
            r=$(score "$d1/dataset-1_${a}_normal_$k.bvh" $h --method $m --ground)
            es=$(echo "$es $r" | awk '{ print $1 + $2 }'); js=$(echo "$js $r" | awk '{ print $1 + $3 }'); n=$((n + 1))
          done
        done
        line="$line $(echo "$es $js $n" | awk '{ printf "%14s", sprintf("%.2f/%.2fx", $1 / $3, $2 / $3) }')"
        sum=$(echo "$sum $es $n" | awk '{ print $1 + $2 / $3 }'); cnt=$((cnt + 1))
      done
    done
    printf '%-22s %6d%s %14.2f\n' "${f:-none}" $((tot / 2)) "$line" "$(echo "$sum $cnt" | awk '{ print $1 / $2 }')"
  done
  exit 0
fi

if [ $nested = 1 ]; then
  echo "nested leave one style out, arms hidden, match --ground: factors chosen on the three other styles"
  grid='none|0.8|1.2|0.8 1.2|1.2 1.4|0.7 1.3'
  tot=0; totn=0; base=0
  for s in normal active feminine youthful; do
    best=""; beste=999
    IFS='|'; set -- $grid; unset IFS
    for f in "$@"; do
      [ "$f" = none ] && f=""
      es=0; n=0
      for i in normal active feminine youthful; do
        [ $i = $s ] && continue
        for a in walk run walk-turn-left walk-turn-right; do
          DB=$(augment "$f" $(for o in normal active feminine youthful; do [ $o = $s ] || [ $o = $i ] || takes $a $o; done)) || exit 1
          for t in $(takes $a $i); do
            r=$(score "$t" $ARMS --method match --ground)
            es=$(echo "$es $r" | awk '{ print $1 + $2 }'); n=$((n + 1))
          done
        done
      done
      e=$(echo "$es $n" | awk '{ printf "%.3f", $1 / $2 }')
      echo "  $s held out: inner factors '${f:-none}': $e% over $n takes"
      if echo "$e $beste" | awk '{ exit !($1 < $2) }'; then beste=$e; best=$f; fi
    done
    es=0; es0=0; n=0
    for a in walk run walk-turn-left walk-turn-right; do
      for t in $(takes $a $s); do
        DB=$(others $a $s)
        r0=$(score "$t" $ARMS --method match --ground)
        DB=$(augment "$best" $DB) || exit 1
        r=$(score "$t" $ARMS --method match --ground)
        es=$(echo "$es $r" | awk '{ print $1 + $2 }'); es0=$(echo "$es0 $r0" | awk '{ print $1 + $2 }'); n=$((n + 1))
      done
    done
    echo "$s held out: chosen '${best:-none}': arms $(echo "$es0 $n" | awk '{ printf "%.2f", $1 / $2 }')% without, $(echo "$es $n" | awk '{ printf "%.2f", $1 / $2 }')% augmented ($n takes)"
    tot=$(echo "$tot $es" | awk '{ print $1 + $2 }'); base=$(echo "$base $es0" | awk '{ print $1 + $2 }'); totn=$((totn + n))
  done
  echo "arms, walks and runs, nested: $(echo "$base $totn" | awk '{ printf "%.2f", $1 / $2 }')% without, $(echo "$tot $totn" | awk '{ printf "%.2f", $1 / $2 }')% augmented ($totn takes)"
  exit 0
fi

res=$w/results.txt
: > "$res"
echo "leave one style out: each take recovered from the same action's takes in the other three styles"
echo "aug: that database and its takes warped at amplitude[:speed] ${AUG:-(none)}"
for a in walk run walk-turn-left walk-turn-right raise-up-both-hands raise-up-left-hand raise-up-right-hand wave-both-hands wave-left-hand wave-right-hand; do
  for part in legs arms; do
    case $part in legs) h=$LEGS ;; arms) h=$ARMS; case $a in walk|run|walk-turn-*) ;; *) continue ;; esac ;; esac
    for s in normal active feminine youthful; do
      DB=$(others $a $s)
      for t in $(takes $a $s); do
        e=$(score "$t" $h --method eigen)
        m=$(score "$t" $h --method match)
        n=$(score "$t" $h --method match --smooth 0 --window 0)
        z=$(score "$t" $h --method mean)
        eg=$(score "$t" $h --method eigen --ground)
        mg=$(score "$t" $h --method match --ground)
        # the same database augmented with its takes' warps (none of the clip's style)
        DBPLAIN=$DB
        DB=$(augment "$AUG" $DBPLAIN) || exit 1
        ea=$(score "$t" $h --method eigen)
        ma=$(score "$t" $h --method match)
        ega=$(score "$t" $h --method eigen --ground)
        mga=$(score "$t" $h --method match --ground)
        DB=$DBPLAIN
        echo "$a $part $s $(basename "$t" .bvh) $e $m $n $z $eg $mg $ea $ma $ega $mga" >> "$res"
      done
    done
  done
done
awk '
  { key = $1 " " $2; if (!(key in seen)) { seen[key] = 1; order[++no] = key }
    c[key]++; for (i = 5; i <= 24; i++) s[key, i] += $i
    g = $2 " hidden, " ($1 ~ /^(walk|run)/ ? "walks and runs" : "standing (raises, waves)")
    gc[g]++; for (i = 5; i <= 24; i++) gs[g, i] += $i }
  END {
    printf "%-40s %5s | %-13s | %-13s | %-13s | %-13s | %-13s | %-13s | %-13s | %-13s | %-13s | %-13s\n", "action hidden", "takes", "eigen", "match", "nearest", "mean pose", "eigen ground", "match ground", "eigen aug", "match aug", "eigen aug gr.", "match aug gr."
    printf "%-40s %5s |", "", ""; for (i = 0; i < 10; i++) printf " %-13s |", "err%  jitter"; printf "\n"
    for (k = 1; k <= no; k++) { key = order[k]; n = c[key]
      printf "%-40s %5d |", key, n
      for (i = 5; i <= 24; i += 2) printf " %5.2f %5.2fx |", s[key, i] / n, s[key, i + 1] / n
      printf "\n" }
    for (g in gc) { n = gc[g]
      printf "%-40s %5d |", g, n
      for (i = 5; i <= 24; i += 2) printf " %5.2f %5.2fx |", gs[g, i] / n, gs[g, i + 1] / n
      printf "\n"
      for (m = 5; m <= 23; m += 2) {
        if (m == 9 || m == 11) continue
        nm = m == 5 ? "eigen" : m == 7 ? "match" : m == 13 ? "eigen --ground" : m == 15 ? "match --ground" : \
             m == 17 ? "eigen, augmented" : m == 19 ? "match, augmented" : m == 21 ? "eigen --ground, augmented" : "match --ground, augmented"
        e = gs[g, m] / n; z = gs[g, 11] / n; j = gs[g, m + 1] / n
        printf "%s: %s, %s: error %.2f%% against the mean pose %.2f%% (target <= %.2f%%), jitter %.2fx the truth (target <= 1.5x)\n",
          (e <= z / 2 && j <= 1.5) ? "PASS" : "FAIL", nm, g, e, z, z / 2, j }
    }
  }' "$res"

# the cost at 1,000 samples: callgrind instructions per frame of each step
# (the difference between 100 frames and none, over 100), legs hidden
if command -v valgrind >/dev/null 2>&1 && command -v callgrind_annotate >/dev/null 2>&1 && [ -x "$b/bench_db" ]; then
  DB="$(takes walk normal) $(takes walk active) $(takes walk feminine) $(takes walk youthful)"
  "$b/bench_db" recover 0 $DB | sed 's/^/database: /'
  for what in recover matchall match match0 smooth; do
    for n in 0 100; do
      valgrind --tool=callgrind --callgrind-out-file="$w/cg.$what.$n" --toggle-collect='ia_db_*' "$b/bench_db" $what $n $DB >/dev/null 2>&1
    done
    a=$(callgrind_annotate "$w/cg.$what.0" 2>/dev/null | awk '/PROGRAM TOTALS/ { gsub(",", "", $1); print $1; exit }')
    c=$(callgrind_annotate "$w/cg.$what.100" 2>/dev/null | awk '/PROGRAM TOTALS/ { gsub(",", "", $1); print $1; exit }')
    case $what in
      recover) label="eigen recovery (ia_db_recover, 12 axes)" ;;
      matchall) label="partial match, window 5, a clip at once (ia_db_match_all)" ;;
      match) label="partial match, window 5, one frame (ia_db_match_seq)" ;;
      match0) label="partial match, window 0 (ia_db_match_seq)" ;;
      smooth) label="smoothing, 63 columns (ia_db_smooth)" ;;
    esac
    echo "cost: $label: $(( (c - a) / 100 )) instructions per frame"
  done
  # --ground: its core calls (contacts, corrections, the IK of both legs) over a walk's frames
  t=$(takes walk normal | head -n 1)
  DB=$(others walk normal)
  valgrind --tool=callgrind --callgrind-out-file="$w/cg.ground" --toggle-collect='ia_ground_*' "$inv" recover "$t" \
    --database $DB --hidden $LEGS -o "$w/rec.bvh" --method match --ground >/dev/null 2>&1
  c=$(callgrind_annotate "$w/cg.ground" 2>/dev/null | awk '/PROGRAM TOTALS/ { gsub(",", "", $1); print $1; exit }')
  nf=$(awk '/^Frames:/ { print $2; exit }' "$t")
  echo "cost: feet on the ground, both legs (ia_ground_*, recover --ground): $(( c / nf )) instructions per frame"
  # the augmented database: its frames, and a whole `recover` (reading, training, matching, the IK) per frame
  DBA=$(augment "$AUG" $DB) || exit 1
  for v in plain aug; do
    case $v in plain) d=$DB ;; aug) d=$DBA ;; esac
    fr=$(cat $d | awk '/^Frames:/ { s += $2 } END { print s }')
    valgrind --tool=callgrind --callgrind-out-file="$w/cg.whole.$v" "$inv" recover "$t" \
      --database $d --hidden $ARMS -o "$w/rec.bvh" --method match --ground >/dev/null 2>&1
    c=$(callgrind_annotate "$w/cg.whole.$v" 2>/dev/null | awk '/PROGRAM TOTALS/ { gsub(",", "", $1); print $1; exit }')
    echo "cost: recover --method match --ground, arms, a walk, database $v ($(echo $d | wc -w) files, $fr frames): $(( c / nf )) instructions per frame of the clip"
  done
else
  echo "cost: skipped (no valgrind)"
fi
