#!/bin/sh
# Builds the libFuzzer targets (the "sanitize" preset of CMakePresets.json: clang,
# ASan + UBSan, build-sanitize/, shared with tests/run_sanitizers.sh) and runs them, two at
# a time; fails when any target finds a crash, a leak, undefined behaviour, a timeout or an
# allocation over the limit.
#
#   fuzz/run_fuzzers.sh [TARGET...]             CI mode (build.sh test): deterministic
#   fuzz/run_fuzzers.sh --explore [TARGET...]   a developer's search for new inputs
#
# CI mode does not depend on the machine's speed: each target replays its kept regression
# inputs (tests/data/fuzz/<target>/), then runs a fixed number of inputs (-runs, the
# table below) from a fixed seed (-seed=1), starting from its seed corpus alone
# (fuzz/corpus/<target>/ and the regression inputs, with an output corpus emptied first):
# what libFuzzer explores then depends on its seed and the code, not on the machine's
# speed: no time budget (-max_total_time), no corpus reloading (-reload=0), no
# -jobs/-workers. Its comparison
# tracing (-use_cmp) also feeds the values the target compares back into the mutations,
# stack addresses among them, so CI mode runs each target with address randomization off
# (setarch -R), a fixed environment (env -i: PATH, the sanitizer options, OpenImageIO on one
# thread) and paths relative to build-sanitize/, which make those addresses the same in
# every run. Two runs still part now and then, for a cause not located yet (docs/fuzzing.md,
# "Not yet repeatable"): the verdict no longer depends on speed, but is not yet repeatable.
#
# --explore runs each target for a time budget from a random seed, keeps what it
# discovers in build-sanitize/fuzz-corpus/<target>/ for the next exploration, and is the
# mode that finds new inputs. A crashing input is written to
# build-sanitize/fuzz-artifacts/<target>/; replay it with
#   build-sanitize/fuzz/<target> build-sanitize/fuzz-artifacts/<target>/crash-...
# and, once fixed, keep it under tests/data/fuzz/<target>/ (tests/host_fuzz_regression_test.cpp
# and CI mode replay it).
#
# Environment:
#   CLSHADE_FUZZ_RUNS     CI mode: inputs per target instead of the table's (e.g. 1000 for a
#                         quick check)
#   CLSHADE_FUZZ_SECONDS  --explore: seconds per target (default 600)
#   CLSHADE_FUZZ_SEED     libFuzzer's -seed (CI default 1; --explore default 0: drawn)
#   CLSHADE_FUZZ_JOBS     targets run at once, and build jobs (default 2)
#   CLSHADE_FUZZ_ARGS     extra libFuzzer flags, e.g. "-max_len=65536" (in CI mode they
#                         change what is explored: for experiments only)
set -eu

ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$ROOT/build-sanitize
JOBS=${CLSHADE_FUZZ_JOBS:-2}
ALL="fuzz_scene fuzz_job_file fuzz_mesh_obj fuzz_mesh_ply fuzz_mesh_off fuzz_mesh_stl fuzz_gbuffer_exr"

# CI mode's inputs per target, measured on the development machine (2 cores shared with
# other work, two targets at once; docs/fuzzing.md): 20 to 45 s each under a load of
# about 9, 5 to 20 s under a load of 3.
ci_runs() {
  case $1 in
    fuzz_scene) echo 40000 ;;
    fuzz_job_file) echo 10000 ;;
    fuzz_mesh_obj) echo 10000 ;;
    fuzz_mesh_ply) echo 10000 ;;
    fuzz_mesh_off) echo 10000 ;;
    fuzz_mesh_stl) echo 8000 ;;
    fuzz_gbuffer_exr) echo 8000 ;;
    *) echo "run_fuzzers.sh: no run count for $1" >&2; exit 1 ;;
  esac
}

# Leaks are errors; a malloc over 1 GiB (a header's claimed size believed) is a crash.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

