#!/bin/sh
# examples/previs/run.sh [BUILD] - the example scene (scene.txt: one actor
# walks up to the other, who waves; six shots) through invanim previs into
# BUILD/previs/: the cut (scene.y4m, and scene.mp4 with ffmpeg), the
# storyboard (sheet.ppm, and sheet.png with ffmpeg), every frame's camera
# (cameras.txt) and the assessment (report.txt, also printed).  Skipped
# when ../shared/data (the Bandai Namco motions) is absent.  make previs.
b=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
if [ ! -f "$here/../../../shared/data/mocap/bandai/dataset-2/dataset-2_walk_normal_001.bvh" ]; then
    echo "previs: skipped (the example's motions are in ../shared/data/mocap/bandai, absent here)"
    exit 0
fi
out="$b/previs"
mkdir -p "$out" || exit 1
"$b/invanim" previs "$here/scene.txt" -o "$out/scene.y4m" --sheet "$out/sheet.ppm" \
    --cameras "$out/cameras.txt" --report "$out/report.txt" || exit 1
if command -v ffmpeg > /dev/null 2>&1; then
    ffmpeg -y -loglevel error -i "$out/scene.y4m" -pix_fmt yuv420p "$out/scene.mp4" &&
        ffmpeg -y -loglevel error -i "$out/sheet.ppm" "$out/sheet.png" &&
        echo "previs: $out/scene.mp4 and $out/sheet.png"
else
    echo "previs: $out/scene.y4m and $out/sheet.ppm (install ffmpeg for MP4 and PNG)"
fi
