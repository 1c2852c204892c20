#!/bin/sh
# make bench-track: tracking on real motion (issue 4, item 7).
#
#   sh tests/bench_track.sh [BUILD] [--small] [--slow] [--baseline-only]
#
# For each clip (CMU 120 fps files taken every 4th frame, i.e. 30 fps;
# Bandai files at their 30 fps): cut 188 frames of the part with the most
# motion into TRUTH.bvh, choose a camera that keeps the whole body in the
# 320x240 frame over the clip (from `invanim fk`), render it with
# `invanim render --textured --noise 2`, write keyframes every 12 frames
# from TRUTH's MOTION rows (0, 12, 24, ... and the last frame), then run
# `invanim track` with drift correction, with --no-correction and with
# --ground Y (Y: TRUTH's lowest foot node over the clip), each timed, and
# score them with eval_track against TRUTH and against the keyframe-only
# baseline (rotations slerped, positions interpolated).  Ends with a table,
# the PASS/FAIL lines of the issue's targets and, when valgrind is
# installed, callgrind's instructions per tracked frame.
#
# --small: the make-test case: one 25-frame clip (2 intervals), tracked
# with and without correction; exits 1 when the tracked result is worse
# than the baseline (mean joint error) or the correction does not lower
# the interval-end error.  --baseline-only: no tracking, the baseline's
# figures only.  --slow (make bench-track-slow): clips with little motion
# between keyframes (the built-in waves of `invanim motions`, Bandai waves
# and raises), tracked with correction only; checks that the tracked mean
# is at most the keyframes-alone (slerped) mean + 0.5% of body height and
# exits 1 when a clip misses it (IA_BENCH_SLOW_LIMIT: another bound than
# 0.5, as make test's tighter check).  Its set: tune = the clips the tracker's
# keyframe rule was chosen on, held = clips used for nothing but this
# report (the column set=).  Skipped (exit 0) when the data is absent (IA_DATA, default
# ../shared/data).  Work files: IA_BENCH_DIR (default BUILD/bench_track).
# IA_BENCH_CLIPS: a space-separated subset of the clip names below.
# IA_BENCH_TRACK_OPTS: more options for every invanim track run (e.g.
# --no-key-check, to see the tracker without its keyframe check).
# IA_BENCH_EVERY: the keyframe spacing in frames (default 12, the issue's).
# IA_BENCH_CMU_STEP: 1, 2 or 4 (default): the CMU clips' source step, so 1
# tracks the same stretch of motion at CMU's own 120 fps (749 frames; give
# IA_BENCH_EVERY=48 for keyframes at the same moments).
# The table's depth and across columns split each node's error along the
# camera's viewing ray and across it (eval_track --camera).
# IA_BENCH_PRIOR=1 (make bench-track-prior): also a run with --prior, the
# database never holding the clip: a Bandai walk, the walks of the other
# three styles; the Bandai kick (no other take of it), every dataset-2
# action of those styles; a CMU clip, the same subject's other clips
# (none for 01_01: not run).  Prints its mean, max and p95 against the
# issue's targets (mean <= 1.5%, max <= half the keyframes-alone max).
b=build
small=0
slow=0
base_only=0
for a in "$@"; do
  case "$a" in
    --small) small=1 ;;
    --slow) slow=1 ;;
    --baseline-only) base_only=1 ;;
    -*) echo "bench-track: unknown option $a" >&2; exit 2 ;;
    *) b=$a ;;
  esac
done
d=${IA_DATA:-../shared/data}
m="$d/mocap"
tag=bench-track
[ $small = 1 ] && tag=bench-track-small
[ $slow = 1 ] && tag=bench-track-slow
if [ ! -d "$m/cmu" ] || [ ! -d "$m/bandai" ]; then
  echo "$tag: skipped: $m (cmu, bandai) not found (set IA_DATA)"
  exit 0
fi
inv="$b/invanim"
ev="$b/eval_track"
for t in "$inv" "$ev"; do
  if [ ! -x "$t" ]; then echo "$tag: $t not built (make $t)" >&2; exit 1; fi
