#!/bin/sh
# tests/pcfg_ref.sh - `make test`'s run of tests/pcfg_ref.py: invanim parse
# (fixed and float builds) against exact references and NLTK.  IA_BUILD
# names the build directory, PYTHON the interpreter with nltk (Debian's
# /usr/bin/python3 by default); skips cleanly when it cannot import nltk.
b=${IA_BUILD:-build}
py=${PYTHON:-/usr/bin/python3}
here=$(dirname "$0")
if ! "$py" -c 'import nltk, numpy' >/dev/null 2>&1; then
  echo "pcfg_ref: skipped: $py cannot import nltk and numpy (python3-nltk)"
  echo "pcfg_ref: 0 passed, 0 failed, 1 skipped"
  exit 0
fi
exec "$py" "$here/pcfg_ref.py" --invanim "$b/invanim" --float "$b/invanim_float" ${PCFG_REF_ARGS:-}
