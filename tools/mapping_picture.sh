#!/bin/sh
# docs/surface-mapping.md's picture: one brick wall at a grazing angle, four ways, as one PNG
# (2 x 2, 480 x 360 each): textured (base map only) and normal-mapped on top, parallax and
# relief (both with the normal map) below.
#
#   tools/mapping_picture.sh CLSHADE MAKE_MAPPING_ASSETS OUT.png
#
# CLSHADE is build/host/clshade, MAKE_MAPPING_ASSETS build/tools/make_mapping_assets (it
# writes the maps, the grid and the four scenes); needs oiiotool (openimageio-tools).
set -eu
CLSHADE=$(realpath "$1")
ASSETS=$(realpath "$2")
OUT=$(realpath -m "$3")
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
"$ASSETS" picture "$DIR"
for panel in textured normal parallax relief; do
  "$CLSHADE" render "$DIR/$panel.json" -o "$DIR/$panel.png" >/dev/null
done
oiiotool "$DIR/textured.png" "$DIR/normal.png" "$DIR/parallax.png" "$DIR/relief.png" \
  --mosaic:pad=4 2x2 --ch R,G,B -d uint8 -o "$OUT"
echo "wrote $OUT"
