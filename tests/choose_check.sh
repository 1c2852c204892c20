# shellcheck shell=sh disable=SC2154
# tests/choose_check.sh - sourced by the benches: choose the check model
# (`classify --check`, `watch --check`) on training data alone.
#
# choose_check LIST RULE  (needs $inv, $tmp)
#   LIST: a file of `FILE LABEL GROUP` lines, the training clips only (the
#   groups: one person's trials, one style's takes).  Inner folds leave one
#   GROUP out: each candidate check descriptor ($CHECK_CANDS, `_` for a
#   space) is learned `--box ... --reject margin:1` from the other groups,
#   and each left-out clip scored in it against every class, over that
#   class's margin: its own class (`own`, what the check must keep) and the
#   nearest other class (`other`, what the check must turn into `none` when
#   the namer gets it wrong).  The descriptor kept is the one with the
#   largest separation min(other) / max(own) over all the inner clips
#   (ties: the first, the fewest dimensions); its F by RULE:
#     mid    sqrt(max(own) * min(other)), the threshold midway (in ratio)
#     other  min(other): every inner wrong label rejected, nothing more
#   Prints, on stderr, a line per candidate saying what data it was scored
#   on; on stdout `OPTS|F|SEPARATION` (OPTS with spaces).
CHECK_CANDS=${CHECK_CANDS:-"--axes_2 --axes_4 --axes_4_--magnitude_0 --axes_6_--magnitude_0 --axes_8_--magnitude_0"}
choose_check() {
  cc_list=$1; cc_rule=${2:-mid}; cc_best=""; cc_bs=-1; cc_bf=0
  cc_groups=$(awk '{ print $3 }' "$cc_list" | sort -u)
  for cc_c in $CHECK_CANDS; do
    cc_o=$(echo "$cc_c" | tr _ ' ')
    : > "$tmp/cc.scores"
    for cc_g in $cc_groups; do
      # shellcheck disable=SC2046,SC2086
      "$inv" learn -o "$tmp/cc.model" --box $cc_o --reject margin:1 $(awk -v g="$cc_g" '$3 != g { print $1 ":" $2 }' "$cc_list") 2>/dev/null || return 1
      cc_sp=$(sed -n 's/^spread //p' "$tmp/cc.model"); cc_cl=$(sed -n 's/^class //p' "$tmp/cc.model" | tr '\n' ' ')
      # shellcheck disable=SC2046
      "$inv" classify "$tmp/cc.model" $(awk -v g="$cc_g" '$3 == g { print $1 }' "$cc_list") --detail > "$tmp/cc.out" || return 1
      awk -v sp="$cc_sp" -v cl="$cc_cl" 'FNR == NR { lab[$1] = $2; next }
        { n = split(sp, m, " "); split(cl, k, " "); for (i = 1; i <= n; i++) mg[k[i]] = m[i]
          sc = ""; for (i = 2; i <= NF; i++) if ($i ~ /^scores=/) sc = substr($i, 8)
          q = split(sc, s, ","); w = 1e9; own = 1e9
          for (i = 1; i <= q; i++) { split(s[i], a, ":"); r = a[2] / mg[a[1]]; if (a[1] == lab[$1]) own = r; else if (r < w) w = r }
          print own, w }' "$cc_list" "$tmp/cc.out" >> "$tmp/cc.scores"
    done
    # shellcheck disable=SC2046
    set -- $(awk -v rule="$cc_rule" '{ if ($1 > o) o = $1; if (w == "" || $2 < w) w = $2 }
      END { printf "%.4f %.4f %.4f %.4f\n", o, w, w / o, (rule == "other") ? w : sqrt(o * w) }' "$tmp/cc.scores")
    echo "      inner folds (leave one of $(echo $cc_groups | tr ' ' ,) out, $(wc -l < "$cc_list") clips): check $cc_o: own max $1, other min $2, separation $3, F ($cc_rule) $4" >&2
    if awk -v a="$3" -v b="$cc_bs" 'BEGIN { exit !(a > b) }'; then cc_bs=$3; cc_best="$cc_o"; cc_bf=$4; fi
  done
  echo "$cc_best|$cc_bf|$cc_bs"
}

# The body model's renders (Bandai Namco's six hand actions in four styles,
# dataset-1's seven actions with no counterpart), for choosing the check
# where no test data may inform it.  render_styles DIR (needs $inv, $data):
# DIR/v/*.y4m the hand actions, DIR/n/*.y4m the other actions; a camera in
# front of the performer's first frame, 2 m away at 1.2 m height, f 300 px,
# 320x240, textured, sensor noise sigma 2.
rs_files() {
  rs_D="$data/mocap/bandai"
  case $1 in
    normal) ls "$rs_D"/dataset-2/*.bvh;;
    active) ls "$rs_D"/dataset-2-active/*.bvh;;
    *) ls "$rs_D"/dataset-2-styles/*_"$1"_*.bvh;;
  esac
}
rs_label() { basename "$1" | sed 's/dataset-[12]_//; s/_[a-z]*_00[0-9]\..*$//'; }
rs_style() { basename "$1" | sed 's/.*_\([a-z]*\)_00[0-9]\..*$/\1/'; }
rs_cam() {
  "$inv" fk "$1" | awk '$1 != 0 { exit } $2 == "Hips" { hx = $3; hz = $5 } $2 == "Shoulder_L" { lx = $3; lz = $5 } $2 == "Shoulder_R" { rx = $3; rz = $5 }
    END { fx = -(lz - rz); fz = lx - rx; l = sqrt(fx * fx + fz * fz); fx /= l; fz /= l
          printf "300,160,120,320,240:%.1f,120,%.1f:%.1f,120,%.1f", hx + 200 * fx, hz + 200 * fz, hx, hz }'
}
rs_render() { "$inv" render "$1" --camera "$(rs_cam "$1")" --textured --noise 2 -o "$2" || { echo "render $1 failed" >&2; return 1; }; }
rs_have() { [ -d "$data/mocap/bandai/dataset-2" ] && [ -d "$data/mocap/bandai/dataset-2-active" ] && [ -d "$data/mocap/bandai/dataset-2-styles" ]; }
render_styles() {
  mkdir -p "$1/v" "$1/n" || return 1
  for rs_s in normal active feminine youthful; do
    for rs_f in $(rs_files "$rs_s" | grep -E 'raise-up|wave'); do rs_render "$rs_f" "$1/v/$(basename "$rs_f" .bvh).y4m" || return 1; done
  done
  for rs_u in bow call guide kick punch slash walk-back; do
    rs_f="$data/mocap/bandai/dataset-1/dataset-1_${rs_u}_normal_001.bvh"; rs_render "$rs_f" "$1/n/$(basename "$rs_f" .bvh).y4m" || return 1
  done
}

# check_scores_renders DIR: each candidate check model ($CHECK_CANDS)
# learned `--box ... --reject margin:1` from the 18 normal-style renders,
# every other render scored in it: `STYLE LABEL OWN OTHER` lines in
# $tmp/cs.CANDIDATE (with $CS_EXTRA, more FILE:LABEL arguments learned
# too, such as warped takes of the normal style; OWN: the score for its own class over that class's
# margin, -1 for the actions with no counterpart, style `none`; OTHER: the
# nearest other class's).  A render with no motion found is left out.
check_scores_renders() {
  for cs_c in $CHECK_CANDS; do
    cs_o=$(echo "$cs_c" | tr _ ' ')
    # shellcheck disable=SC2046,SC2086
    "$inv" learn -o "$tmp/cs.model" --box $cs_o --reject margin:1 $(for f in "$1"/v/*_normal_*.y4m; do echo "$f:$(rs_label "$f")"; done) $CS_EXTRA 2>/dev/null || return 1
    cs_sp=$(sed -n 's/^spread //p' "$tmp/cs.model"); cs_cl=$(sed -n 's/^class //p' "$tmp/cs.model" | tr '\n' ' ')
    for cs_f in "$1"/v/*.y4m "$1"/n/*.y4m; do
      case $cs_f in *_normal_*.y4m) [ "${cs_f%/n/*}" = "$cs_f" ] && continue;; esac
      cs_t=$(rs_label "$cs_f"); cs_st=$(rs_style "$cs_f"); case $cs_f in */n/*) cs_t=-; cs_st=none;; esac
      "$inv" classify "$tmp/cs.model" "$cs_f" --detail 2>/dev/null | awk -v t="$cs_t" -v st="$cs_st" -v sp="$cs_sp" -v cl="$cs_cl" '
        { n = split(sp, m, " "); split(cl, k, " "); for (i = 1; i <= n; i++) mg[k[i]] = m[i]
          sc = ""; for (i = 2; i <= NF; i++) if ($i ~ /^scores=/) sc = substr($i, 8)
          q = split(sc, s, ","); w = 1e9; own = -1
          for (i = 1; i <= q; i++) { split(s[i], a, ":"); r = a[2] / mg[a[1]]; if (a[1] == t) own = r; else if (r < w) w = r }
          printf "%s %s %.4f %.4f\n", st, t, own, w }'
    done > "$tmp/cs.$cs_c"
  done
}

# choose_check_renders EXCLUDE: the check chosen on the renders, the style
# EXCLUDE (or `-`) left out: for each candidate, F is the smallest
# threshold keeping 95% of the other styles' renders (their own class's
# score, the rule the pose benches nest); kept is the candidate that
# accepts the fewest of the seven other actions at its F, then the one
# whose nearest other action lies farthest past F (ratio).  Prints a line
# per candidate on stderr saying which data it was scored on; on stdout
# `OPTS|F|UNKNOWNS_ACCEPTED|MARGIN`.
choose_check_renders() {
  cr_x=$1; cr_best=""; cr_bu=99; cr_bm=-1; cr_bf=0
  cr_on=$(for s in active feminine youthful; do [ "$s" = "$cr_x" ] || printf '%s ' "$s"; done | sed 's/ $//; s/ /+/g')
  for cr_c in $CHECK_CANDS; do
    cr_o=$(echo "$cr_c" | tr _ ' ')
    # shellcheck disable=SC2046
    set -- $(awk -v x="$cr_x" '$1 != "none" && $1 != x { print $3 }' "$tmp/cs.$cr_c" | sort -g | awk '{ v[NR] = $1 } END { k = int((95 * NR + 99) / 100); printf "%s %d\n", v[k], NR }')
    cr_f=$1; cr_n=$2
    # shellcheck disable=SC2046
    set -- $(awk -v F="$cr_f" '$1 == "none" { n++; if ($4 <= F) u++; if (m == "" || $4 < m) m = $4 } END { printf "%d %.4f %d\n", u, m / F, n }' "$tmp/cs.$cr_c")
    echo "      renders (normal -> $cr_on, and $3 other actions): check $cr_o: F95 $cr_f of $cr_n clips, other actions accepted $1, nearest at ${2}F" >&2
    if [ "$1" -lt "$cr_bu" ] || { [ "$1" -eq "$cr_bu" ] && awk -v a="$2" -v b="$cr_bm" 'BEGIN { exit !(a > b) }'; }; then
      cr_bu=$1; cr_bm=$2; cr_best="$cr_o"; cr_bf=$cr_f
    fi
  done
  echo "$cr_best|$cr_bf|$cr_bu|$cr_bm"
}
