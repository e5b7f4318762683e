#!/bin/sh
# Builds the libFuzzer targets (clang, ASan + UBSan, a build folder of their own) and runs
# each for a bounded time; fails when any target finds a crash, a leak, undefined
# behaviour, a timeout or an allocation over the limit.
#
#   fuzz/run_fuzzers.sh [TARGET...]        default: every target
#
# Environment:
#   CLSHADE_FUZZ_SECONDS  seconds per target (default 30)
#   CLSHADE_FUZZ_BUILD    build folder (default build-fuzz beside fuzz/)
#   CLSHADE_FUZZ_JOBS     parallel build jobs (default 2)
#   CLSHADE_FUZZ_ARGS     extra libFuzzer flags, e.g. "-max_len=65536"
#
# The seed corpora in fuzz/corpus/<target>/ stay small and are only read; what a run
# discovers goes to BUILD/corpus/<target>/ and is reused by the next run. A crashing
# input is written to BUILD/artifacts/<target>/; replay it with
#   BUILD/fuzz/<target> BUILD/artifacts/<target>/crash-...
# and, once fixed, keep it under tests/data/fuzz/<target>/ (tests/host_fuzz_regression_test.cpp).
set -eu

ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${CLSHADE_FUZZ_BUILD:-$ROOT/build-fuzz}
SECONDS_EACH=${CLSHADE_FUZZ_SECONDS:-30}
JOBS=${CLSHADE_FUZZ_JOBS:-2}
ALL="fuzz_scene fuzz_job_file fuzz_mesh_obj fuzz_mesh_ply fuzz_mesh_off fuzz_mesh_stl fuzz_gbuffer_exr"
TARGETS=${*:-$ALL}

cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCLSHADE_FUZZ=ON -DCLSHADE_BUILD_TESTS=OFF -DCLSHADE_BUILD_BENCH=OFF -DCLSHADE_GLREF=OFF >/dev/null
# shellcheck disable=SC2086
cmake --build "$BUILD" -j"$JOBS" --target $TARGETS

# Leaks are errors; a malloc over 1 GiB (a header's claimed size believed) is a crash.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

status=0
summary=""
for target in $TARGETS; do
  corpus="$BUILD/corpus/$target"
  artifacts="$BUILD/artifacts/$target"
  mkdir -p "$corpus" "$artifacts"
  log="$BUILD/$target.log"
  echo "== $target: ${SECONDS_EACH} s"
  # shellcheck disable=SC2086
  if "$BUILD/fuzz/$target" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 \
      -malloc_limit_mb=1024 -max_len=16384 -print_final_stats=1 -artifact_prefix="$artifacts/" \
      ${CLSHADE_FUZZ_ARGS:-} "$corpus" "$ROOT/fuzz/corpus/$target" >"$log" 2>&1; then
    result=ok
  else
    result="FAILED (see $log and $artifacts/)"
    status=1
    tail -n 30 "$log"
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  files=$(find "$corpus" -type f | wc -l)
  line=$(printf '%-18s %10s executions  %5s corpus files  %s' "$target" "${runs:-?}" "$files" "$result")
  echo "$line"
  summary="$summary$line
"
done
echo "== summary"
printf '%s' "$summary"
exit $status
