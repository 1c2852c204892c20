#!/bin/sh
# make demo: the README's first command.  Usage: examples/demo.sh BUILD_DIR
b=${1:-build}
"$b/invanim" demo -o "$b/demo_tracks.ppm" || exit 1
echo "demo: view $b/demo_tracks.ppm (any image viewer; ffmpeg -i $b/demo_tracks.ppm demo.png converts it)"
