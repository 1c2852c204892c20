#!/bin/sh
# tests/bench_parse.sh - `make bench-parse`: recognition at the paper's
# scale (issue 5).  Usage: sh tests/bench_parse.sh BUILD_DIR PYTHON
#
# "About 30 kinds of temae, each about 200 primitive actions": 30 grammars
# from tests/tea_grammars.py (a temae is 20 procedures of about 10
# primitives from 18, some optional, some repeated; the temae share most
# procedures), a 200-segment lattice of one of them with 3 candidates per
# segment, recognised online by BUILD/bench_parse through the core API
# (every segment to every grammar, posteriors after each).  Two sets:
#   spread  the temae differ anywhere (most wrong ones die early)
#   late    they differ only from the 15th procedure on, so all 30 grammars
#           stay alive for most of the lattice: the costly case
# For each: the chart bytes and the winner (must be the true temae), the
# instructions of the parsing alone (callgrind --toggle-collect='run_parse*';
# skipped without valgrind) against the target of 150 M, the chart against
# 64 KiB.  Then NLTK's parsers against invanim's (tests/bench_nltk.py;
# skipped without nltk).  Exits non-zero when a winner is wrong or
# bench_parse fails; a missed target is reported as MISSED (a report, not a
# test).
b=${1:-build}
py=${2:-/usr/bin/python3}
here=$(dirname "$0")
if ! "$py" -c 'import random' >/dev/null 2>&1; then
  echo "bench-parse: skipped: no $py to generate the grammars"
  exit 0
fi
v() { if [ "$1" -le "$2" ]; then echo "met"; else echo "MISSED"; fi; }
status=0

