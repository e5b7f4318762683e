#!/bin/sh
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer: configures
# the "sanitize" preset (CMakePresets.json: clang, build-sanitize/, shared with
# fuzz/run_fuzzers.sh), builds it and runs ctest. Any sanitizer
# report fails the test it happens in (UBSan halts on the first error; LeakSanitizer
# reports at exit). The clshade processes the CLI tests start inherit the same options.
#
#   tests/run_sanitizers.sh [CTEST ARGS...]     e.g. -R Batch, or -L host
#
# Environment: CLSHADE_ASAN_JOBS (parallel build and test jobs, default 2). Two tiers are
# not in this build: the OpenGL agreement tests (they test the OSMesa renderer against
# clshade, not clshade's memory) and the kernel tests (their kernels run as PoCL's
# compiled code, which is not instrumented; the host code around them runs here in the
# CLI tests' renders). The test files are compiled at -O0 (CMakePresets.json), the code
# under test at -O2.
#
# Suppressions (tests/sanitizer/lsan.supp): none are needed with Debian 12's ICD loader
# and PoCL 3.1 (no report from either); the file is where one would go, by library.
# Not used: strict_string_checks=1, which makes ASan's strtol interceptor measure the
# whole remaining buffer at every call, so that the mesh checks (host/mesh/mesh.cpp), which
# parse numbers in place in the file's text, turn quadratic (a 70k-triangle OBJ: 26 min
# instead of 4 s).
set -eu

ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$ROOT/build-sanitize
JOBS=${CLSHADE_ASAN_JOBS:-2}

sh "$ROOT/tools/configure_preset.sh" sanitize
cmake --build "$BUILD" -j"$JOBS"

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$ROOT/tests/sanitizer/lsan.supp:print_suppressions=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
ctest --test-dir "$BUILD" --output-on-failure -j"$JOBS" "$@"
