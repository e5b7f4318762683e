#!/usr/bin/env bash
# clshade's set-up, build, demo and test runner for a fresh Debian 12 machine (as root).
#
#   bash build.sh demo   install what is missing, build, render meshes/demo.json to demo.png
#   bash build.sh test   install what is missing, build, run the whole test suite: the unit,
#                        kernel, CLI and OpenGL-agreement tests, the Slurm recipe on a real
#                        Slurm on this machine, the same suite under AddressSanitizer +
#                        UndefinedBehaviorSanitizer, the kernels on Oclgrind, and the fuzzers (a fixed number of runs
#                        from a fixed seed each: the same verdict on any machine)
#   bash build.sh build  install and build only (build/host/clshade)
#   bash build.sh bench  install, build and run the benchmark (see bench/README.md)
set -euo pipefail
cd "$(dirname "$0")"

# Debian 12 packages clshade builds and tests with.
packages=(
  # Ninja: CMake's Unix Makefiles make each target wait for the ones it links; on 2 cores
  # the sanitizer build took 297 s with Ninja against 487 s (docs/ci-timings.md).
  cmake ninja-build g++ pkg-config
  pocl-opencl-icd ocl-icd-opencl-dev opencl-headers opencl-clhpp-headers clinfo
  libglm-dev libopenmesh-dev libopenimageio-dev nlohmann-json3-dev libcli11-dev
  # Rendered images are encoded without OpenImageIO: PNG through ISA-L's igzip and
  # libdeflate, EXR through OpenEXR (host/image/image_encode.h).
  libisal-dev libdeflate-dev libopenexr-dev
  # OpenImageIO's CMake package names its command-line tools and fails without them.
  openimageio-tools
  libgtest-dev
  libosmesa6-dev libgl-dev
  clang libclang-rt-14-dev
  gnuplot-nox
  # tests/slurm/run_slurm_test.sh: a one-node Slurm (slurmctld, slurmd) with munge, and jq.
  slurm-wlm munge jq
  # tests/oclgrind/run_oclgrind_test.sh: the kernels on Oclgrind, a simulated OpenCL device that
  # checks every memory access, uninitialised values, data races and API use.
  oclgrind
)

install_packages() {
  local missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "build.sh: installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q
    apt-get install -y -q --no-install-recommends "${missing[@]}"
  fi
}

build() {
  sh tools/configure_preset.sh release
  cmake --build build -j"$(nproc)"
}

# Prints how long the stage that just ended took.
stage_started=$SECONDS
stage_done() {
  echo "build.sh: $1 took $((SECONDS - stage_started)) s"
  stage_started=$SECONDS
}

case "${1:-}" in
  demo)
    install_packages
    build
    build/host/clshade render meshes/demo.json -o demo.png --stats demo-stats.json --reference
    echo "build.sh: wrote $(pwd)/demo.png and demo-stats.json"
    ;;
  test)
    install_packages
    stage_done "installing packages"
    build
    stage_done "the release build"
    echo "build.sh: unit, kernel, CLI and agreement tests"
    (cd build && ctest --output-on-failure -j2)
    stage_done "the tests"
    # The Slurm test mostly waits on Slurm's scheduling: it runs beside the sanitizer build,
    # its output kept and shown after the sanitizer stage (or when build.sh stops early).
    echo "build.sh: the Slurm recipe on a real Slurm (tests/slurm/run_slurm_test.sh), beside the next stage"
    slurm_log=$(mktemp /tmp/clshade-slurm-log.XXXXXX)
    (
      status=0
      bash tests/slurm/run_slurm_test.sh >"$slurm_log" 2>&1 || status=$?
      echo "$status" >"$slurm_log.status"
    ) &
    slurm_pid=$!
    slurm_report() {
      wait "$slurm_pid" || true
      cat "$slurm_log"
      slurm_status=$(cat "$slurm_log.status" 2>/dev/null || echo "none")
      rm -f "$slurm_log" "$slurm_log.status"
    }
    trap 'slurm_report' EXIT
    echo "build.sh: the tests again under AddressSanitizer + UndefinedBehaviorSanitizer (clang)"
    sh tests/run_sanitizers.sh
    stage_done "the sanitizer build and tests"
    trap - EXIT
    slurm_report
    echo "build.sh: the Slurm test exited with status $slurm_status"
    [ "$slurm_status" = 0 ] || exit 1
    echo "build.sh: the kernels on Oclgrind, checking every access (tests/oclgrind/run_oclgrind_test.sh)"
    bash tests/oclgrind/run_oclgrind_test.sh
    stage_done "the Oclgrind stage"
    echo "build.sh: fuzzers, CI mode (fuzz/run_fuzzers.sh: fixed seed and number of runs)"
    sh fuzz/run_fuzzers.sh
    stage_done "the fuzzers"
    ;;
  build)
    install_packages
    build
    ;;
  bench)
    install_packages
    build
    # About a minute on 2 cores; writes bench.json, bench.csv, bench.txt and pareto.png.
    build/bench/clshade-bench --runs 7 --out bench/results | tee bench/results/bench.txt
    ;;
  *)
    echo "usage: bash build.sh demo|test|build|bench" >&2
    exit 1
    ;;
esac
