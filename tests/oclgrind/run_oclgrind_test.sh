#!/usr/bin/env bash
# The kernels on Oclgrind (docs/oclgrind.md), a simulated OpenCL device that checks every
# memory access, every use of an uninitialised value, data races between work-items and
# the use of the OpenCL API. Each case renders a tiny scene twice with the same clshade:
# on PoCL (the default device) and under
#
#   oclgrind --data-races --uninitialized --check-api clshade ...
#
# and fails when Oclgrind reports anything, when either run fails, when the run did not
# build the kernel variant the case is for (its --stats variant), or when an image of
# the Oclgrind run differs from PoCL's by more than 1/255 in any channel of any pixel
# (OpenImageIO's idiff). Every kernel builds with CLSHADE_KERNEL_WARNINGS=strict (-Werror
# and Clang's warning groups, host/opencl/device_options.h) on both devices.
#
#   tests/oclgrind/run_oclgrind_test.sh      CLSHADE_BUILD=build folder (default build/)
#
# The scenes are the repository's meshes and textures at 32x24 or less, a few written
# here from them, and the stress suite's edge-case G-buffer (tools/make_edge_gbuffer).
# CLSHADE_OCLGRIND_KEEP=1 keeps the temporary folder.
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=${CLSHADE_BUILD:-$ROOT/build}
CLSHADE=$BUILD/host/clshade
EDGE=$BUILD/tools/make_edge_gbuffer
M=$ROOT/meshes
START=$SECONDS

say() { echo "oclgrind test: $*"; }
failures=0
fail() {
  echo "oclgrind test: FAILED: $*" >&2
  failures=$((failures + 1))
}

for f in "$CLSHADE" "$EDGE"; do
  [ -x "$f" ] || { echo "oclgrind test: no $f (build it first: bash build.sh build)" >&2; exit 1; }
done
for tool in oclgrind idiff jq; do
  command -v "$tool" >/dev/null || { echo "oclgrind test: $tool not found (bash build.sh installs it)" >&2; exit 1; }
done

T=$(mktemp -d /tmp/clshade-oclgrind-test.XXXXXX)
cleanup() { [ "${CLSHADE_OCLGRIND_KEEP:-0}" = 1 ] && say "kept $T" || rm -rf "$T"; }
trap cleanup EXIT
export CLSHADE_KERNEL_WARNINGS=strict
# Every program is built from source in each run (no cached binaries: the builds, and their
# warnings, are part of what is checked); PoCL's own cache stays on.
export CLSHADE_CACHE_DIR=off

# ---- scenes written here from the repository's files ------------------------------------
light_point='{"position": [3, 4, 5, 1], "space": "world", "ambient": [0.1, 0.1, 0.1, 0],
              "diffuse": [1, 0.95, 0.9, 0], "specular": [1, 1, 1, 0], "attenuation": [1, 0.02, 0.01]}'
light_directional='{"position": [-1, 0.5, 1, 0], "diffuse": [0.25, 0.3, 0.45, 0.5], "specular": [0.2, 0.2, 0.3, 0.5]}'
camera_spot='"camera": {"eye": [2.2, 1.2, 2.8], "target": [0, 0.1, 0], "up": [0, 1, 0], "fovy_deg": 40}'

# Two lights of every kind, two materials (one with shininess 0, Ke and alpha terms),
# shading in world space, the textbook power.
cat >"$T/lights.json" <<EOF
{"image": {"width": 32, "height": 24, "background": [0.05, 0.05, 0.08, 1]}, $camera_spot,
 "lights": [$light_point, $light_directional],
 "materials": [{"name": "clay", "Ke": [0.05, 0, 0, 1], "Ka": [0.3, 0.25, 0.2, 0], "Kd": [0.85, 0.55, 0.35, 0.2],
                "Ks": [0.6, 0.6, 0.6, 0.1], "shininess": 48},
               {"name": "matte", "Kd": [0.2, 0.7, 0.3, 0], "Ks": [0.4, 0.4, 0.4, 0], "shininess": 0}],
 "objects": [{"mesh": "$M/spot.obj", "material": "clay", "transform": {"rotate": [0, 1, 0, 150]}},
             {"mesh": "$ROOT/tests/data/quad.obj", "material": "matte",
              "transform": {"translate": [-1.5, -0.75, -1], "scale": 3}}]}
EOF
jq '.shading = {"space": "world", "power": "naive"}' "$T/lights.json" >"$T/world_naive.json"