done
w=${IA_BENCH_DIR:-$b/bench_track}
[ $small = 1 ] && w="$w/small"
[ $slow = 1 ] && w="$w/slow"
mkdir -p "$w" || exit 1

W=320 H=240
NOISE=2
EVERY=${IA_BENCH_EVERY:-12}
case "$EVERY" in
  ''|*[!0-9]*) echo "$tag: IA_BENCH_EVERY='$EVERY': not a whole number of frames" >&2; exit 2 ;;
esac
if [ "$EVERY" -lt 2 ]; then echo "$tag: IA_BENCH_EVERY=$EVERY: at least 2 (a frame to track between keyframes)" >&2; exit 2; fi
SLOW_LIMIT=${IA_BENCH_SLOW_LIMIT:-0.5}
CMU_STEP=${IA_BENCH_CMU_STEP:-4}
case "$CMU_STEP" in
  1|2|4) ;;
  *) echo "$tag: IA_BENCH_CMU_STEP='$CMU_STEP': 1, 2 or 4 (CMU's 120 fps frames taken every 1, 2 or 4)" >&2; exit 2 ;;
esac
CMU_N=$((187 * 4 / CMU_STEP + 1))
CMU_UPC=0.177165   # CMU (cgspeed) BVH unit: 1/0.45 inch = 5.644 cm (CMU's FAQ)

# name  file (under mocap/; motions/: `invanim motions`)  first source frame  frames  source step  units per cm (-: eval_track's own)
if [ $slow = 1 ]; then
  mkdir -p "$w/motions" && "$inv" motions "$w/motions" > /dev/null || exit 1
  # tune: take 001 of each Bandai wave and raise in the feminine, youthful
  # and active styles (the keyframe check's margin was chosen on these);
  # held: take 002 of the same, the normal style's waves and raises, the
  # built-in waves (used for nothing but this report).  The first 188 frames.
  clips=$(for sd in dataset-2-styles dataset-2-active dataset-2; do
      for f in "$m/bandai/$sd"/*wave*_00[12].bvh "$m/bandai/$sd"/*raise*_00[12].bvh; do
        [ -f "$f" ] || continue
        b=${f##*/}; b=${b#dataset-2_}; b=${b%.bvh}
        case $b in *_normal_002) continue ;; esac
        set=held; case $b in *_normal_*) ;; *_001) set=tune ;; esac
        nf=$(tr -d '\r' < "$f" | awk '/^[ \t]*[Ff][Rr][Aa][Mm][Ee][Ss]:/ { print $2; exit }')
        [ "$nf" -gt 188 ] && nf=188
        echo "$b bandai/$sd/${f##*/} 0 $nf 1 1 $set"
      done
    done
    echo "builtin_wave_1 motions/train_wave_1.bvh 0 97 1 - held"
    echo "builtin_wave_2 motions/train_wave_2.bvh 0 97 1 - held")
elif [ $small = 1 ]; then
  clips="bandai_walk_small bandai/dataset-2/dataset-2_walk_normal_001.bvh 64 25 1 1"
else
  clips="cmu_01_01 cmu/01_01.bvh 144 $CMU_N $CMU_STEP $CMU_UPC
cmu_131_03 cmu/131_03.bvh 272 $CMU_N $CMU_STEP $CMU_UPC
cmu_131_01 cmu/131_01.bvh 80 $CMU_N $CMU_STEP $CMU_UPC
bandai_kick bandai/dataset-1/dataset-1_kick_normal_001.bvh 168 188 1 1
bandai_walk bandai/dataset-2/dataset-2_walk_normal_001.bvh 64 188 1 1"
fi

now() { date +%s.%N; }
fps_of() { awk -v n="$1" -v a="$2" -v b="$3" 'BEGIN { printf "%.1f", (b > a) ? n / (b - a) : 0 }'; }

