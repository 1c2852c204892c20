#!/bin/sh
# make bench-medium: the medium shot end to end (the paper's Fig. 8): the
# legs of a walker filmed from the hips up, recovered from other walks.
#
#   sh tests/medium_shot.sh [BUILD] [--small]
#
# For each Bandai walk (dataset-2_walk_STYLE_00N, the four styles, three
# takes each): cut FRAMES frames (61) from frame START (100) into
# TRUTH.bvh; a still camera from `invanim camera TRUTH.bvh --shot medium
# --side 60 --lens 200 --size 480x200` (a 2.4:1 frame: the hip joints just
# inside the bottom edge; a knee or foot in the image is counted, over
# every frame with `invanim project`, column legs); `invanim render
# --textured --noise 2`; keyframes every 12 frames fitted by `invanim fit`
# from the joints `invanim project` finds in the image, the legs below the
# hip joints never given, each click moved by up to 1 px (a fixed
# pseudo-random triangular noise).  The skeleton file has no MOTION rows,
# so nothing of the truth's pose leaks in.  The first keyframe: from the
# database's mean pose (recover --method mean of every joint below the
# pelvis; placed by a fit from the rest pose) by `fit --turns 4` (the
# start also turned by 90, 180 and 270 degrees about the vertical through
# the pelvis, the lowest reprojection error kept; IA_MEDIUM_TURNS=N: N
# turns; IA_MEDIUM_TURNS= (empty): the former four starts, the root's
# heading channel set to 0, 90, 180, 270, which turns the body about the
# floor node joint_Root, 4.5 m from the hips, so that only the 0 start
# stayed in view; IA_MEDIUM_TURNS_ALL=1: every keyframe's fit with
# --turns; IA_MEDIUM_KEEP_PELVIS=1: the start keeps the placement's root
# and pelvis rotations instead of zeroing them; IA_MEDIUM_WALK=1, a
# walking assumption: after the forward sweep the first keyframe is the
# fit of the four turned starts whose pelvis faces nearest the pelvis's
# travel from the first keyframe to the last, the sweep redone from it);
# each next one from the one before (--init), then a second sweep
# backwards, each refitted from the next one's fit.  `invanim track`
# between them; then `invanim recover --hidden UpperLeg_L,UpperLeg_R` of
# the tracked motion from a database of the other three styles' walks
# (never the clip's own style, nor the clip; the mean-pose start comes
# from the same database).  Scored by eval_recover against TRUTH,
# positions relative to the pelvis (Hips; --origin Hips: the fit places
# the floor node joint_Root elsewhere than the truth's) in % of body
# height:
#
#   visible   the joints below Spine (chest, head, arms): tracked, and the
#             keyframes alone (invanim keyframes, slerped)
#   legs      the joints below the hips: recovered by match and by eigen
#             from the tracked motion; the database's mean pose (recover
#             --method mean, the baseline); the tracked motion as it is
#             (the legs of the keyframes' fits, which start from the mean
#             pose and see no leg, slerped); and match from the truth's own
#             upper body (what recovery alone loses, as bench-recover)
#
# One row per clip, set tune (the clips the camera, the two sweeps and the
# mean-pose starts were chosen on: normal_001 and normal_002) or held
# (used for nothing else), then the held means; the last column, pelvis,
# the mean angle in degrees between the tracked and the true pelvis
# orientation (eval_recover's turn).  --small (make test): one held clip (youthful_002: legs by match
# 5.82%, the mean pose 10.12%, visible parts 2.86%); exits 1 when a step
# fails, a knee or foot is in the image, the legs recovered by match are
# off by more than IA_MEDIUM_LIMIT % of height (default 5; the clip gives
# 3.2% with the defaults, 5.9% without --ground and --no-key-check) or
# not at most half the mean pose's, or the visible parts by more than IA_MEDIUM_VIS_LIMIT
# (default 4).  Skipped (exit 0) without the Bandai data
# (IA_DATA, default ../shared/data).  Work files: BUILD/medium_shot.
# IA_MEDIUM_CLIPS: STYLE:TAKE ... instead (e.g. normal:001); IA_MEDIUM_SIDE,
# IA_MEDIUM_LENS, IA_MEDIUM_SIZE, IA_MEDIUM_START, IA_MEDIUM_FRAMES: the
# camera and the cut; IA_MEDIUM_TRACK_OPTS: the options for invanim track
# (default --no-key-check; empty: the keyframe check on);
# IA_MEDIUM_RECOVER_OPTS: the options for invanim recover by match and
# eigen (default --ground; empty: without it; the mean pose is always
# recovered without); both defaults chosen on the tune clips
# (normal_001, normal_002: legs by match 5.90% with neither, 4.87% with
# --ground, 5.00% with --no-key-check, 4.12% with both); IA_MEDIUM_SWEEPS=1, IA_MEDIUM_STARTS=1: one
# forward sweep, the first keyframe from the rest pose alone.
# IA_MEDIUM_FIT_PRIOR=1: every keyframe's `invanim fit` (not the first
# one's placement from the rest pose, whose rotations are dropped) with
# `--prior` and the same database as the recovery (the other three
# styles' walks, never the clip's style), IA_MEDIUM_FIT_PRIOR_OPTS more
# options for it (e.g. --prior-weight 16 --prior-mode nearest);
# IA_MEDIUM_TRACK_PRIOR=1 and IA_MEDIUM_TRACK_PRIOR_OPTS: the same for
# `invanim track`.
b=build
small=0
for a in "$@"; do
  case "$a" in
    --small) small=1 ;;
    -*) echo "bench-medium: unknown option $a" >&2; exit 2 ;;
    *) b=$a ;;
  esac
