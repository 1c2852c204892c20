#!/bin/sh
# The motion-database prior's cost (make bench-fit): callgrind's
# instructions per call of ia_pose_prior_rotations (the prior's whole work
# at one evaluation of the fit's cost, or one Gauss-Newton step of the
# tracker) on a 1,000-sample database (Bandai walks, 27 nodes), eigen and
# nearest; inclusive of the pose vector, the target and its rotations.
# Skipped without valgrind or ../shared/data.
b=${1:-build}
t=$b/tests/test_fit_prior
if ! command -v valgrind >/dev/null 2>&1; then echo "prior cost: skipped (no valgrind)"; exit 0; fi
for mode in eigen nearest; do
  out=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null --toggle-collect=ia_pose_prior_rotations \
        "$t" --cost 100 --mode $mode 2>&1)
  line=$(printf '%s\n' "$out" | grep '^prior cost:')
  [ -n "$line" ] || { echo "prior cost: skipped (../shared/data absent?)"; exit 0; }
  ir=$(printf '%s\n' "$out" | sed -n 's/.*Collected : *\([0-9]*\).*/\1/p')
  echo "$line: $((ir / 100)) instructions per call (callgrind)"
done
