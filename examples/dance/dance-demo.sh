#!/bin/sh
# examples/dance/dance-demo.sh BUILD - make dance-demo: learn how bodies move
# with music from 8 of the Tang 2018 dances, generate a dance for the ninth's
# music (DANCE_W_24, never learned), render it with invanim render and, when
# ffmpeg is there, write an MP4 with the music under the rendered avatar.
# Outputs in BUILD/dance-demo/.  Skipped (exit 0) without ../shared/data.
b=${1:-build}
inv="$b/invanim"
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$(dirname "$here")")
tang=${IA_DATA:-$root/../shared/data}/audio-motion/tang2018
out="$b/dance-demo"
if [ ! -d "$tang/DANCE_W_24" ]; then echo "dance-demo: skipped (no $tang)"; exit 0; fi
mkdir -p "$out" || exit 1
clips=""
for d in DANCE_W_1 DANCE_W_3 DANCE_W_4 DANCE_W_5 DANCE_W_6 DANCE_R_2 DANCE_C_2 DANCE_T_5; do
  [ -s "$out/$d.bvh" ] || "$here/tang-to-bvh" "$tang/$d" "$out/$d.bvh" --invanim "$inv" > /dev/null || exit 1
  clips="$clips $out/$d.bvh:$tang/$d/dance_mono16k.wav"
done
# the full model (m = 2, n = 2, the onset and beat phase as inputs, fitted for
# generation: the drive form; dance's default innovation for it)
"$inv" learn-sound -o "$out/full.model" $clips --motion-order 2 --drive --beat || exit 1
"$inv" dance "$out/full.model" "$tang/DANCE_W_24/dance_mono16k.wav" -o "$out/W_24_generated.bvh" || exit 1
# a camera about 3 bodies in front of the hips' mean position (the root's
# horizontal position is held at the learned mean), looking at them
cam=$(awk '/^Frame Time/ {on = 1; next} on {x += $1; y += $2; z += $3; n++}
  END {printf "300,160,120,320,240:%.1f,%.1f,%.1f:%.1f,%.1f,%.1f", x/n, y/n, z/n + 450, x/n, y/n, z/n}' "$out/W_24_generated.bvh")
"$inv" render "$out/W_24_generated.bvh" --camera "$cam" \
  -o "$out/W_24_generated.y4m" || exit 1
echo "dance-demo: $out/W_24_generated.bvh (the generated dance), $out/W_24_generated.y4m (rendered)"
if command -v ffmpeg > /dev/null 2>&1; then
  ffmpeg -loglevel error -y -i "$out/W_24_generated.y4m" -i "$tang/DANCE_W_24/dance_mono16k.wav" \
    -c:v libx264 -pix_fmt yuv420p -c:a aac -shortest "$out/W_24_generated.mp4" || exit 1
  echo "dance-demo: $out/W_24_generated.mp4 (the rendered dance with its music)"
else
  echo "dance-demo: MP4 skipped (no ffmpeg)"
fi
