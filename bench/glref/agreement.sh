#!/usr/bin/env bash
# Renders real meshes with clshade and with the independent OpenGL renderer (llvmpipe),
# and prints how the images agree, per mesh and mode.
#   bash bench/glref/agreement.sh BUILD_DIR MESH_DIR [OUT_DIR] [WxH]
# e.g. bash bench/glref/agreement.sh build ../shared/meshes /tmp/agreement 1920x1080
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