# One target: its runs, then its summary line in BUILD/fuzz-results/<target>. The script
# runs itself as "run_fuzzers.sh --one MODE TARGET" for each, JOBS at a time.
run_one() {
  mode=$1 target=$2
  artifacts="$BUILD/fuzz-artifacts/$target"
  log="$BUILD/fuzz-results/$target.log"
  regressions="$ROOT/tests/data/fuzz/$target"
  mkdir -p "$artifacts" "$BUILD/fuzz-results"
  common="-timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 -max_len=16384 -print_final_stats=1"
  result=ok
  started=$(date +%s)
  : >"$log"
  if [ "$mode" = ci ]; then
    # From build-sanitize/, with relative paths, a fixed environment and no address
    # randomization where setarch can turn it off (see the top).
    cd "$BUILD"
    # OPENIMAGEIO_THREADS=1: OpenImageIO's thread pool changes what the EXR reader's callers see.
    fixed="env -i PATH=/usr/bin:/bin ASAN_OPTIONS=$ASAN_OPTIONS UBSAN_OPTIONS=$UBSAN_OPTIONS OPENIMAGEIO_THREADS=1"
    if setarch "$(uname -m)" -R true 2>/dev/null; then
      fixed="$fixed setarch $(uname -m) -R"
    else
      echo "run_fuzzers.sh: setarch -R fails here: address randomization stays on, and runs may differ" >>"$log"
    fi
    # The kept inputs first, each run once: a regression fails here by name.
    if [ -d "$regressions" ] && [ -n "$(ls -A "$regressions")" ]; then
      # shellcheck disable=SC2086
      $fixed "./fuzz/$target" $common -artifact_prefix="fuzz-artifacts/$target/" "../tests/data/fuzz/$target"/* \
        >>"$log" 2>&1 || result="FAILED replaying tests/data/fuzz/$target/ (see $log)"
    fi
    rm -rf "fuzz-ci-corpus/$target"
    mkdir -p "fuzz-ci-corpus/$target"
    seeds="../fuzz/corpus/$target"
    [ -d "$regressions" ] && seeds="$seeds ../tests/data/fuzz/$target"
    runs=${CLSHADE_FUZZ_RUNS:-$(ci_runs "$target")}
    if [ "$result" = ok ]; then
      # shellcheck disable=SC2086
      $fixed "./fuzz/$target" -runs="$runs" -seed="${CLSHADE_FUZZ_SEED:-1}" -reload=0 $common \
        -artifact_prefix="fuzz-artifacts/$target/" ${CLSHADE_FUZZ_ARGS:-} "fuzz-ci-corpus/$target" $seeds \
        >>"$log" 2>&1 || result="FAILED (see $log and $artifacts/)"
    fi
  else
    corpus="$BUILD/fuzz-corpus/$target"
    mkdir -p "$corpus"
    seeds="$ROOT/fuzz/corpus/$target"
    [ -d "$regressions" ] && seeds="$seeds $regressions"
    # shellcheck disable=SC2086
    "$BUILD/fuzz/$target" -max_total_time="${CLSHADE_FUZZ_SECONDS:-600}" -seed="${CLSHADE_FUZZ_SEED:-0}" \
      $common -artifact_prefix="$artifacts/" ${CLSHADE_FUZZ_ARGS:-} "$corpus" $seeds \
      >>"$log" 2>&1 || result="FAILED (see $log and $artifacts/)"
  fi
  executed=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  coverage=$(sed -n 's/^#[0-9]*[[:space:]]*DONE[[:space:]]*cov: \([0-9]*\) ft: \([0-9]*\) corp: \([0-9]*\).*/cov \1 ft \2 corpus \3/p' "$log" | tail -n 1)
  printf '%-18s %9s executions %4s s  %-30s %s\n' "$target" "${executed:-?}" $(($(date +%s) - started)) \
    "${coverage:-}" "$result" \
    | tee "$BUILD/fuzz-results/$target"
}
if [ "${1:-}" = --one ]; then
  run_one "$2" "$3"
  exit 0
fi

MODE=ci
if [ "${1:-}" = --explore ]; then
  MODE=explore
  shift
fi
TARGETS=${*:-$ALL}
sh "$ROOT/tools/configure_preset.sh" sanitize
# shellcheck disable=SC2086
cmake --build "$BUILD" -j"$JOBS" --target $TARGETS

if [ "$MODE" = ci ]; then
  echo "fuzzing $(echo "$TARGETS" | wc -w) targets (CI mode): the kept inputs, then a fixed number of runs each" \
    "from seed ${CLSHADE_FUZZ_SEED:-1}${CLSHADE_FUZZ_RUNS:+ (CLSHADE_FUZZ_RUNS=$CLSHADE_FUZZ_RUNS)}, $JOBS at a time"
else
  echo "fuzzing $(echo "$TARGETS" | wc -w) targets (--explore): ${CLSHADE_FUZZ_SECONDS:-600} s each," \
    "seed ${CLSHADE_FUZZ_SEED:-0} (0: drawn), corpus kept in $BUILD/fuzz-corpus/, $JOBS at a time"
fi
rm -f "$BUILD"/fuzz-results/fuzz_*
# shellcheck disable=SC2086
printf '%s\n' $TARGETS | xargs -P "$JOBS" -I {} sh "$0" --one "$MODE" {}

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
