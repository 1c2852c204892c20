#!/bin/sh
# examples/studio/build.sh OUT CLANG WASM_LD - build the studio into OUT:
# invanim.wasm (invanim.c itself, the wrappers of studio.c and the few libc
# functions of libc.c; clang --target=wasm32, wasm-ld, no C library, no
# Emscripten), studio.js, shots.js and index.html.  Skipped, exit 0, with a message
# when clang cannot target wasm32 or wasm-ld is missing.
set -eu
out=$1 clang=${2:-clang} wasmld=${3:-wasm-ld}
here=$(dirname "$0")
root=$here/../..
if ! command -v "$clang" >/dev/null 2>&1; then
  echo "studio: skipped: no $clang (Debian: apt-get install clang lld)"; exit 0
fi
if ! command -v "$wasmld" >/dev/null 2>&1; then
  echo "studio: skipped: no $wasmld (Debian: apt-get install lld)"; exit 0
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if ! echo 'int f(void){return 0;}' | "$clang" --target=wasm32 -nostdlib -ffreestanding -x c -c - -o "$tmp/probe.o" 2>/dev/null; then
  echo "studio: skipped: $clang has no wasm32 target"; exit 0
fi
mkdir -p "$out"
F="--target=wasm32 -nostdlib -ffreestanding -O2 -std=c99 -Wall -Wextra -Werror -I$root -isystem $here/include"
"$clang" $F -c "$root/invanim.c" -o "$tmp/invanim.o"
"$clang" $F -c "$here/studio.c" -o "$tmp/studio.o"
"$clang" $F -fno-builtin -c "$here/libc.c" -o "$tmp/libc.o"
# 1 MB of stack (the fit's solve keeps a few KB of locals); the arena
# grows the memory above it.
"$wasmld" --no-entry --strip-all -z stack-size=1048576 -o "$tmp/invanim.wasm" \
  "$tmp/studio.o" "$tmp/invanim.o" "$tmp/libc.o"
mv "$tmp/invanim.wasm" "$out/invanim.wasm"
cp "$here/studio.js" "$here/shots.js" "$here/index.html" "$out/"
echo "studio: $out/invanim.wasm $(wc -c < "$out/invanim.wasm") bytes, $out/studio.js, $out/shots.js, $out/index.html"