# cut_clip SRC START N STEP OUT: N frames START, START+STEP, ... as a BVH
# (Frame Time times STEP).
cut_clip() {
  tr -d '\r' < "$1" | awk -v a="$2" -v n="$3" -v k="$4" '
    BEGIN { mo = 0; r = -1; got = 0 }
    !mo && /^[ \t]*[Ff][Rr][Aa][Mm][Ee][Ss]:/ { hdr = 1; next }
    !mo && /^[ \t]*[Ff][Rr][Aa][Mm][Ee] [Tt][Ii][Mm][Ee]:/ {
      sub(/^[ \t]*[Ff][Rr][Aa][Mm][Ee] [Tt][Ii][Mm][Ee]:[ \t]*/, "")
      printf "Frames: %d\nFrame Time: %.7f\n", n, $1 * k; mo = 1; next }
    !mo { print; next }
    NF == 0 { next }
    { r++; if (r >= a && (r - a) % k == 0 && got < n) { print; got++ } }
    END { if (got != n) { printf "cut_clip: %d frames, %d wanted\n", got, n > "/dev/stderr"; exit 1 } }' > "$5"
}

# camera FK.txt: the f,cx,cy,W,H:eye:target string.  Target: the centre of
# the bounding box of every node over the clip; the eye 3.5 box extents
# away, 10 degrees above the horizon, at the azimuth (every 15 degrees)
# that shows the body largest in its farthest frame; f the largest that
# keeps every node plus a 0.09-height margin (the capsules' radii) inside
# 90% of the frame.
camera() {
  awk -v W="$W" -v H="$H" '
    { n++; fr[n] = $1; x[n] = $3; y[n] = $4; z[n] = $5
      if (n == 1) { x0 = x1 = $3; y0 = y1 = $4; z0 = z1 = $5 }
      if ($3 < x0) x0 = $3; if ($3 > x1) x1 = $3
      if ($4 < y0) y0 = $4; if ($4 > y1) y1 = $4
      if ($5 < z0) z0 = $5; if ($5 > z1) z1 = $5
      if ($1 == fr[1]) { if (hn == 0 || $4 < hy0) hy0 = $4; if (hn == 0 || $4 > hy1) hy1 = $4; hn++ }
      if (!($1 in root)) root[$1] = n }
    END {
      cx = (x0 + x1) / 2; cy = (y0 + y1) / 2; cz = (z0 + z1) / 2
      ext = x1 - x0; if (y1 - y0 > ext) ext = y1 - y0; if (z1 - z0 > ext) ext = z1 - z0
      bh = hy1 - hy0; rad = 0.09 * bh; R = 3.5 * ext; el = 10 * 3.14159265 / 180
      best = -1
      for (az = 0; az < 360; az += 15) {
        a = az * 3.14159265 / 180
        ex = cx + R * cos(el) * sin(a); ey = cy + R * sin(el); ez = cz + R * cos(el) * cos(a)
        fx = cx - ex; fy = cy - ey; fz = cz - ez; l = sqrt(fx*fx + fy*fy + fz*fz); fx /= l; fy /= l; fz /= l
        rx = -fz; ry = 0; rz = fx; l = sqrt(rx*rx + rz*rz); rx /= l; rz /= l   # fwd x up
        ux = ry*fz - rz*fy; uy = rz*fx - rx*fz; uz = rx*fy - ry*fx              # right x fwd
        mx = 0; my = 0; ok = 1
        for (i = 1; i <= n; i++) {
          dx = x[i] - ex; dy = y[i] - ey; dz = z[i] - ez
          zc = dx*fx + dy*fy + dz*fz; if (zc <= 2 * rad) { ok = 0; break }
          u = (sqrt((dx*rx + dy*ry + dz*rz)^2) + rad) / (zc - rad)
          v = (sqrt((dx*ux + dy*uy + dz*uz)^2) + rad) / (zc - rad)
          if (u > mx) mx = u; if (v > my) my = v
        }
        if (!ok) continue
        f = 0.45 * W / mx; if (0.45 * H / my < f) f = 0.45 * H / my
        worst = -1
        for (fi in root) { i = root[fi]; zc = (x[i]-ex)*fx + (y[i]-ey)*fy + (z[i]-ez)*fz
          s = f * bh / zc; if (worst < 0 || s < worst) worst = s }
        if (worst > best) { best = worst; bf = f; bx = ex; by = ey; bz = ez; baz = az }
      }
      printf "%.2f,%d,%d,%d,%d:%.4f,%.4f,%.4f:%.4f,%.4f,%.4f %d %.0f\n", bf, W / 2, H / 2, W, H,
             bx, by, bz, cx, cy, cz, baz, best }' "$1"
}

