#!/bin/sh
# The textured asset of the texture-loading benchmark: 6 materials sampling 23 PNG textures
# of 1024x1024 (blurred noise, about 2 MB each, generated with oiiotool from
# openimageio-tools), on six copies of the shipped cow, and the time a render of it takes
# as a whole process.
#
#   sh bench/texture_asset.sh CLSHADE [DIR] [RUNS]
#
# DIR (default /tmp/clshade-texture-asset) keeps the generated files between runs. Prints
# the median over RUNS (default 5) renders at 1280x720 of the process's wall time, the
# `textures` stage and the peak resident memory, after one render that warms the caches.
set -eu
CLSHADE=${1:?usage: sh bench/texture_asset.sh CLSHADE [DIR] [RUNS]}
DIR=${2:-/tmp/clshade-texture-asset}
RUNS=${3:-5}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$DIR"

texture() { # texture NAME SEED
  [ -f "$DIR/$1.png" ] || oiiotool --pattern "noise:type=uniform:min=0:max=1:seed=$2" 1024x1024 3 --blur 5x5 \
    -d uint8 -o "$DIR/$1.png"
}
materials=""
objects=""
seed=1
for m in 0 1 2 3 4 5; do
  texture "base$m" $seed; seed=$((seed + 1))
  texture "second$m" $seed; seed=$((seed + 1))
  texture "normal$m" $seed; seed=$((seed + 1))
  fields="\"base_map\": \"base$m.png\", \"second_map\": \"second$m.png\", \"normal_map\": \"normal$m.png\", \"mapping\": \"normal\""
  if [ $m -lt 5 ]; then # 23 textures: the last material has no height map
    texture "height$m" $seed; seed=$((seed + 1))
    fields="\"base_map\": \"base$m.png\", \"second_map\": \"second$m.png\", \"normal_map\": \"normal$m.png\", \"height_map\": \"height$m.png\", \"mapping\": \"parallax\""
  fi
  materials="$materials${materials:+, }{\"name\": \"m$m\", $fields}"
  objects="$objects${objects:+, }{\"mesh\": \"$ROOT/meshes/spot.obj\", \"material\": \"m$m\", \"transform\": {\"translate\": [$((m % 3 * 2 - 2)), $((m / 3 * 2 - 1)), 0]}}"
done
cat >"$DIR/scene.json" <<JSON
{"image": {"width": 1280, "height": 720},
 "camera": {"eye": [0, 0, 7], "target": [0, 0, 0], "up": [0, 1, 0], "fovy_deg": 50, "near": 0.1, "far": 100},
 "materials": [$materials],
 "objects": [$objects]}
JSON

median() { sort -n | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}'; }
"$CLSHADE" render "$DIR/scene.json" -o "$DIR/out.png" >/dev/null # warms PoCL's and clshade's caches
: >"$DIR/wall.txt"; : >"$DIR/textures.txt"; : >"$DIR/rss.txt"
i=0
while [ $i -lt "$RUNS" ]; do
  /usr/bin/time -f "%e %M" -o "$DIR/time.txt" "$CLSHADE" render "$DIR/scene.json" -o "$DIR/out.png" \
    --stats "$DIR/stats.json" >/dev/null
  awk '{print $1 * 1000 >> "'"$DIR/wall.txt"'"; print $2 / 1024 >> "'"$DIR/rss.txt"'"}' "$DIR/time.txt"
  jq .stages.textures "$DIR/stats.json" >>"$DIR/textures.txt"
  i=$((i + 1))
done
printf 'texture asset (23 PNGs of 1024x1024, 6 materials), 1280x720, median of %d warm renders:\n' "$RUNS"
printf '  whole process  %8.0f ms\n' "$(median <"$DIR/wall.txt")"
printf '  textures stage %8.0f ms\n' "$(median <"$DIR/textures.txt")"
printf '  peak memory    %8.0f MB\n' "$(median <"$DIR/rss.txt")"
