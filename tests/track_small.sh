#!/bin/sh
# The small bench-track case for make test: a real Bandai walk (25 frames,
# keyframes every 12) rendered, tracked with and without drift correction,
# and judged against the truth by eval_track (tests/bench_track.sh --small:
# tracked must beat the keyframes alone, correction must cut the
# interval-end error).  Then a slow held-out clip (bench_track.sh --slow's
# raise-up-right-hand_feminine_002, 69 frames): the tracked mean at most the
# keyframes alone + 0.5% of body height (the guarantee), and + 0.1 (the
# keyframe check's effect: 0.209% against 0.207%; without the check it was
# 0.489%).  Prints the N passed, N failed line run.sh reads.
b=${IA_BUILD:-build}
out=$(sh tests/bench_track.sh "$b" --small 2>&1); rc=$?
printf '%s\n' "$out"
if printf '%s\n' "$out" | grep -q "skipped"; then
  echo "track_small: 0 passed, 0 failed, 2 skipped"; exit 0
fi
pass=0 fail=0
if [ $rc -eq 0 ]; then pass=$((pass + 1)); else fail=$((fail + 1)); fi
slow=raise-up-right-hand_feminine_002
for lim in 0.5 0.1; do
  out=$(IA_BENCH_CLIPS=$slow IA_BENCH_SLOW_LIMIT=$lim sh tests/bench_track.sh "$b" --slow 2>&1); rc=$?
  printf '%s\n' "$out" | grep "^bench-track-slow: $slow"
  if [ $rc -eq 0 ] && printf '%s\n' "$out" | grep -q "^bench-track-slow: $slow (held): PASS"; then
    pass=$((pass + 1))
  else
    printf '%s\n' "$out" | tail -5; fail=$((fail + 1))
  fi
done
echo "track_small: $pass passed, $fail failed"
[ $fail -eq 0 ]