# keyframes TRUTH.bvh OUT: MOTION rows 0, EVERY, 2 EVERY, ... and the last.
keyframes() {
  awk -v e="$EVERY" '
    m == 2 && NF { r++; row[r - 1] = $0; next }
    m == 1 && /^[ \t]*[Ff][Rr][Aa][Mm][Ee] [Tt][Ii][Mm][Ee]/ { m = 2; next }
    /^[ \t]*MOTION/ { m = 1 }
    END { for (i = 0; i < r; i++) if (i % e == 0 || i == r - 1) print i, row[i] }' "$1" > "$2"
}

# lowest foot node (names with foot, toe, ankle) over the clip: FK.txt
ground_of() {
  awk 'BEGIN { g = "" } { n = tolower($2) } n ~ /foot|toe|ankle/ { if (g == "" || $4 < g) g = $4 }
       END { printf "%.4f\n", g }' "$1"
}

# field NAME LINE [PART]: the value of NAME= in part PART (1: tracked, 2: baseline) of an eval line
field() {
  printf '%s\n' "$2" | awk -v k="$1" -v p="${3:-1}" -F' [|] ' '{ n = split($p, f, " ")
    for (i = 1; i <= n; i++) if (index(f[i], k "=") == 1) { v = substr(f[i], length(k) + 2); gsub(/[%a-z]+$/, "", v); print v; exit } }'
}