# 24 point lights with short ranges over a floor: per-tile light lists.
lights=$(for i in $(seq 0 23); do
  x=$(( (i % 6) - 3 )); z=$(( (i / 6) - 2 ))
  echo "{\"position\": [$x, 0.4, $z, 1], \"space\": \"world\", \"diffuse\": [0.$((i % 9 + 1)), 0.5, 0.4, 0],
         \"specular\": [0.3, 0.3, 0.3, 0], \"attenuation\": [1, 0.5, 1], \"range\": 1.2},"
done)
cat >"$T/many_lights.json" <<EOF
{"image": {"width": 32, "height": 24}, "camera": {"eye": [0, 4, 4], "target": [0, 0, 0], "up": [0, 1, 0], "fovy_deg": 60},
 "lights": [${lights%,}],
 "objects": [{"mesh": "$ROOT/tests/data/quad.obj",
              "transform": {"translate": [-4, 0, 3], "rotate": [1, 0, 0, -90], "scale": 7}}]}
EOF

# Textures: a second map added, clamped and nearest on one object; replace mode on another.
cat >"$T/textures.json" <<EOF
{"image": {"width": 32, "height": 24, "background": [0.05, 0.05, 0.08, 1]}, $camera_spot,
 "lights": [$light_point],
 "materials": [{"name": "two", "base_map": "$M/spot_texture.png", "second_map": "$M/bricks_mtl_colour.png",
                "combine": "add", "wrap": "clamp", "filter": "nearest"},
               {"name": "flat", "base_map": "$M/bricks_mtl_colour.png", "texture_mode": "replace"}],
 "objects": [{"mesh": "$M/spot.obj", "material": "two", "transform": {"rotate": [0, 1, 0, 150]}},
             {"mesh": "$ROOT/tests/data/quad.obj", "material": "flat",
              "transform": {"translate": [-1.5, -0.75, -1], "scale": 3}}]}
EOF

# Each surface-mapping technique on the brick wall of meshes/bricks_mtl.obj.
for technique in normal bump parallax occlusion relief; do
  cat >"$T/map_$technique.json" <<EOF
{"image": {"width": 32, "height": 24, "background": [0.05, 0.05, 0.08, 1]},
 "camera": {"eye": [0.35, -1.9, 1.5], "target": [0, 0, 0], "up": [0, 0, 1], "fovy_deg": 50},
 "lights": [{"position": [1.2, -0.8, 1.6, 1], "space": "world", "ambient": [0.15, 0.15, 0.15, 0]}],
 "materials": [{"name": "wall", "Ka": [0.3, 0.3, 0.3, 0], "Kd": [0.9, 0.9, 0.9, 0], "Ks": [0.35, 0.35, 0.35, 0],
                "shininess": 24, "base_map": "$M/bricks_mtl_colour.png", "normal_map": "$M/bricks_mtl_normal.png",
                "height_map": "$M/bricks_mtl_height.png", "mapping": "$technique", "layers": 8}],
 "objects": [{"mesh": "$M/bricks_mtl.obj", "material": "wall"}]}
EOF
done

# The stress suite's edge cases (degenerate normals, denormals, overflow, non-finite inputs,
# shininess 0, ...): one G-buffer of 624 pixels for `clshade shade`.
"$EDGE" "$T/edge" --samples 48 >/dev/null

# ---- the cases ----------------------------------------------------------------------------
# NAME|EXPECTED|ARGS: clshade ARGS -o OUT; EXPECTED is a build option the run's --stats
# variant must hold (!OPTION: must not hold): the variant the case is for. OUT is a PNG, or an EXR where ARGS end
# in --ext exr (this script's word, not clshade's).
cases=(
  "pixel|CLS_EYE_ORIGIN|render $M/demo.json --size 32x24"
  "pixel_float|CLS_OUTPUT_FLOAT|render $M/demo.json --size 32x24 --ext exr"
  "pixel_fast|CLS_FAST|render $M/demo.json --size 32x24 --precision fast"
  "pixel_double|CLS_DOUBLE|render $M/demo.json --size 24x16 --precision double --ext exr"
  "two_materials|CLS_NONNEGATIVE|render $T/lights.json"
  "world_naive|CLS_POWER_NAIVE|render $T/world_naive.json"
  "many_lights|CLS_LIGHT_LISTS|render $T/many_lights.json"
  "texture|CLS_TEXTURES|render $M/spot_textured.json --size 32x24"
  "texture_mask|CLS_TEXTURES|render $M/spot_masked.json --size 32x24"
  "texture_modes|CLS_TEX_SECOND|render $T/textures.json"
  "mtl_materials|CLS_MAP_NORMAL|render $M/bricks_mtl.json --size 32x24"
  "cube_mtl|!CLS_SINGLE_MATERIAL|render $M/cube_mtl.json --size 32x24"
  "map_normal|CLS_MAP_NORMAL|render $T/map_normal.json"
  "map_bump|CLS_MAP_BUMP|render $T/map_bump.json"
  "map_parallax|CLS_MAP_PARALLAX|render $T/map_parallax.json"
  "map_occlusion|CLS_MAP_OCCLUSION|render $T/map_occlusion.json"
  "map_relief|CLS_MAP_RELIEF|render $T/map_relief.json --size 24x16 --ext exr"
  "vertex|CLS_NO_RANGE|render $T/lights.json --mode vertex"
  "vertex_double|CLS_DOUBLE|render $M/demo.json --size 24x16 --mode vertex --precision double --ext exr"
  "compare|CLS_EYE_ORIGIN|render $M/demo.json --size 32x24 --mode compare"
  "edge_cases|CLS_SATURATE|shade $T/edge/all.exr $T/edge/all.json --ext exr"
)

