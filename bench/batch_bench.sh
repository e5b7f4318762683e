#!/bin/sh
# Batch throughput and memory:
#   1. 100 lighting variations of a mesh at 1920x1080 as one `clshade batch` (one
#      rasterization, the kernel built once, shading overlapped with PNG writing) against
#      the same 100 renders as separate `clshade render` runs;
#   2. the peak resident memory of a batch of 1000 small jobs against 10.
#
#   bench/batch_bench.sh CLSHADE [MESH] [WORKDIR]
#     CLSHADE  the clshade executable (e.g. build/host/clshade)
#     MESH     default /work/shared/meshes/stanford-bunny.obj
#     WORKDIR  default a fresh folder under /tmp (images, manifests, results.json)
# Environment: BATCH_BENCH_N (variations, default 100), BATCH_BENCH_SINGLE (separate runs
# to time, default the same N; fewer are scaled up and said so), BATCH_BENCH_SIZE (default
# 1920x1080), BATCH_BENCH_SMALL (the memory runs' size, default 160x120),
# BATCH_BENCH_FORMAT (png or exr, default png), BATCH_BENCH_COMPRESSION (fast or small;
# unset: clshade's default, and no option given, so older builds run too),
# BATCH_BENCH_MEMORY (0 skips the memory runs).
set -eu

CLSHADE=$(realpath "$1")
MESH=$(realpath "${2:-/work/shared/meshes/stanford-bunny.obj}")
WORK=${3:-$(mktemp -d /tmp/clshade-batch-bench.XXXXXX)}
N=${BATCH_BENCH_N:-100}
SINGLE=${BATCH_BENCH_SINGLE:-$N}
SIZE=${BATCH_BENCH_SIZE:-1920x1080}
SMALL=${BATCH_BENCH_SMALL:-160x120}
EXT=${BATCH_BENCH_FORMAT:-png}
COMPRESSION=${BATCH_BENCH_COMPRESSION:+--compression $BATCH_BENCH_COMPRESSION}
MEMORY=${BATCH_BENCH_MEMORY:-1}
mkdir -p "$WORK"
cd "$WORK"

now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", b - a }'; }

# The base scene at SIZE: the mesh, a clay material, one point light.
W=${SIZE%x*}
H=${SIZE#*x}
cat >base.json <<EOF
{"image": {"width": $W, "height": $H, "background": [0.05, 0.05, 0.08, 1]},
 "lights": [{"position": [2, 2, 2, 1], "space": "world", "ambient": [0.1, 0.1, 0.1, 0],
             "attenuation": [1, 0.02, 0.01]}],
 "materials": [{"name": "clay", "Kd": [0.85, 0.55, 0.35, 0], "Ks": [0.6, 0.6, 0.6, 0], "shininess": 48}],
 "objects": [{"mesh": "$MESH", "material": "clay"}]}
EOF

# JOBS COUNT [SET]: a job file of COUNT lights on a circle around the mesh.
jobs() {
  awk -v n="$2" -v set="${3:-}" -v ext="$EXT" 'BEGIN {
    printf "{\"scene\": \"base.json\", %s \"jobs\": [\n", set == "" ? "" : "\"set\": " set ",";
    for (i = 0; i < n; i++) {
      a = 6.283185307179586 * i / n;
      printf "  {\"output\": \"v%04d.%s\", \"set\": {\"lights.0.position\": [%.4f, 1.5, %.4f, 1]}}%s\n",
             i, ext, 3 * cos(a), 3 * sin(a), i + 1 < n ? "," : "";
    }
    print "]}" }' >"$1"
}

# --- 1. Throughput ------------------------------------------------------------------
jobs variations.json "$N"
rm -rf out-batch
t0=$(now)
"$CLSHADE" batch variations.json -o out-batch --progress log $COMPRESSION >batch.log
t1=$(now)
batch_s=$(elapsed "$t0" "$t1")
rasterized=$(grep -c '"gbuffer":"rasterized"' out-batch/manifest.jsonl || true)

