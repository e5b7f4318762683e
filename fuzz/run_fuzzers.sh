#!/bin/sh
# Builds the libFuzzer targets (the "sanitize" preset of CMakePresets.json: clang,
# ASan + UBSan, build-sanitize/, shared with tests/run_sanitizers.sh) and runs each for a
# bounded time, two at a time; fails when any target finds a crash, a leak, undefined
# behaviour, a timeout or an allocation over the limit.
#
#   fuzz/run_fuzzers.sh [TARGET...]        default: every target
#
# Environment:
#   CLSHADE_FUZZ_SECONDS  seconds per target (default 30)
#   CLSHADE_FUZZ_SEED     libFuzzer's -seed (default 1; 0 draws one). With a fixed seed
#                         a run repeats the mutations of the last run of the same code,
#                         so CI does not fail at random; explore with other seeds and
#                         longer runs, and keep what they find (below).
#   CLSHADE_FUZZ_JOBS     targets run at once, and build jobs (default 2)
#   CLSHADE_FUZZ_ARGS     extra libFuzzer flags, e.g. "-max_len=65536"
#
# The seed corpora in fuzz/corpus/<target>/ stay small and are only read; what a run
# discovers goes to build-sanitize/fuzz-corpus/<target>/ and is reused by the next run. A
# crashing input is written to build-sanitize/fuzz-artifacts/<target>/; replay it with
#   build-sanitize/fuzz/<target> build-sanitize/fuzz-artifacts/<target>/crash-...
# and, once fixed, keep it under tests/data/fuzz/<target>/ (tests/host_fuzz_regression_test.cpp).
set -eu

ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$ROOT/build-sanitize
JOBS=${CLSHADE_FUZZ_JOBS:-2}
ALL="fuzz_scene fuzz_job_file fuzz_mesh_obj fuzz_mesh_ply fuzz_mesh_off fuzz_mesh_stl fuzz_gbuffer_exr"

# Leaks are errors; a malloc over 1 GiB (a header's claimed size believed) is a crash.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export CLSHADE_FUZZ_SECONDS="${CLSHADE_FUZZ_SECONDS:-30}" CLSHADE_FUZZ_SEED="${CLSHADE_FUZZ_SEED:-1}"

# One target: its run, then its summary line in BUILD/fuzz-results/<target>. The script
# runs itself as "run_fuzzers.sh --one TARGET" for each, JOBS at a time.
run_one() {
  target=$1
  corpus="$BUILD/fuzz-corpus/$target"
  artifacts="$BUILD/fuzz-artifacts/$target"
  log="$BUILD/fuzz-results/$target.log"
  mkdir -p "$corpus" "$artifacts" "$BUILD/fuzz-results"
  # shellcheck disable=SC2086
  if "$BUILD/fuzz/$target" -max_total_time="$CLSHADE_FUZZ_SECONDS" -seed="$CLSHADE_FUZZ_SEED" -timeout=10 \
      -rss_limit_mb=2048 -malloc_limit_mb=1024 -max_len=16384 -print_final_stats=1 \
      -artifact_prefix="$artifacts/" ${CLSHADE_FUZZ_ARGS:-} "$corpus" "$ROOT/fuzz/corpus/$target" >"$log" 2>&1; then
    result=ok
  else
    result="FAILED (see $log and $artifacts/)"
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  files=$(find "$corpus" -type f | wc -l)
  printf '%-18s %10s executions  %5s corpus files  %s\n' "$target" "${runs:-?}" "$files" "$result" \
    | tee "$BUILD/fuzz-results/$target"
}
if [ "${1:-}" = --one ]; then
  run_one "$2"
  exit 0
fi

TARGETS=${*:-$ALL}
(cd "$ROOT" && cmake --preset sanitize >/dev/null)
# shellcheck disable=SC2086
cmake --build "$BUILD" -j"$JOBS" --target $TARGETS

echo "fuzzing $(echo "$TARGETS" | wc -w) targets, ${CLSHADE_FUZZ_SECONDS} s each, seed ${CLSHADE_FUZZ_SEED}, $JOBS at a time"
rm -f "$BUILD"/fuzz-results/fuzz_*
# shellcheck disable=SC2086
printf '%s\n' $TARGETS | xargs -P "$JOBS" -n 1 sh "$0" --one

status=0
echo "== summary"
for target in $TARGETS; do
  line=$(cat "$BUILD/fuzz-results/$target" 2>/dev/null || echo "$target: no result")
  echo "$line"
  case $line in
    *" ok") ;;
    *) status=1; tail -n 40 "$BUILD/fuzz-results/$target.log" 2>/dev/null || true ;;
  esac
done
exit $status