# Whether two images agree within 1/255 in every channel of every pixel (idiff exits 0);
# prints idiff's largest difference (0 when the images are identical).
agree() {
  local out status=0
  out=$(idiff -warn 0.00393 -fail 0.00393 "$1" "$2" 2>&1) || status=$?
  echo "$out" | sed -n 's/.*Max error *= *\([^ ]*\).*/\1/p' | head -1 | grep . || echo 0
  return "$status"
}

for c in "${cases[@]}"; do
  IFS='|' read -r name expected args <<<"$c"
  ext=png
  if [[ "$args" == *" --ext exr" ]]; then ext=exr; args=${args% --ext exr}; fi
  # shellcheck disable=SC2086 # ARGS are words
  if ! "$CLSHADE" $args -o "$T/$name.pocl.$ext" --stats "$T/$name.pocl.json" >"$T/$name.pocl.out" 2>&1; then
    fail "$name: PoCL run failed: $(tail -3 "$T/$name.pocl.out")"
    continue
  fi
  status=0
  # shellcheck disable=SC2086
  oclgrind --data-races --uninitialized --check-api --log "$T/$name.log" \
    "$CLSHADE" $args -o "$T/$name.oclgrind.$ext" --stats "$T/$name.oclgrind.json" >"$T/$name.oclgrind.out" 2>&1 ||
    status=$?
  if [ "$status" != 0 ]; then
    fail "$name: the Oclgrind run exited with $status: $(tail -3 "$T/$name.oclgrind.out")"
    continue
  fi
  # Oclgrind writes each report to its log, and a fatal error to stderr.
  if [ -s "$T/$name.log" ] || grep -q "OCLGRIND\|^Oclgrind - " "$T/$name.oclgrind.out"; then
    fail "$name: Oclgrind reported: $(head -c 2000 "$T/$name.log"; grep -A4 "OCLGRIND\|^Oclgrind - " "$T/$name.oclgrind.out" | head -10)"
    continue
  fi
  device=$(jq -r .device "$T/$name.oclgrind.json")
  pocl_device=$(jq -r .device "$T/$name.pocl.json")
  options=$(jq -r '.variant + .device_options' "$T/$name.oclgrind.json")
  [ "$device" = "Oclgrind Simulator" ] || fail "$name: the Oclgrind run shaded on \"$device\""
  [ "$pocl_device" != "Oclgrind Simulator" ] || fail "$name: the PoCL run shaded on Oclgrind"
  if [[ "$expected" == !* ]]; then
    [[ " $options " != *" -D${expected#!} "* ]] || fail "$name: variant \"$options\" has ${expected#!}"
  else
    [[ " $options " == *" -D$expected "* ]] || fail "$name: variant \"$options\" has no $expected"
  fi
  [[ " $options " == *" -DCLS_NO_VECTOR_REDUCE "* ]] || fail "$name: device options \"$options\" lack CLS_NO_VECTOR_REDUCE"
  [[ " $options " == *" -Werror -DCLS_STRICT_WARNINGS"* ]] || fail "$name: not built with strict warnings: \"$options\""
  # Compare mode also writes OUT-stem.vertex.EXT and OUT-stem.diff.png.
  images=("$ext")
  [[ "$args" == *"--mode compare"* ]] && images+=("vertex.$ext" "diff.png")
  largest=""
  for image in "${images[@]}"; do
    a="$T/$name.pocl.$image" b="$T/$name.oclgrind.$image"
    if difference=$(agree "$a" "$b"); then
      largest+=" $difference"
    else
      fail "$name: $(basename "$b") differs from PoCL's by more than 1/255 (largest difference $difference)"
    fi
  done
  say "$name: 0 reports; largest difference from PoCL's image:$largest ($(jq -r .kernel_ms "$T/$name.oclgrind.json") ms on Oclgrind)"
done

say "${#cases[@]} cases, $failures failed, $((SECONDS - START)) s"
[ "$failures" = 0 ]
