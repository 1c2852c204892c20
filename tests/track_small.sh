#!/bin/sh
# The small bench-track case for make test: a real Bandai walk (25 frames,
# keyframes every 12) rendered, tracked with and without drift correction,
# and judged against the truth by eval_track (tests/bench_track.sh --small:
# tracked must beat the keyframes alone, correction must cut the
# interval-end error).  Prints the N passed, N failed line run.sh reads.
b=${IA_BUILD:-build}
out=$(sh tests/bench_track.sh "$b" --small 2>&1); rc=$?
printf '%s\n' "$out"
if printf '%s\n' "$out" | grep -q "skipped"; then
  echo "track_small: 0 passed, 0 failed, 1 skipped"; exit 0
fi
if [ $rc -eq 0 ]; then echo "track_small: 1 passed, 0 failed"; exit 0; fi
echo "track_small: 0 passed, 1 failed"; exit 1