done
tag=bench-medium
[ $small = 1 ] && tag=medium-small
data=${IA_DATA:-../shared/data}
bd=$data/mocap/bandai
if [ ! -d "$bd/dataset-2" ] || [ ! -d "$bd/dataset-2-styles" ] || [ ! -d "$bd/dataset-2-active" ]; then
  echo "$tag: skipped (no Bandai Namco clips under $bd)"
  exit 0
fi
for t in "$b/invanim" "$b/eval_recover"; do
  if [ ! -x "$t" ]; then echo "$tag: $t not built (make $t)" >&2; exit 1; fi
done
w=$b/medium_shot
[ $small = 1 ] && w=$w/small
rm -rf "$w"; mkdir -p "$w" || exit 1
# copies, so a rebuild during the bench does not pull the tools away
cp "$b/invanim" "$w/invanim" && cp "$b/eval_recover" "$w/eval_recover" || exit 1
inv=$w/invanim
ev=$w/eval_recover
START=${IA_MEDIUM_START:-100}
FRAMES=${IA_MEDIUM_FRAMES:-61}
EVERY=12
SIDE=${IA_MEDIUM_SIDE:-60}
LENS=${IA_MEDIUM_LENS:-200}
SIZE=${IA_MEDIUM_SIZE:-480x200}
LIMIT=${IA_MEDIUM_LIMIT:-5}
VIS_LIMIT=${IA_MEDIUM_VIS_LIMIT:-4}
FIT_OPTS=${IA_MEDIUM_FIT_OPTS:-}
SWEEPS=${IA_MEDIUM_SWEEPS:-2}
STARTS=${IA_MEDIUM_STARTS:-4}
TRACK_OPTS=${IA_MEDIUM_TRACK_OPTS---no-key-check}
RECOVER_OPTS=${IA_MEDIUM_RECOVER_OPTS---ground}
FIT_PRIOR=${IA_MEDIUM_FIT_PRIOR:-0}
FIT_PRIOR_OPTS=${IA_MEDIUM_FIT_PRIOR_OPTS:-}
TRACK_PRIOR=${IA_MEDIUM_TRACK_PRIOR:-0}
TRACK_PRIOR_OPTS=${IA_MEDIUM_TRACK_PRIOR_OPTS:-}
TURNS=${IA_MEDIUM_TURNS-4}
TURNS_ALL=${IA_MEDIUM_TURNS_ALL:-0}
KEEP_PELVIS=${IA_MEDIUM_KEEP_PELVIS:-0}
WALK=${IA_MEDIUM_WALK:-0}
LEGS=UpperLeg_L,UpperLeg_R
BELOW_PELVIS=Spine,UpperLeg_L,UpperLeg_R
STYLES="normal active feminine youthful"

