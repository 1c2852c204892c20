#!/bin/sh
# invanim recover end to end (make test): a Bandai walk with its legs
# hidden, recovered from the other styles' walks.  OUT keeps IN's
# hierarchy, frame count and every value but the hidden joints' rotations
# byte for byte; the recovered legs are nearer the truth than the
# database's mean pose (eval_recover); a database holding the clip itself
# gives the clip back (match, no smoothing); the float build agrees;
# --confidence writes one `frame confidence` line a frame; --ground brings
# a standing wave's legs below the mean pose's error, their jitter near the
# truth's.  Skipped without ../shared/data (IA_DATA).  Prints the N passed, N failed line run.sh reads.
b=${IA_BUILD:-build}
inv=$b/invanim
ev=$b/eval_recover
data=${IA_DATA:-../shared/data}
bd=$data/mocap/bandai
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "recover_test: FAIL: $*"; }
if [ ! -d "$bd/dataset-2-styles" ]; then
  echo "recover_test: skipped (no Bandai Namco clips under $bd)"
  echo "recover_test: 0 passed, 0 failed, 1 skipped"
  exit 0
fi
w=$b/recover_test
rm -rf "$w"; mkdir -p "$w" || exit 1
T=$bd/dataset-2/dataset-2_walk_normal_001.bvh
DB="$(ls $bd/dataset-2-active/dataset-2_walk_active_0*.bvh $bd/dataset-2-styles/dataset-2_walk_feminine_0*.bvh $bd/dataset-2-styles/dataset-2_walk_youthful_0*.bvh)"
H=UpperLeg_L,UpperLeg_R