# The same renders, one process each: resolved scenes written by the job list itself.
mkdir -p singles out-single
awk -v n="$SINGLE" -v total="$N" -v w="$W" -v h="$H" -v mesh="$MESH" 'BEGIN {
  for (i = 0; i < n; i++) {
    a = 6.283185307179586 * i / total;
    f = sprintf("singles/v%04d.json", i);
    printf "{\"image\": {\"width\": %d, \"height\": %d, \"background\": [0.05, 0.05, 0.08, 1]}, " \
           "\"lights\": [{\"position\": [%.4f, 1.5, %.4f, 1], \"space\": \"world\", " \
           "\"ambient\": [0.1, 0.1, 0.1, 0], \"attenuation\": [1, 0.02, 0.01]}], " \
           "\"materials\": [{\"name\": \"clay\", \"Kd\": [0.85, 0.55, 0.35, 0], \"Ks\": [0.6, 0.6, 0.6, 0], " \
           "\"shininess\": 48}], \"objects\": [{\"mesh\": \"%s\", \"material\": \"clay\"}]}\n",
           w, h, 3 * cos(a), 3 * sin(a), mesh > f;
    close(f);
  } }'
t0=$(now)
for f in singles/*.json; do
  "$CLSHADE" render "$f" -o "out-single/$(basename "$f" .json).$EXT" $COMPRESSION >/dev/null
done
t1=$(now)
single_s=$(elapsed "$t0" "$t1")

# The batch's images must be the single renders' images.
same=$(cmp -s "out-batch/v0000.$EXT" "out-single/v0000.$EXT" && echo yes || echo no)

# --- 2. Peak memory: 1000 small jobs against 10 --------------------------------------
SW=${SMALL%x*}
SH=${SMALL#*x}
rss10=0
rss1000=0
[ "$MEMORY" = 0 ] || for n in 10 1000; do
  jobs "small$n.json" "$n" "{\"image.width\": $SW, \"image.height\": $SH}"
  rm -rf "out-small$n"
  /usr/bin/time -f '%M' -o "rss$n.txt" "$CLSHADE" batch "small$n.json" -o "out-small$n" --progress log >/dev/null
done
[ "$MEMORY" = 0 ] || rss10=$(cat rss10.txt)
[ "$MEMORY" = 0 ] || rss1000=$(cat rss1000.txt)

awk -v n="$N" -v single="$SINGLE" -v size="$SIZE" -v bs="$batch_s" -v ss="$single_s" -v r="$rasterized" \
    -v same="$same" -v small="$SMALL" -v m10="$rss10" -v m1000="$rss1000" -v mesh="$MESH" 'BEGIN {
  single_total = ss * n / single;
  printf "mesh %s, %d lighting variations at %s\n", mesh, n, size;
  printf "  batch:            %8.2f s  %6.2f renders/s  (%d rasterization%s)\n", bs, n / bs, r, r == 1 ? "" : "s";
  printf "  separate renders: %8.2f s  %6.2f renders/s%s\n", single_total, n / single_total,
         single < n ? sprintf("  (%d runs timed, scaled to %d)", single, n) : "";
  printf "  speed-up:         %8.1fx; first image identical to its single render: %s\n", single_total / bs, same;
  printf "peak RSS at %s: 10 jobs %d MiB, 1000 jobs %d MiB (ratio %.2f)\n", small, m10 / 1024, m1000 / 1024, m10 > 0 ? m1000 / m10 : 0;
  printf "{\"variations\": %d, \"size\": \"%s\", \"batch_s\": %.3f, \"batch_renders_per_s\": %.3f, " \
         "\"single_s\": %.3f, \"single_renders_per_s\": %.3f, \"single_runs_timed\": %d, \"rasterizations\": %d, " \
         "\"identical\": \"%s\", \"rss_kib_10\": %d, \"rss_kib_1000\": %d}\n",
         n, size, bs, n / bs, single_total, n / single_total, single, r, same, m10, m1000 > "results.json";
}'
echo "results: $WORK/results.json"