scenario() { # NAME GENERATOR-ARGS...
  name=$1; shift
  tea="$b/tea_$name"
  "$py" "$here/tea_grammars.py" "$tea" --temae 30 --procedures 20 --segments 200 --candidates 3 "$@" || return 1
  truth=$(sed -n 's/^temae \([0-9]*\)$/\1/p' "$tea/truth.txt")
  truth=$(expr "$truth" + 0)
  grammars=$(ls "$tea"/temae*.pcfg | sort)
  segs=$(wc -l < "$tea/lattice.lat")
  echo "## bench-parse, $name: 30 temae grammars, $segs segments x 3 candidates, true temae $truth"
  "$b/bench_parse" "$tea/lattice.lat" $grammars --truth "$truth" > "$tea/bench_parse.out"
  rc=$?
  grep -v '^grammar ' "$tea/bench_parse.out"
  sed -n 's/^grammar \([^ ]*\) rules=\([0-9]*\) chart_bytes=[0-9]* peak_bytes=\([0-9]*\) items=[0-9]* alive_segments=\([0-9]*\).*posterior=\([^ ]*\).*/  \1: \2 compiled rules, peak chart \3 B, alive \4 segments, posterior \5/p' \
    "$tea/bench_parse.out" | sed -n '1,3p;$p'
  echo "  (first three and last grammar; every one in $tea/bench_parse.out)"
  [ $rc -eq 0 ] || { echo "bench-parse: FAIL: bench_parse exit $rc"; return 1; }
  # the float build of the same program: every grammar's numbers within 1e-4
  if [ -x "$b/bench_parse_float" ]; then
    "$b/bench_parse_float" "$tea/lattice.lat" $grammars --truth "$truth" > "$tea/bench_parse_float.out" 2>&1
    "$py" - "$tea/bench_parse.out" "$tea/bench_parse_float.out" <<'PY' || return 1
import sys
from decimal import Decimal
def vals(path):
    out = {}
    for line in open(path):
        if line.startswith("grammar "):
            kv = dict(t.split("=", 1) for t in line.split() if "=" in t)
            out[line.split()[1]] = kv
    return out
fx, fl = vals(sys.argv[1]), vals(sys.argv[2])
bad = 0
def num(t):
    if "*2^" in t:
        m, e = t.split("*2^")
        return Decimal(m) * Decimal(2) ** int(e)
    return Decimal(t)
for g in fx:
    for key in ("inside", "prefix", "posterior"):
        a, b = num(fx[g][key]), num(fl.get(g, {}).get(key, "-1"))
        if (a == 0) != (b == 0) or (b != 0 and abs(a - b) > Decimal("1e-4") * b):
            bad += 1
            print("bench-parse: FAIL: %s %s: fixed %s, float %s" % (g, key, fx[g][key], fl.get(g, {}).get(key)))
print("bench-parse: fixed against float build: %d of %d values within 1e-4" % (3 * len(fx) - bad, 3 * len(fx)))
sys.exit(1 if bad or len(fl) != len(fx) else 0)
PY
  fi
  peak_max=$(sed -n 's/.*max_grammar_peak_bytes=\([0-9]*\).*/\1/p' "$tea/bench_parse.out")
  peak_total=$(sed -n 's/.*peak_total_bytes=\([0-9]*\).*/\1/p' "$tea/bench_parse.out")
  echo "bench-parse, $name: full chart (Viterbi trees kept): largest grammar $peak_max B, all 30 together $peak_total B; target 65536 B: per grammar $(v "$peak_max" 65536), all together $(v "$peak_total" 65536)"
  # the online chart (ia_earley_init_online: what later segments need, no trees)
  "$b/bench_parse" "$tea/lattice.lat" $grammars --truth "$truth" --online > "$tea/bench_parse_online.out" || { echo "bench-parse: FAIL: bench_parse --online"; return 1; }
  omax=$(sed -n 's/.*max_grammar_peak_bytes=\([0-9]*\).*/\1/p' "$tea/bench_parse_online.out")
  ototal=$(sed -n 's/.*peak_total_bytes=\([0-9]*\).*/\1/p' "$tea/bench_parse_online.out")
  grep '^grammar ' "$tea/bench_parse.out" | sed 's/ chart_bytes=[0-9]* peak_bytes=[0-9]* items=[0-9]*//' > "$tea/full.num"
  grep '^grammar ' "$tea/bench_parse_online.out" | sed 's/ chart_bytes=[0-9]* peak_bytes=[0-9]* items=[0-9]*//' > "$tea/online.num"
  same=$(cmp -s "$tea/full.num" "$tea/online.num" && echo "the same numbers" || echo "DIFFERENT numbers")
  echo "bench-parse, $name: online chart: largest grammar $omax B, all 30 together $ototal B ($same as the full chart); target 65536 B: all together $(v "$ototal" 65536)"
  if command -v valgrind >/dev/null 2>&1; then
    ins=$(valgrind --tool=callgrind --toggle-collect='run_parse*' --callgrind-out-file=/dev/null \
          "$b/bench_parse" "$tea/lattice.lat" $grammars 2>&1 >/dev/null | sed -n 's/.*Collected : //p')
    if [ -n "$ins" ] && [ "$ins" -gt 0 ]; then
      echo "bench-parse, $name: callgrind: $ins instructions for the online recognition ($(( ins / segs )) per segment for 30 grammars, $(( ins / segs / 30 )) per grammar and segment); target 150000000: $(v "$ins" 150000000)"
    else
      echo "bench-parse, $name: callgrind: FAIL: no instructions collected in run_parse"
      return 1
    fi
    # one dump after every segment: the worst segment is what a real-time
    # recogniser must fit between two segments
    cg=$(mktemp -d "${TMPDIR:-/tmp}/ia_cg.XXXXXX")
    valgrind --tool=callgrind --collect-atstart=no --toggle-collect=parse_segment \
      --dump-after=parse_segment --callgrind-out-file="$cg/cg.out" \
      "$b/bench_parse" "$tea/lattice.lat" $grammars > /dev/null 2>&1
    per=$(for f in "$cg"/cg.out.*; do sed -n 's/^summary: //p' "$f"; done | sort -n |
          awk '{a[NR]=$1} END {if (NR) printf "min %d, median %d, max %d over %d segments", a[1], a[int((NR+1)/2)], a[NR], NR}')
    rm -rf "$cg"
    echo "bench-parse, $name: callgrind per segment (30 grammars and the posteriors): ${per:-no per-segment dumps (parse_segment renamed by the compiler?)}"
  else
    echo "bench-parse, $name: callgrind skipped: valgrind not installed"
  fi
  echo
}

scenario spread || status=1
scenario late --vary-from 14 || status=1

if "$py" -c 'import nltk' >/dev/null 2>&1; then
  echo "## bench-parse: NLTK against invanim (one grammar, one string; epsilon-free temae)"
  "$py" "$here/bench_nltk.py" "$b" || status=1
else
  echo "bench-parse: NLTK comparison skipped: $py cannot import nltk"
fi
exit $status
