#!/bin/sh
# The small bench-medium case for make test (tests/medium_shot.sh --small):
# one held-out Bandai walk (youthful_002) filmed from the hips up, its
# keyframes fitted from the joints in the image, tracked, its legs
# recovered by match from the other styles' walks with the feet on the
# ground.  Fails when a step fails, a knee or foot is in the image, or the
# legs are off by more than IA_MEDIUM_LIMIT % of body height (default 5)
# or more than half the database's mean pose's error.  Prints the N passed, N failed line run.sh reads.
b=${IA_BUILD:-build}
out=$(sh tests/medium_shot.sh "$b" --small 2>&1); rc=$?
printf '%s\n' "$out"
if printf '%s\n' "$out" | grep -q "skipped"; then
  echo "medium_small: 0 passed, 0 failed, 1 skipped"; exit 0
fi
if [ $rc -eq 0 ]; then echo "medium_small: 1 passed, 0 failed"; else echo "medium_small: 0 passed, 1 failed"; exit 1; fi
