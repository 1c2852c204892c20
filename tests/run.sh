#!/bin/sh
# Run test binaries in order, show their lines, and close with the totals.
# Usage: tests/run.sh BUILD_DIR BIN...
b=$1; shift
mkdir -p "$b/oracle"
export IA_ORACLE_DIR="$b/oracle"
export IA_BUILD="$b"
pass=0; fail=0; skip=0; crashed=0
for t in "$@"; do
  out=$("$t" 2>"$b/oracle/$(basename "$t").stderr"); rc=$?
  last=$(printf '%s\n' "$out" | tail -n 1)
  cat "$b/oracle/$(basename "$t").stderr" >&2
  printf '%s\n' "$out"
  p=$(printf '%s\n' "$last" | sed -n 's/.* \([0-9][0-9]*\) passed.*/\1/p')
  f=$(printf '%s\n' "$last" | sed -n 's/.* \([0-9][0-9]*\) failed.*/\1/p')
  s=$(printf '%s\n' "$last" | sed -n 's/.* \([0-9][0-9]*\) skipped.*/\1/p')
  if [ -z "$p" ] || [ -z "$f" ]; then
    echo "$t: crashed or printed no summary (exit $rc)"; crashed=$((crashed+1)); fail=$((fail+1)); continue
  fi
  if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1; echo "$t: exit $rc"; fi
  pass=$((pass+p)); fail=$((fail+f)); skip=$((skip+${s:-0}))
done
if [ "$skip" -gt 0 ]; then
  echo "$pass passed, $fail failed, $skip skipped"
else
  echo "$pass passed, $fail failed"
fi
[ "$fail" -eq 0 ]