clipdir() { # style -> directory
  case $1 in
    normal) echo "$bd/dataset-2" ;;
    active) echo "$bd/dataset-2-active" ;;
    *) echo "$bd/dataset-2-styles" ;;
  esac
}
others() { # style -> the other styles' walks
  for o in $STYLES; do [ "$o" = "$1" ] || ls "$(clipdir "$o")"/dataset-2_walk_"$o"_0*.bvh; done
}
# cut SRC START N OUT: frames START .. START+N-1 as a BVH
cut_clip() {
  tr -d '\r' < "$1" | awk -v a="$2" -v n="$3" '
    BEGIN { mo = 0; r = -1; got = 0 }
    !mo && /^[ \t]*Frames:/ { next }
    !mo && /^[ \t]*Frame Time:/ { sub(/^[ \t]*Frame Time:[ \t]*/, ""); printf "Frames: %d\nFrame Time: %s\n", n, $1; mo = 1; next }
    !mo { print; next }
    NF == 0 { next }
    { r++; if (r >= a && got < n) { print; got++ } }
    END { if (got != n) { printf "cut_clip: %d frames, %d wanted\n", got, n > "/dev/stderr"; exit 1 } }' > "$4"
}
err() { # eval_recover's error, or "fail"
  "$ev" "$@" 2>>"$w/log.txt" | awk '{ print $2 }' | grep . || echo fail
}

if [ $small = 1 ]; then
  clips=youthful:002
else
  clips=
  for s in $STYLES; do for k in 001 002 003; do clips="$clips $s:$k"; done; done
