#!/usr/bin/env bash
# Renders real meshes with clshade and with the independent OpenGL renderer (llvmpipe),
# and prints how the images agree, per mesh and mode.
#   bash bench/glref/agreement.sh BUILD_DIR MESH_DIR [OUT_DIR] [WxH]
# e.g. bash bench/glref/agreement.sh build ../shared/meshes /tmp/agreement 1920x1080
# When MESH_DIR has spot.obj and spot_texture.png, the textured cow follows: modulate
# (linear, nearest), replace, a second map (multiply, add) and the discarding mask, the
# second map and the mask being the repository's meshes/spot_mask.png.
set -euo pipefail
build=$(realpath "$1"); meshes=$(realpath "$2"); out=${3:-/tmp/clshade-agreement}; size=${4:-1920x1080}
mkdir -p "$out"
w=${size%x*}; h=${size#*x}
for mesh in "$meshes"/*.obj; do
  name=$(basename "$mesh" .obj)
  for mode in pixel vertex; do
    scene="$out/$name-$mode.json"
    cat > "$scene" <<JSON
{
  "image": {"width": $w, "height": $h, "background": [0, 0, 0, 1]},
  "lights": [{"position": [0.6, 0.8, 1.0, 1], "space": "view", "ambient": [0.1, 0.1, 0.1, 0],
              "diffuse": [1, 0.95, 0.9, 0], "specular": [1, 1, 1, 0], "attenuation": [1, 0.1, 0.05]},
             {"position": [-1, 0.3, 0.5, 0], "space": "view", "ambient": [0, 0, 0, 0],
              "diffuse": [0.2, 0.25, 0.4, 0], "specular": [0.3, 0.3, 0.3, 0]}],
  "materials": [{"name": "clay", "Ke": [0, 0, 0, 1], "Ka": [0.3, 0.25, 0.2, 0], "Kd": [0.8, 0.55, 0.35, 0],
                 "Ks": [0.5, 0.5, 0.5, 0], "shininess": 32}],
  "objects": [{"mesh": "$mesh", "material": "clay"}],
  "shading": {"mode": "$mode"}
}
JSON
    if ! "$build/host/clshade" render "$scene" -o "$out/$name-$mode.clshade.png" > "$out/$name-$mode.log" 2>&1; then
      echo "$name $mode: clshade failed: $(tail -1 "$out/$name-$mode.log")"; continue
    fi
    "$build/bench/glref/clshade-glref" "$scene" --mode "$mode" -o "$out/$name-$mode.gl.png" > /dev/null 2>&1
    echo "$name $mode: $("$build/bench/glref/clshade-imgdiff" "$out/$name-$mode.gl.png" "$out/$name-$mode.clshade.png")"
  done
done

# The textured cow: the camera and light of meshes/spot_textured.json, on a transparent
# background so that a texel lit to black still counts as covered.
[[ -f "$meshes/spot.obj" && -f "$meshes/spot_texture.png" ]] || exit 0
mask=$(realpath "$(dirname "$0")/../../meshes/spot_mask.png")
texture="\"base_map\": \"$meshes/spot_texture.png\""
declare -A cases=(
  [modulate-linear]="$texture"
  [modulate-nearest]="$texture, \"filter\": \"nearest\""
  [replace]="$texture, \"texture_mode\": \"replace\""
  [second-multiply]="$texture, \"second_map\": \"$mask\", \"combine\": \"multiply\""
  [second-add]="$texture, \"second_map\": \"$mask\", \"combine\": \"add\""
  [masked]="$texture, \"mask_map\": \"$mask\", \"mask_threshold\": 0.5"
)
for case in modulate-linear modulate-nearest replace second-multiply second-add masked; do
  for mode in pixel vertex; do
    stem="$out/spot-$case-$mode"
    cat > "$stem.json" <<JSON
{
  "image": {"width": $w, "height": $h, "background": [0, 0, 0, 0]},
  "camera": {"eye": [2.2, 1.2, 2.8], "target": [0, 0.1, 0], "up": [0, 1, 0], "fovy_deg": 40, "near": 0.1, "far": 100},
  "lights": [{"position": [3, 4, 5, 1], "space": "world", "ambient": [0.15, 0.15, 0.15, 0],
              "diffuse": [1, 0.95, 0.9, 0], "specular": [0.6, 0.6, 0.6, 0], "attenuation": [1, 0.02, 0.01]}],
  "materials": [{"name": "spot", "Ke": [0, 0, 0, 1], "Ka": [1, 1, 1, 0], "Kd": [0.9, 0.9, 0.9, 0],
                 "Ks": [0.3, 0.3, 0.3, 0], "shininess": 32, ${cases[$case]}}],
  "objects": [{"mesh": "$meshes/spot.obj", "material": "spot", "transform": {"rotate": [0, 1, 0, 150]}}],
  "shading": {"mode": "$mode"}
}
JSON
    if ! "$build/host/clshade" render "$stem.json" -o "$stem.clshade.png" > "$stem.log" 2>&1; then
      echo "spot $case $mode: clshade failed: $(tail -1 "$stem.log")"; continue
    fi
    if ! "$build/bench/glref/clshade-glref" "$stem.json" --mode "$mode" -o "$stem.gl.png" > "$stem.gl.log" 2>&1; then
      echo "spot $case $mode: clshade-glref failed: $(tail -1 "$stem.gl.log")"; continue
    fi
    echo "spot $case $mode: $("$build/bench/glref/clshade-imgdiff" --background 0,0,0,0 "$stem.gl.png" "$stem.clshade.png")"
  done
done