# the columns of the hidden joints' rotation channels (1-based), from the hierarchy
cols=$(awk -v hid="$H" 'BEGIN { n = split(hid, h, ","); for (i = 1; i <= n; i++) want[h[i]] = 1 }
  /^MOTION/ { exit }
  { for (i = 1; i <= NF; i++) {
      if ($i == "ROOT" || $i == "JOINT") { pend = $(i + 1); break }
      if ($i == "End") { pend = "_end"; break }
      if ($i == "{") { d++; name[d] = pend; hidden[d] = hidden[d - 1] || (pend in want); }
      if ($i == "}") d--
      if ($i == "CHANNELS") { for (k = i + 2; k <= NF; k++) { col++; if (hidden[d] && $k ~ /rotation/) printf "%d,", col } break }
    } }' "$T")
[ -n "$cols" ] && ok || bad "no hidden columns found"

for m in eigen match; do
  if "$inv" recover "$T" --database $DB --hidden $H -o "$w/$m.bvh" --method $m --confidence "$w/$m.conf" 2>"$w/$m.err"; then ok; else bad "$m: exit $? $(cat "$w/$m.err")"; continue; fi
  hl=$(grep -n '^Frame Time' "$T" | cut -d: -f1)
  if [ "$(head -n "$hl" "$T" | cksum)" = "$(head -n "$hl" "$w/$m.bvh" | cksum)" ] && \
     [ "$(wc -l < "$T")" = "$(wc -l < "$w/$m.bvh")" ]; then ok; else bad "$m: hierarchy or line count differs"; fi
  # every value outside the hidden rotation columns is the same text; the hidden ones changed somewhere
  r=$(tail -n +$((hl + 1)) "$T" | paste -d'\n' - /dev/null | awk -v cols="$cols" -v out="$w/$m.bvh" -v hl="$hl" '
    BEGIN { n = split(cols, c, ","); for (i = 1; i <= n; i++) if (c[i] != "") hc[c[i]] = 1
            for (i = 0; i < hl; i++) getline junk < out }
    NF { getline o < out; split(o, ov, /[ \t\r]+/); m = split($0, iv, /[ \t\r]+/)
         for (i = 1; i <= m; i++) { if (i in hc) { if (iv[i] != ov[i]) changed++ } else if (iv[i] != ov[i]) same_bad++ } }
    END { printf "%d %d\n", same_bad + 0, changed + 0 }')
  set -- $r
  [ "$1" = 0 ] && ok || bad "$m: $1 values outside the hidden rotations differ"
  [ "$2" -gt 0 ] && ok || bad "$m: no hidden rotation changed"
  nf=$(awk '/^Frames:/ { print $2 }' "$T")
  [ "$(awk 'NF == 2 && $1 == NR - 1 && $2 > 0' "$w/$m.conf" | wc -l)" = "$nf" ] && ok || bad "$m: --confidence lines"
done
"$inv" recover "$T" --database $DB --hidden $H -o "$w/mean.bvh" --method mean 2>/dev/null && ok || bad "mean: exit"
em=$("$ev" "$T" "$w/mean.bvh" $H | awk '{ print $2 }')
for m in eigen match; do
  e=$("$ev" "$T" "$w/$m.bvh" $H | awk '{ print $2 }')
  echo "recover_test: walk, legs hidden: $m error $e% of height, the mean pose's $em%"
  awk -v e="$e" -v z="$em" 'BEGIN { exit !(e > 0 && e < 0.8 * z) }' && ok || bad "$m: error $e not below 0.8 x the mean pose's $em"
done
# --ground: a standing wave's legs (feet planted, the pelvis swaying) from
# the other styles' waves: below match's error and 0.85 x the mean pose's,
# the jitter within 1.5x the truth's (2.52%, 0.66x; match without it 3.45%,
# 7.2x; the mean pose 3.09%)
TS=$bd/dataset-2/dataset-2_wave-both-hands_normal_001.bvh
DBS="$(ls $bd/dataset-2-active/dataset-2_wave-both-hands_active_0*.bvh $bd/dataset-2-styles/dataset-2_wave-both-hands_feminine_0*.bvh $bd/dataset-2-styles/dataset-2_wave-both-hands_youthful_0*.bvh)"
"$inv" recover "$TS" --database $DBS --hidden $H -o "$w/ground.bvh" --method match --ground 2>"$w/ground.err" && ok || bad "ground: exit $(cat "$w/ground.err")"
"$inv" recover "$TS" --database $DBS --hidden $H -o "$w/ground_mean.bvh" --method mean 2>/dev/null && ok || bad "ground mean: exit"
set -- $("$ev" "$TS" "$w/ground.bvh" $H | awk '{ print $2, $10 }') $("$ev" "$TS" "$w/ground_mean.bvh" $H | awk '{ print $2 }')
echo "recover_test: wave, legs hidden: match --ground error $1% of height, jitter ${2}x the truth's, the mean pose's $3%"
"$inv" recover "$TS" --database $DBS --hidden $H -o "$w/ground_match.bvh" --method match 2>/dev/null && ok || bad "ground match: exit"
em=$("$ev" "$TS" "$w/ground_match.bvh" $H | awk '{ print $2 }')
awk -v e="$1" -v j="$2" -v z="$3" -v m="$em" 'BEGIN { exit !(e > 0 && e < m && e < 0.85 * z && j > 0 && j < 1.5) }' && ok || bad "ground: error $1 (match $em, mean pose $3), jitter $2"
hl=$(grep -n '^Frame Time' "$TS" | cut -d: -f1)
[ "$(head -n "$hl" "$TS" | cksum)" = "$(head -n "$hl" "$w/ground.bvh" | cksum)" ] && [ "$(wc -l < "$TS")" = "$(wc -l < "$w/ground.bvh")" ] && ok || bad "ground: hierarchy or line count differs"
# the clip itself in the database: match without smoothing gives it back
"$inv" recover "$T" --database "$T" --hidden $H -o "$w/self.bvh" --method match --smooth 0 2>/dev/null && ok || bad "self: exit"
e=$("$ev" "$T" "$w/self.bvh" $H | awk '{ print $2 }')
awk -v e="$e" 'BEGIN { exit !(e < 0.01) }' && ok || bad "self: error $e% (the clip is in the database)"
# the float build (the oracle) agrees
if [ -x "$b/invanim_float" ]; then
  for m in eigen match; do
    "$b/invanim_float" recover "$T" --database $DB --hidden $H -o "$w/${m}_f.bvh" --method $m 2>/dev/null && ok || bad "float $m: exit"
    d=$("$ev" "$w/${m}_f.bvh" "$w/$m.bvh" $H | awk '{ print $2 }')
    awk -v d="$d" 'BEGIN { exit !(d < 0.05) }' && ok || bad "float $m: fixed and float differ by $d% of height"
  done
  "$b/invanim_float" recover "$TS" --database $DBS --hidden $H -o "$w/ground_f.bvh" --method match --ground 2>/dev/null && ok || bad "float ground: exit"
  d=$("$ev" "$w/ground_f.bvh" "$w/ground.bvh" $H | awk '{ print $2 }')
  awk -v d="$d" 'BEGIN { exit !(d < 0.05) }' && ok || bad "float ground: fixed and float differ by $d% of height"
fi
echo "recover_test: $pass passed, $fail failed"
[ $fail = 0 ]
