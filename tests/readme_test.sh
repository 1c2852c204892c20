#!/bin/sh
# tests/readme_test.sh [README] - run every ```sh block of the README, in
# order, as one script (variables carry from block to block), in a fresh
# copy of the tree (the files git tracks, or the working tree's when this
# is not a git checkout) whose ../shared is this tree's ../shared: what a
# user gets from a fresh clone with ../shared beside it.  A block's line
# `make test` is not run here (make test is run on its own; running it
# inside would nest the whole suite); every other line is.  Blocks that use
# ffmpeg are skipped, with a message, when ffmpeg is not installed, and
# blocks that read ../shared/data when it is absent.  Prints the N passed,
# N failed line run.sh reads.
here=$(cd "$(dirname "$0")/.." && pwd)
readme=${1:-$here/README.md}
shared=${IA_SHARED:-$here/../shared}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ia_readme.XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/clone" || exit 1
if git -C "$here" rev-parse --git-dir > /dev/null 2>&1; then
  (cd "$here" && git ls-files -z | xargs -0 tar cf -) | (cd "$tmp/clone" && tar xf -) || exit 1
else
  (cd "$here" && tar cf - --exclude=./build .) | (cd "$tmp/clone" && tar xf -) || exit 1
fi
[ -d "$shared" ] && ln -s "$(cd "$shared" && pwd)" "$tmp/shared"
# the blocks, numbered: block N is $tmp/bN.sh
awk -v d="$tmp" '
  /^```sh[ \t]*$/ { n++; f = sprintf("%s/b%d.sh", d, n); inb = 1; printf "" > f; next }
  /^```/ && inb { inb = 0; close(f); next }
  inb { print >> f }
  END { print n + 0 > (d "/count") }' "$readme"
n=$(cat "$tmp/count")
pass=0; fail=0; skip=0
: > "$tmp/script.sh"
i=1
while [ "$i" -le "$n" ]; do
  b="$tmp/b$i.sh"
  first=$(grep -m1 -v '^[[:space:]]*$' "$b")
  if grep -q ffmpeg "$b" && ! command -v ffmpeg > /dev/null 2>&1; then
    echo "readme_test: block $i ($first): skipped: ffmpeg not installed"; skip=$((skip + 1))
  elif grep -q '\.\./shared/data' "$b" && [ ! -d "$shared/data" ]; then
    echo "readme_test: block $i ($first): skipped: no ../shared/data"; skip=$((skip + 1))
  else
    # run it after everything before it, in one shell: a failing line fails the block
    { echo "echo 'readme_test: block $i'"; echo "set -e"
      sed 's/^\([[:space:]]*\)make test\([[:space:]]*\(#.*\)\{0,1\}\)$/\1: make test, run on its own\2/' "$b"
      echo "set +e"; echo "echo 'readme_test: block $i: ok'"; } >> "$tmp/script.sh"
  fi
  i=$((i + 1))
done
out=$(cd "$tmp/clone" && sh -e "$tmp/script.sh" 2>&1); rc=$?
printf '%s\n' "$out" | sed 's/^/  /'
pass=$(printf '%s\n' "$out" | grep -c '^readme_test: block [0-9]*: ok$')
ran=$(grep -c '^set -e$' "$tmp/script.sh")
fail=$((ran - pass))
[ $rc -ne 0 ] && echo "readme_test: FAIL: a block failed (exit $rc); the last block started is the one"
echo "readme_test: $pass passed, $fail failed, $skip skipped"
[ "$fail" -eq 0 ]
