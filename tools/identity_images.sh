#!/bin/sh
# Renders a fixed set of scenes and prints one "pixel-SHA-1  name" line per image written,
# so that two builds can be compared pixel for pixel (a refactoring must not change one):
#
#   tools/identity_images.sh CLSHADE OUTDIR > hashes.txt
#
# The set: per pixel (precise, fast, double; PNG and EXR; the G-buffer EXR), per vertex,
# compare mode, textured, masked, 64 ranged lights, and a batch of lighting variations.
# Only the repository's own meshes are used.
set -eu
CLSHADE=$(realpath "$1")
OUT=$2
ROOT=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$OUT"
cd "$OUT"
M="$ROOT/meshes"

r() { "$CLSHADE" render "$@" >/dev/null; }
r "$M/demo.json" -o pixel.png
r "$M/demo.json" -o pixel.exr --gbuffer-out gbuffer.exr
r "$M/demo.json" -o fast.png --precision fast
r "$M/demo.json" -o double.png --precision double
r "$M/demo.json" -o vertex.png --mode vertex
r "$M/demo.json" -o compare.png --mode compare
r "$M/spot_textured.json" -o textured.png
r "$M/spot_masked.json" -o masked.png
"$CLSHADE" shade gbuffer.exr "$M/demo.json" -o reshaded.png >/dev/null

# 64 ranged point lights on a ring around the cow.
lights=$(awk 'BEGIN { for (i = 0; i < 64; i++) { a = i * 6.2831853 / 64;
  printf "%s{\"position\": [%.4f, %.4f, %.4f, 1], \"space\": \"world\", \"diffuse\": [%.3f, %.3f, 0.5, 0], \"specular\": [0.3, 0.3, 0.3, 0], \"attenuation\": [1, 0.5, 2], \"range\": 0.9}",
  (i ? ", " : ""), 1.2 * cos(a), 0.3 + 0.4 * sin(3 * a), 1.2 * sin(a), 0.5 + 0.5 * cos(a), 0.5 + 0.5 * sin(a) } }')
cat >many.json <<JSON
{"image": {"width": 640, "height": 360},
 "camera": {"eye": [2.2, 1.2, 2.8], "target": [0, 0.1, 0], "up": [0, 1, 0], "fovy_deg": 40, "near": 0.1, "far": 100},
 "lights": [$lights],
 "materials": [{"name": "clay", "Kd": [0.85, 0.55, 0.35, 0], "Ks": [0.6, 0.6, 0.6, 0], "shininess": 48}],
 "objects": [{"mesh": "$M/spot.obj", "material": "clay"}]}
JSON
r many.json -o many.png

cat >jobs.json <<JSON
{"scene": "$M/demo.json",
 "jobs": [{"output": "a.png"},
          {"output": "b.png", "set": {"lights.0.position": [-3, 2, 4, 1]}},
          {"output": "c.exr", "set": {"/materials/0/Kd": [0.2, 0.7, 0.3, 0], "materials.0.shininess": 8}},
          {"output": "d.png", "set": {"shading.mode": "vertex"}},
          {"output": "e.png", "set": {"shading.precision": "fast", "lights.-": {"position": [0, 1, 0, 0]}}}]}
JSON
rm -rf batch
"$CLSHADE" batch jobs.json -o batch --progress log >/dev/null 2>&1
# The pixels' SHA-1 (OpenImageIO's --hash): file bytes would also compare metadata such as
# the EXR DateTime and the encoder's compression settings.
for f in $(find . -name '*.png' -o -name '*.exr' | sort); do
  echo "$(oiiotool --info --hash "$f" | sed -n 's/.*SHA-1: *//p')  $f"
done
