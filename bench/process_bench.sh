#!/bin/sh
# The wait a user sees: whole processes timed end to end (fork to exit), with clshade's
# own stages beside them (--stats "stages").
#   1. `clshade --help`, `clshade --version` and `clshade info`;
#   2. `clshade render` of a mesh at 1920x1080 to PNG (and to EXR), each stage's median;
#   3. the OpenGL llvmpipe process doing the same job: `clshade-glref SCENE -o OUT.png`
#      (bench/glref: OSMesa, reads the mesh, draws once, writes the PNG).
#
#   bench/process_bench.sh CLSHADE [GLREF] [MESH] [WORKDIR]
#     CLSHADE  the clshade executable (e.g. build/host/clshade)
#     GLREF    the clshade-glref executable (e.g. build/bench/glref/clshade-glref); "-" skips it
#     MESH     default /work/shared/meshes/stanford-bunny.obj
#     WORKDIR  default a fresh folder under /tmp (images, stats, results.json)
# Environment: PROCESS_BENCH_RUNS (runs of each, default 7; medians are printed),
# PROCESS_BENCH_SIZE (default 1920x1080). The first run of each is a warm-up, not counted
# (PoCL's kernel cache and the page cache filled).
set -eu

CLSHADE=$(realpath "$1")
GLREF=${2:--}
[ "$GLREF" = "-" ] || GLREF=$(realpath "$GLREF")
MESH=$(realpath "${3:-/work/shared/meshes/stanford-bunny.obj}")
WORK=${4:-$(mktemp -d /tmp/clshade-process-bench.XXXXXX)}
RUNS=${PROCESS_BENCH_RUNS:-7}
SIZE=${PROCESS_BENCH_SIZE:-1920x1080}
mkdir -p "$WORK"
cd "$WORK"

# bench/glref/scenes/bunny.json's camera, light and material, with MESH.
cat >scene.json <<JSON
{"image":  {"width": 1280, "height": 720, "background": [0.05, 0.05, 0.08, 1]},
 "camera": {"eye": [-0.0168, 0.1102, 0.25], "target": [-0.0168, 0.1102, -0.0015], "up": [0, 1, 0],
            "fovy_deg": 45, "near": 0.05, "far": 1.0},
 "lights": [{"position": [2, 2, 2, 1], "space": "view", "ambient": [0.1, 0.1, 0.1, 1], "diffuse": [1, 1, 1, 1],
             "specular": [1, 1, 1, 1], "attenuation": [1, 0, 0]}],
 "materials": [{"name": "clay", "Ke": [0, 0, 0, 1], "Ka": [0.2, 0.2, 0.2, 0], "Kd": [0.8, 0.5, 0.3, 0],
                "Ks": [0.5, 0.5, 0.5, 0], "shininess": 32}],
 "objects": [{"mesh": "$MESH", "material": "clay"}]}
JSON

now() { date +%s%N; }
# median of the numbers on stdin
median() { sort -g | awk '{ v[NR] = $1 } END { if (NR == 0) print "nan"; else print (NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2) }'; }

# NAME COMMAND...: runs COMMAND RUNS+1 times, the first as warm-up; appends each run's
# milliseconds to NAME.ms
timed() {
  name=$1
  shift
  : >"$name.ms"
  i=0
  while [ $i -le "$RUNS" ]; do
    t0=$(now)
    "$@" >"$name.out" 2>&1
    t1=$(now)
    [ $i -eq 0 ] || echo $(((t1 - t0) / 1000)) | awk '{ print $1 / 1000 }' >>"$name.ms"
    [ $i -eq 0 ] || [ ! -f stats.json ] || cp stats.json "$name.stats.$i.json"
    i=$((i + 1))
  done
}

rm -f stats.json
timed help "$CLSHADE" --help
timed version "$CLSHADE" --version
timed info "$CLSHADE" info
timed render_png "$CLSHADE" render scene.json -o out.png --size "$SIZE" --stats stats.json
rm -f stats.json
timed render_exr "$CLSHADE" render scene.json -o out.exr --size "$SIZE" --stats stats.json
rm -f stats.json
if [ "$GLREF" != "-" ]; then
  timed glref "$GLREF" scene.json -o gl.png --size "$SIZE"
fi

# STEM STAGE: the median over STEM's runs of stages[STAGE] (jq-free: grep the JSON).
stage() {
  for f in "$1".stats.*.json; do
    tr -d '\n ' <"$f" | sed -n "s/.*\"stages\":{[^}]*\"$2\":\([-0-9.e+]*\).*/\1/p"
    echo
  done | grep . | median
}

help_ms=$(median <help.ms)
version_ms=$(median <version.ms)
info_ms=$(median <info.ms)
png_ms=$(median <render_png.ms)
exr_ms=$(median <render_exr.ms)
gl_ms=$([ "$GLREF" = "-" ] && echo nan || median <glref.ms)
{
  echo "mesh $MESH at $SIZE, medians of $RUNS runs (after one warm-up), whole processes"
  printf "  clshade --help         %8.1f ms\n" "$help_ms"
  printf "  clshade --version      %8.1f ms\n" "$version_ms"
  printf "  clshade info           %8.1f ms\n" "$info_ms"
  printf "  clshade render -> PNG  %8.1f ms\n" "$png_ms"
  for s in start_to_main scene opencl_setup textures meshes rasterization kernel_program shading encoding writing; do
    printf "      %-18s %8.1f ms\n" "$s" "$(stage render_png "$s")"
  done
  printf "  clshade render -> EXR  %8.1f ms (encoding %.1f ms, writing %.1f ms)\n" "$exr_ms" \
    "$(stage render_exr encoding)" "$(stage render_exr writing)"
  if [ "$GLREF" != "-" ]; then
    printf "  clshade-glref -> PNG   %8.1f ms (OpenGL llvmpipe process, the same job)\n" "$gl_ms"
    awk -v a="$png_ms" -v b="$gl_ms" 'BEGIN { printf "  clshade / llvmpipe     %8.2fx\n", a / b }'
  fi
} | tee results.txt
printf '{"size": "%s", "runs": %d, "help_ms": %s, "version_ms": %s, "info_ms": %s, "render_png_ms": %s, "render_exr_ms": %s, "glref_png_ms": %s}\n' \
  "$SIZE" "$RUNS" "$help_ms" "$version_ms" "$info_ms" "$png_ms" "$exr_ms" "$gl_ms" >results.json
echo "results: $WORK/results.json"
