#!/bin/sh
# Run test binaries in order, show their lines, and close with the totals.
# Usage: tests/run.sh BUILD_DIR BIN...
# Each program's name is shown when it starts (a long one is not silent:
# its lines appear as it prints them) with its seconds when it ends; the
# whole run's seconds come just before the totals, which stay the last line.
b=$1; shift
mkdir -p "$b/oracle"
export IA_ORACLE_DIR="$b/oracle"
export IA_BUILD="$b"
pass=0; fail=0; skip=0; crashed=0
n=$#; k=0
t_all=$(date +%s)
for t in "$@"; do
  k=$((k+1))
  name=$(basename "$t")
  echo "run: [$k/$n] $t"
  t0=$(date +%s)
  # stdout as it comes (tee) and kept for the summary; stderr after it
  { "$t" 2>"$b/oracle/$name.stderr"; echo $? > "$b/oracle/$name.rc"; } | tee "$b/oracle/$name.stdout"
  rc=$(cat "$b/oracle/$name.rc" 2>/dev/null || echo 1)
  last=$(tail -n 1 "$b/oracle/$name.stdout")
  cat "$b/oracle/$name.stderr" >&2
  p=$(printf '%s\n' "$last" | sed -n 's/.* \([0-9][0-9]*\) passed.*/\1/p')
  f=$(printf '%s\n' "$last" | sed -n 's/.* \([0-9][0-9]*\) failed.*/\1/p')
  s=$(printf '%s\n' "$last" | sed -n 's/.* \([0-9][0-9]*\) skipped.*/\1/p')
  secs=$(( $(date +%s) - t0 ))
  if [ -z "$p" ] || [ -z "$f" ]; then
    echo "$t: crashed or printed no summary (exit $rc)"; crashed=$((crashed+1)); fail=$((fail+1)); continue
  fi
  if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1; echo "$t: exit $rc"; fi
  [ "$secs" -ge 5 ] && echo "run: $name took ${secs} s"
  pass=$((pass+p)); fail=$((fail+f)); skip=$((skip+${s:-0}))
done
echo "run: $n programs in $(( $(date +%s) - t_all )) s"
if [ "$skip" -gt 0 ]; then
  echo "$pass passed, $fail failed, $skip skipped"
else
  echo "$pass passed, $fail failed"
fi
[ "$fail" -eq 0 ]