status=0
rm -f "$w/.table" "$w/.targets" "$w/.failed" "$w/.callgrind" "$w/.callgrind1" "$w/.slow"
echo "$tag: $W x $H, textured, noise $NOISE gray levels, keyframes every $EVERY frames (and the last);"
echo "$tag: errors in % of body height (all joints and End Sites), angle: mean local joint rotation error"
printf '%s\n' "$clips" | while read -r name file start nfr step upc set; do
  [ -n "$name" ] || continue
  if [ -n "$IA_BENCH_CLIPS" ]; then
    case " $IA_BENCH_CLIPS " in *" $name "*) ;; *) continue ;; esac
  fi
  src="$m/$file"
  case $file in motions/*) src="$w/$file" ;; esac
  if [ ! -f "$src" ]; then echo "$tag: $name: skipped: $src not found"; continue; fi
  c="$w/$name"
  cut_clip "$src" "$start" "$nfr" "$step" "$c.truth.bvh" || { echo "$tag: $name: cutting failed"; exit 1; }
  "$inv" fk "$c.truth.bvh" > "$c.fk.txt" || exit 1
  set -- $(camera "$c.fk.txt")
  cam=$1
  # the built-in motions: the demo's camera (invanim demo)
  case $file in motions/*) set -- 300,160,120,320,240:0,100,340:0,95,0 demo demo; cam=$1 ;; esac
  echo "$cam" > "$c.cam"
  # callgrind measures the first CMU clip (31 joints), else the first clip
  case $name in cmu_*) [ -f "$w/.callgrind" ] || echo "$c" > "$w/.callgrind" ;; esac
  [ -f "$w/.callgrind1" ] || echo "$c" > "$w/.callgrind1"
  keyframes "$c.truth.bvh" "$c.kf.txt"
  g=$(ground_of "$c.fk.txt")
  nk=$(grep -c . "$c.kf.txt")
  rate=$(awk '/^Frame Time:/ { printf "%.0f", 1 / $3; exit }' "$c.truth.bvh")
  echo "$tag: $name: $file frames $start.. every $step -> $nfr frames at $rate fps, $nk keyframes; camera $cam (azimuth $2, body >= $3 px tall); ground y = $g"
  "$inv" render "$c.truth.bvh" --camera "$cam" -o "$c.y4m" --textured --noise "$NOISE" || { echo "$tag: $name: render failed"; exit 1; }
  common="--keyframes $c.kf.txt --label $name --camera $cam"
  [ "$upc" = - ] || common="$common --units-per-cm $upc"
  if [ $base_only = 1 ]; then
    line=$("$ev" "$c.truth.bvh" "$c.truth.bvh" $common --targets none --write-baseline "$c.baseline.bvh") || exit 1
    echo "  $line"
    printf '%-18s %-9s %7s %6s %6s %7s %6s %6s %6s %6s %6s %6s %6s %6s\n' "$name" baseline "$(field mean "$line" 2)" \
      "$(field max "$line" 2)" "$(field angle "$line" 2)" "$(field end "$line" 2)" "$(field pen "$line" 2)" \
      "$(field slide "$line" 2)" "$(field slidemax "$line" 2)" - "$(field depth "$line" 2)" \
      "$(field across "$line" 2)" "$(field max_depth "$line" 2)" "$(field max_across "$line" 2)" >> "$w/.table"
    continue
  fi
  ran=
  pdb=
  if [ -n "$IA_BENCH_PRIOR" ]; then
    bd=$m/bandai
    case $name in
      bandai_walk*) pdb=$(ls $bd/dataset-2-styles/dataset-2_walk_feminine_0*.bvh $bd/dataset-2-styles/dataset-2_walk_youthful_0*.bvh \
                        $bd/dataset-2-active/dataset-2_walk_active_0*.bvh) ;;
      bandai_kick) pdb=$(ls $bd/dataset-2-styles/*_feminine_0*.bvh $bd/dataset-2-styles/*_youthful_0*.bvh \
                        $bd/dataset-2-active/*_active_0*.bvh) ;;
      cmu_131_03) pdb="$m/cmu/131_01.bvh $m/cmu/131_02.bvh" ;;
      cmu_131_01) pdb="$m/cmu/131_02.bvh $m/cmu/131_03.bvh" ;;
    esac
  fi
  runs="corr plain ground"
  [ -n "$pdb" ] && runs="$runs prior"
  [ -n "$IA_BENCH_PRIOR" ] && runs="corr${pdb:+ prior}"
  for run in $runs; do
    [ $small = 1 ] && [ $run = ground ] && continue
    [ $slow = 1 ] && [ $run != corr ] && continue
    case $run in
      corr) extra= ;;
      plain) extra=--no-correction ;;
      ground) extra="--ground $g" ;;
      prior) extra="--prior $pdb" ;;
    esac
    rm -f "$c.$run.bvh"
    t0=$(now)
    if "$inv" track "$c.y4m" --skeleton "$c.truth.bvh" --camera "$cam" --keyframes "$c.kf.txt" \
         -o "$c.$run.bvh" $extra $IA_BENCH_TRACK_OPTS 2> "$c.$run.log"; then
      t1=$(now)
      eval "fps_$run=$(fps_of "$nfr" "$t0" "$t1")"
      echo "  $run: $(tail -1 "$c.$run.log" | sed 's/^invanim track: //')"
      ran="$ran $run"
    else
      echo "$tag: $name: FAIL: invanim track${extra:+ $extra} failed:"; tail -3 "$c.$run.log" | sed 's/^/    /'
      echo FAIL >> "$w/.failed"
    fi
  done
  lc='' lp='' lg=''
  case "$ran" in *plain*) plain_arg="--plain $c.plain.bvh" ;; *) plain_arg= ;; esac
  case "$ran" in *corr*)
    tsel=; [ $small = 1 ] && tsel="--targets none"   # the small case checks its own two criteria
    [ $slow = 1 ] && tsel="--targets none"           # the slow case checks its own criterion
    lc=$("$ev" "$c.truth.bvh" "$c.corr.bvh" $common $plain_arg --fps "$fps_corr" $tsel) || exit 1
    echo "$lc" | sed -n '1s/^/  corrected: /p' ;;
  esac
  case "$ran" in *plain*)
    lp=$("$ev" "$c.truth.bvh" "$c.plain.bvh" $common --fps "$fps_plain" --targets none) || exit 1
    echo "$lp" | sed -n '1s/^/  plain:     /p' ;;
  esac
  case "$ran" in *ground*)
    lg=$("$ev" "$c.truth.bvh" "$c.ground.bvh" $common --ground "$g" --fps "$fps_ground" --targets ground) || exit 1
    echo "$lg" | sed -n '1s/^/  ground:    /p' ;;
  esac
  case "$ran" in *prior*)
    lpr=$("$ev" "$c.truth.bvh" "$c.prior.bvh" $common --fps "$fps_prior" --targets none) || exit 1
    echo "$lpr" | sed -n '1s/^/  prior:     /p'
    pm=$(field mean "$lpr" 1); px=$(field max "$lpr" 1); pp=$(field p95 "$lpr" 1); bx=$(field max "$lpr" 2)
    cm=$(field mean "$lc" 1); cx=$(field max "$lc" 1); cp=$(field p95 "$lc" 1)
    v1=FAIL; awk -v a="$pm" 'BEGIN { exit !(a <= 1.5) }' && v1=PASS
    v2=FAIL; awk -v a="$px" -v b="$bx" 'BEGIN { exit !(a <= b / 2) }' && v2=PASS
    echo "$tag: prior $name: mean $pm% (without --prior $cm%) target <= 1.5%: $v1; max $px% (without $cm%, keyframes alone $bx%) target <= $bx/2: $v2; p95 $pp% (without $cp%)" | sed "s/(without $cm%, keyframes/(without $cx%, keyframes/"
    ;;
  esac
  if [ -z "$lc$lp$lg" ]; then
    lb=$("$ev" "$c.truth.bvh" "$c.truth.bvh" $common --targets none) || exit 1
    echo "  baseline only: $lb"
  else
    lb=$lc; [ -n "$lb" ] || lb=$lp; [ -n "$lb" ] || lb=$lg
  fi
  printf '%s\n%s\n' "$lc" "$lg" | grep '^target' | sed 's/^/  /'
  printf '%s\n%s\n' "$lc" "$lg" | grep -q '^target.*FAIL' && echo FAIL >> "$w/.targets"
  # the table
  for r in baseline corrected plain ground; do
    case $r in
      baseline) l=$lb; p=2 ;;
      corrected) l=$lc; p=1 ;;
      plain) l=$lp; p=1 ;;
      ground) l=$lg; p=1 ;;
    esac
    [ -n "$l" ] || continue
    fps=-; [ $p = 1 ] && fps=$(field fps "$l")
    printf '%-18s %-9s %7s %6s %6s %7s %6s %6s %6s %6s %6s %6s %6s %6s\n' "$name" "$r" "$(field mean "$l" $p)" \
      "$(field max "$l" $p)" "$(field angle "$l" $p)" "$(field end "$l" $p)" "$(field pen "$l" $p)" \
      "$(field slide "$l" $p)" "$(field slidemax "$l" $p)" "$fps" "$(field depth "$l" $p)" \
      "$(field across "$l" $p)" "$(field max_depth "$l" $p)" "$(field max_across "$l" $p)" >> "$w/.table"
  done
  if [ $slow = 1 ] && [ -n "$lc" ]; then
    bm=$(field mean "$lc" 2); tm=$(field mean "$lc" 1)
    if awk -v t="$tm" -v b="$bm" -v l="$SLOW_LIMIT" 'BEGIN { exit !(t <= b + l) }'; then
      v=PASS
    else
      v=FAIL; echo FAIL >> "$w/.failed"
    fi
    echo "$tag: $name ($set): $v: tracked mean $tm% vs keyframes alone $bm% (at most +$SLOW_LIMIT)"
    echo "$name $set $bm $tm $v" >> "$w/.slow"
  fi
  if [ $small = 1 ] && [ -n "$lc" ] && [ -n "$lp" ]; then
    bm=$(field mean "$lc" 2); tm=$(field mean "$lc" 1); ce=$(field end "$lc" 1); pe=$(field plain_end "$lc" 1)
    if awk -v t="$tm" -v b="$bm" 'BEGIN { exit !(t < b) }'; then
      echo "$tag: $name: tracked mean $tm% < baseline $bm%: ok"
    else
      echo "$tag: $name: FAIL: tracked mean $tm% is not below the baseline's $bm%"; echo FAIL >> "$w/.failed"
    fi
    if awk -v c="$ce" -v p="$pe" 'BEGIN { exit !(c < p) }'; then
      echo "$tag: $name: interval-end error corrected $ce% < plain $pe%: ok"
    else
      echo "$tag: $name: FAIL: correction does not lower the interval-end error ($ce% vs plain $pe%)"; echo FAIL >> "$w/.failed"
    fi
  fi
done
[ $? = 0 ] || status=1
if [ -f "$w/.table" ]; then
  echo "$tag: table (position errors % of body height; angle deg; pen, slide, slidemax cm; fps wall clock;"
  echo "$tag:        depth, across: the mean error along the viewing ray and across it, % of body height;"
  echo "$tag:        maxdep, maxacr: the max's own error split the same way)"
  printf '%-18s %-9s %7s %6s %6s %7s %6s %6s %6s %6s %6s %6s %6s %6s\n' clip run mean max angle end pen slide slidemax fps depth across maxdep maxacr
  cat "$w/.table"
  rm -f "$w/.table"
fi
if [ -f "$w/.slow" ]; then
  echo "$tag: tracked against keyframes alone (mean % of body height; keyframes every $EVERY frames)"
  printf '%-18s %-5s %9s %8s %6s %s\n' clip set keyframes tracked diff verdict
  awk '{ printf "%-18s %-5s %9s %8s %+6.2f %s\n", $1, $2, $3, $4, $4 - $3, $5 }' "$w/.slow"
  rm -f "$w/.slow"
fi
if [ -f "$w/.targets" ]; then
  echo "$tag: $(grep -c FAIL "$w/.targets") clip(s) miss a target (see the target lines)"
  rm -f "$w/.targets"
fi
# callgrind: instructions per tracked frame over the first 25 frames of the
# first clip (keyframes 0, 12, 24: 2 corrected intervals); the whole
# process's count divided by the frames, so reading and writing are in it.
[ -f "$w/.callgrind" ] || { [ -f "$w/.callgrind1" ] && mv "$w/.callgrind1" "$w/.callgrind"; }
if [ $small = 0 ] && [ $slow = 0 ] && [ $base_only = 0 ] && [ -f "$w/.callgrind" ]; then
  if command -v valgrind >/dev/null 2>&1; then
    read -r c < "$w/.callgrind"
    cam=$(cat "$c.cam")
    cg="$w/cg"
    rm -f "$cg.bvh"
    "$inv" render "$c.truth.bvh" --camera "$cam" -o "$cg.y4m" --textured --noise "$NOISE" --frames 0:25 &&
    awk '$1 <= 24' "$c.kf.txt" > "$cg.kf.txt" &&
    tot=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null "$inv" track "$cg.y4m" --skeleton "$c.truth.bvh" \
          --camera "$cam" --keyframes "$cg.kf.txt" -o "$cg.bvh" 2>&1 | sed -n 's/.*Collected : //p')
    nj=$(grep -cE '^[[:space:]]*(ROOT|JOINT)[[:space:]]' "$c.truth.bvh")
    if [ -n "$tot" ] && [ -f "$cg.bvh" ]; then
      echo "$tag: callgrind: $(( tot / 25 )) instructions per frame (${c##*/}, frames 0..24, $W x $H, $nj joints, 2 corrected intervals; the whole process, I/O included)"
    else
      echo "$tag: callgrind: the run failed"
    fi
  else
    echo "$tag: callgrind skipped: valgrind not installed"
  fi
fi
rm -f "$w/.callgrind" "$w/.callgrind1"
if [ -f "$w/.failed" ]; then
  echo "$tag: FAIL: $(grep -c . "$w/.failed") failure(s) above (failed track runs or small-case checks)"
  rm -f "$w/.failed"
  exit 1
fi
exit $status