fi
clips=${IA_MEDIUM_CLIPS:-$clips}
fails=0
rows=$w/rows.txt
: > "$rows"
for c in $clips; do
  style=${c%:*} take=${c#*:}
  name=walk_${style}_$take
  set=held; case $name in walk_normal_001|walk_normal_002) set=tune ;; esac
  d=$w/$name
  mkdir -p "$d" || exit 1
  src=$(clipdir "$style")/dataset-2_walk_${style}_$take.bvh
  fail() { echo "$tag: $name: FAIL: $*"; fails=$((fails + 1)); }
  cut_clip "$src" "$START" "$FRAMES" "$d/truth.bvh" || { fail "cut"; continue; }
  awk '/^MOTION/ { print; print "Frames: 0"; print "Frame Time: 0.033333"; exit } { print }' "$d/truth.bvh" > "$d/skel.bvh"
  cam=$("$inv" camera "$d/truth.bvh" --shot medium --side "$SIDE" --lens "$LENS" --size "$SIZE" 2>>"$w/log.txt") || { fail "camera"; continue; }
  "$inv" render "$d/truth.bvh" --camera "$cam" --textured --noise 2 -o "$d/video.y4m" 2>>"$w/log.txt" || { fail "render"; continue; }
  DB=$(others "$style")
  ALLT=
  [ -n "$TURNS" ] && [ "$TURNS_ALL" = 1 ] && ALLT="--turns $TURNS"
  # the database as a prior on the fits and the track (the same walks)
  FITP= TRKP=
  [ "$FIT_PRIOR" = 1 ] && FITP="--prior $DB $FIT_PRIOR_OPTS"
  [ "$TRACK_PRIOR" = 1 ] && TRKP="--prior $DB $TRACK_PRIOR_OPTS"
  # the rotation columns of the keyframe lines (1-based in the channels),
  # and the root's Yrotation
  ROTCOLS=$(awk '/^MOTION/ { exit } /CHANNELS/ { for (i = 3; i <= NF; i++) { col++; if ($i ~ /rotation/) printf "%d,", col } }' "$d/truth.bvh")
  ROOT_YROT=$(awk '/CHANNELS/ { for (i = 3; i <= NF; i++) if ($i == "Yrotation") { print i - 2; exit } }' "$d/truth.bvh")
  # keyframes: the joints in the image, clicked within 1 px
  : > "$d/keys.kf"
  prev= k=0 legs_seen=0 nk=0
  while [ $k -lt "$FRAMES" ]; do
    "$inv" project "$d/truth.bvh" --camera "$cam" --frame $k -o "$d/clicks$k.raw" 2>/dev/null || { fail "project $k"; break; }
    # the legs below the hip joints are never clicked (a knee at the
    # frame's edge in some frame is counted below, not given to the fit)
    awk -v seed=$((k + 1)) 'BEGIN { s = seed * 7919 }
      function rnd() { s = (s * 1103515245 + 12345) % 2147483648; return s / 2147483648 }
      { $(NF - 1) = sprintf("%.6f", $(NF - 1) + rnd() + rnd() - 1); $NF = sprintf("%.6f", $NF + rnd() + rnd() - 1); print }' \
      "$d/clicks$k.raw" | grep -vE '^(LowerLeg|Foot|Toes)' > "$d/clicks$k.txt"
    if [ -z "$prev" ] && [ "$STARTS" = 4 ]; then
      # the first keyframe: four starts, the database's mean pose (every
      # joint below the pelvis; placed by a first fit from the rest pose)
      # turned by 0, 90, 180 and 270 degrees about the vertical; the fit
      # with the lowest reprojection error is kept (from the rest pose, a
      # T-pose, the fit stops short of the arms hanging by the body, and
      # a medium shot's hips alone do not tell front from back)
      "$inv" fit --skeleton "$d/skel.bvh" --camera "$cam" --points "$d/clicks$k.txt" $FIT_OPTS \
        --frame $k -o "$d/place.kf" 2>>"$w/log.txt" || { fail "fit $k"; break; }
      best= best_rms=
      turnset="0 90 180 270"
      [ -n "$TURNS" ] && turnset=0
      for turn in $turnset; do
        if [ -n "$TURNS" ] && [ "$KEEP_PELVIS" = 1 ]; then
          cp "$d/place.kf" "$d/turn$turn.kf" # the placed pelvis as it is
        else
          awk -v rc="$ROTCOLS" -v yc="$ROOT_YROT" -v t=$turn 'BEGIN { n = split(rc, c, ","); for (i = 1; i <= n; i++) if (c[i] != "") r[c[i] + 1] = 1 }
            { for (i = 2; i <= NF; i++) if (i in r) $i = (i == yc + 1) ? t : 0; print }' "$d/place.kf" > "$d/turn$turn.kf"
        fi
        # every joint below the pelvis in the database's mean pose
        "$inv" keyframes "$d/turn$turn.kf" --skeleton "$d/skel.bvh" -o "$d/turn$turn.bvh" 2>>"$w/log.txt" &&
          "$inv" recover "$d/turn$turn.bvh" --database $DB --hidden "$BELOW_PELVIS" --method mean \
            -o "$d/turnmean$turn.bvh" 2>>"$w/log.txt" &&
          awk '/^Frame Time/ { m = 1; next } m { print 0, $0; exit }' "$d/turnmean$turn.bvh" > "$d/turn$turn.kf" ||
          { fail "the mean pose start"; continue; }
        if "$inv" fit --skeleton "$d/skel.bvh" --camera "$cam" --points "$d/clicks$k.txt" --init "$d/turn$turn.kf" $FIT_OPTS $FITP \
            ${TURNS:+--turns $TURNS} --frame $k -o "$d/start$turn.kf" 2>"$d/start$turn.txt"; then
          [ -n "$TURNS" ] && grep 'turns:' "$d/start$turn.txt" | sed "s/^/$name: first keyframe: /" >> "$w/log.txt"
          r=$(sed -n 's/.*rms reprojection error \([0-9.]*\) px.*/\1/p' "$d/start$turn.txt")
          if [ -z "$best" ] || awk -v a="$r" -v b="$best_rms" 'BEGIN { exit !(a < b) }'; then best=$turn best_rms=$r; fi
        fi
      done
      [ -n "$best" ] || { fail "fit $k: no start converged"; break; }
      cp "$d/start$best.kf" "$d/key$k.kf"
      echo "$name: first keyframe from the rest pose turned $best degrees (rms $best_rms px)" >> "$w/log.txt"
    else
      "$inv" fit --skeleton "$d/skel.bvh" --camera "$cam" --points "$d/clicks$k.txt" ${prev:+--init "$prev"} $FIT_OPTS $FITP \
        $ALLT --frame $k -o "$d/key$k.kf" 2>>"$w/log.txt" || { fail "fit $k"; break; }
    fi
    cat "$d/key$k.kf" >> "$d/keys.kf"
    prev=$d/key$k.kf
    nk=$((nk + 1))
    if [ $k -eq $((FRAMES - 1)) ]; then break; fi
    k=$((k + EVERY)); [ $k -ge "$FRAMES" ] && k=$((FRAMES - 1))
  done
  [ -s "$d/key$((FRAMES - 1)).kf" ] || continue
  if [ "$WALK" = 1 ]; then
    # the walking assumption: a walker moves toward where its pelvis faces.
    # The travel: the pelvis's (Hips) from the first keyframe to the last;
    # the facing: (hip L - hip R) x up.  The first keyframe's four starts
    # (the mean-pose start turned by 0, 90, 180 and 270 degrees about the
    # pelvis, fit --turn, as fit --turns 4 fits them) each fitted, the one
    # facing nearest the travel kept, and the forward sweep redone from it
    # when it is not the fit --turns kept.
    "$inv" keyframes "$d/keys.kf" --skeleton "$d/skel.bvh" --only -o "$d/walk.bvh" 2>>"$w/log.txt" || { fail "keyframes"; continue; }
    trv=$("$inv" fk "$d/walk.bvh" | awk '$2 == "Hips" { if (!n++) { x0 = $3; z0 = $5 } x = $3; z = $5 } END { printf "%.6f %.6f\n", x - x0, z - z0 }')
    ks=$(awk '{ print $1 }' "$d/keys.kf")
    k0=$(printf '%s\n' $ks | head -1)
    wbest= wcos=
    for turn in 0 90 180 270; do
      "$inv" fit --skeleton "$d/skel.bvh" --camera "$cam" --points "$d/clicks$k0.txt" --init "$d/turn0.kf" --turn $turn \
        $FIT_OPTS $FITP --frame $k0 -o "$d/walk$turn.kf" 2>>"$w/log.txt" || continue
      "$inv" keyframes "$d/walk$turn.kf" --skeleton "$d/skel.bvh" --only -o "$d/walk1.bvh" 2>>"$w/log.txt" || continue
      c=$("$inv" fk "$d/walk1.bvh" | awk -v t="$trv" 'BEGIN { split(t, a, " ") }
        $2 == "UpperLeg_L" { lx = $3; lz = $5 } $2 == "UpperLeg_R" { rx = $3; rz = $5 }
        END { fx = -(lz - rz); fz = lx - rx; n = sqrt(fx * fx + fz * fz) * sqrt(a[1] * a[1] + a[2] * a[2]); printf "%.6f\n", (n > 0 ? (fx * a[1] + fz * a[2]) / n : -2) }')
      echo "$name: walking: the first keyframe turned $turn: cos to the travel $c" >> "$w/log.txt"
      if [ -z "$wbest" ] || awk -v a="$c" -v b="$wcos" 'BEGIN { exit !(a > b) }'; then wbest=$turn wcos=$c; fi
    done
    if [ -n "$wbest" ] && ! cmp -s "$d/walk$wbest.kf" "$d/key$k0.kf"; then
      cp "$d/walk$wbest.kf" "$d/key$k0.kf"
      cat "$d/key$k0.kf" > "$d/keys.kf"
      prev=$d/key$k0.kf
      for k in $ks; do
        [ $k = $k0 ] && continue
        "$inv" fit --skeleton "$d/skel.bvh" --camera "$cam" --points "$d/clicks$k.txt" --init "$prev" $FIT_OPTS $FITP \
          $ALLT --frame $k -o "$d/key$k.kf" 2>>"$w/log.txt" || { fail "fit $k"; break; }
        cat "$d/key$k.kf" >> "$d/keys.kf"
        prev=$d/key$k.kf
      done
    fi
  fi
  # the second sweep, backwards: each keyframe refitted from the next one's
  # fit (the first keyframe's rest-pose start leaves its depth off, and the
  # forward sweep carries that on through --init)
  if [ "$SWEEPS" = 2 ]; then
    ks=$(awk '{ print $1 }' "$d/keys.kf")
    last=$((FRAMES - 1)) next=$d/key$((FRAMES - 1)).kf
    for k in $(printf '%s\n' $ks | sort -rn); do
      [ $k = $last ] && continue
      "$inv" fit --skeleton "$d/skel.bvh" --camera "$cam" --points "$d/clicks$k.txt" --init "$next" $FIT_OPTS $FITP \
        $ALLT --frame $k -o "$d/back$k.kf" 2>>"$w/log.txt" || { fail "fit $k (backward)"; break; }
      next=$d/back$k.kf
    done
    for k in $ks; do
      if [ $k = $last ]; then cat "$d/key$k.kf"; else cat "$d/back$k.kf"; fi
    done > "$d/keys.kf"
  fi
  f=0
  while [ $f -lt "$FRAMES" ]; do
    "$inv" project "$d/truth.bvh" --camera "$cam" --frame $f -o "$d/all.txt" 2>/dev/null
    legs_seen=$((legs_seen + $(grep -cE '^(LowerLeg|Foot|Toes)' "$d/all.txt")))
    f=$((f + 1))
  done
  [ $small = 0 ] || [ $legs_seen = 0 ] || fail "$legs_seen knee, foot or toe positions in the image"
  "$inv" track "$d/video.y4m" --skeleton "$d/skel.bvh" --camera "$cam" --keyframes "$d/keys.kf" \
    -o "$d/tracked.bvh" $TRACK_OPTS $TRKP 2>"$d/track.txt" || { fail "track: $(tail -1 "$d/track.txt")"; continue; }
  hidden=$(awk '/ frames, / { for (i = 1; i <= NF; i++) if ($i == "hidden") { v = $(i + 1); sub(/,/, "", v); print v } }' "$d/track.txt")
  "$inv" keyframes "$d/keys.kf" --skeleton "$d/skel.bvh" -o "$d/keys.bvh" 2>>"$w/log.txt" || { fail "keyframes"; continue; }
  for m in match eigen mean; do
    "$inv" recover "$d/tracked.bvh" --database $DB --hidden $LEGS --method $m \
      $( [ $m = mean ] || echo $RECOVER_OPTS ) -o "$d/rec_$m.bvh" 2>>"$w/log.txt" || fail "recover $m"
  done
  "$inv" recover "$d/truth.bvh" --database $DB --hidden $LEGS --method match $RECOVER_OPTS -o "$d/oracle.bvh" 2>>"$w/log.txt" || fail "recover from the truth"
  vt=$(err "$d/truth.bvh" "$d/tracked.bvh" Spine --origin Hips)
  vk=$(err "$d/truth.bvh" "$d/keys.bvh" Spine --origin Hips)
  lm=$(err "$d/truth.bvh" "$d/rec_match.bvh" $LEGS --origin Hips)
  le=$(err "$d/truth.bvh" "$d/rec_eigen.bvh" $LEGS --origin Hips)
  l0=$(err "$d/truth.bvh" "$d/rec_mean.bvh" $LEGS --origin Hips)
  lt=$(err "$d/truth.bvh" "$d/tracked.bvh" $LEGS --origin Hips)
  lo=$(err "$d/truth.bvh" "$d/oracle.bvh" $LEGS --origin Hips)
  pt=$("$ev" "$d/truth.bvh" "$d/tracked.bvh" Spine --origin Hips 2>>"$w/log.txt" | awk '{ for (i = 1; i < NF; i++) if ($i == "turn") print $(i + 1) }' | grep . || echo fail)
  echo "$name $set $legs_seen $hidden $vt $vk $lm $le $l0 $lt $lo $pt" >> "$rows"
  echo "$tag: $name ($set): visible tracked $vt% keyframes $vk%; legs match $lm% eigen $le% mean pose $l0% as tracked $lt% from the truth $lo%"
  if [ $small = 1 ]; then
    awk -v e="$lm" -v z="$l0" -v lim="$LIMIT" 'BEGIN { exit !(e != "fail" && e + 0 <= lim && e + 0 <= z / 2) }' ||
      fail "legs by match $lm% of height: over $LIMIT% or over half the mean pose's $l0%"
    awk -v e="$vt" -v lim="$VIS_LIMIT" 'BEGIN { exit !(e != "fail" && e + 0 <= lim) }' ||
      fail "visible parts tracked $vt% of height: over $VIS_LIMIT%"
  fi
done

echo
echo "$tag: the medium shot, legs hidden (% of body height, relative to the pelvis; camera: --shot medium --side $SIDE --lens $LENS --size $SIZE, frames $START..$((START + FRAMES - 1)), keyframes every $EVERY${TRACK_OPTS:+, track $TRACK_OPTS}${RECOVER_OPTS:+, recover $RECOVER_OPTS}$( [ "$FIT_PRIOR" = 1 ] && echo ", fit --prior${FIT_PRIOR_OPTS:+ $FIT_PRIOR_OPTS}" )$( [ "$TRACK_PRIOR" = 1 ] && echo ", track --prior${TRACK_PRIOR_OPTS:+ $TRACK_PRIOR_OPTS}" ))"
awk 'BEGIN { printf "%-20s %-5s %5s %7s | %8s %8s | %8s %8s %8s %8s %8s | %6s\n", "clip", "set", "legs", "hidden", "vis.trk", "vis.keys", "match", "eigen", "mean", "tracked", "truth>m", "pelvis" }
  { printf "%-20s %-5s %5s %7s | %8s %8s | %8s %8s %8s %8s %8s | %6s\n", $1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12
    if ($2 == "held") { n++; for (i = 5; i <= 12; i++) s[i] += $i } }
  END { if (n) { printf "%-20s %-5s %5s %7s |", "mean of held (" n ")", "", "", ""
                 for (i = 5; i <= 11; i++) { printf " %8.3f", s[i] / n; if (i == 6) printf " |" } printf " | %6.1f\n", s[12] / n } }' "$rows"
if [ $fails -gt 0 ]; then echo "$tag: $fails failures"; exit 1; fi
exit 0
