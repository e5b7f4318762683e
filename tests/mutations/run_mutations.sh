#!/usr/bin/env bash
# Mutation run: shows that the test suite fails when a plausible mistake is planted.
#
# Each tests/mutations/NN-area-what.patch plants one small mistake (its first line says
# which). For each patch, in a scratch copy of the tree (so the working tree is never
# touched): git apply, incremental build, the tests in the order below until the first
# failure, git apply -R. A patch is KILLED (the first failing test named), SURVIVED (every
# test passed), or an ERROR (it does not apply, or the tree does not build with it).
#
#   tests/mutations/run_mutations.sh [--baseline] [PATCH...]
#
# PATCH: patch files or NN prefixes (default: every patch). --baseline first runs the
# unpatched suite, which must pass for the verdicts to mean anything. Not part of CI.
#
# Environment: CLSHADE_MUTATION_DIR (scratch folder, default /tmp/clshade-mutations),
# CLSHADE_MUTATION_TIMEOUT (seconds per test tier, default 900: a test that hangs is
# reported as a TIMEOUT of the test that was running), CLSHADE_MUTATION_TIERS (the tiers
# below to run, default "1 2 3 4"; "1" is the host tier alone), JOBS (build jobs, default 2).
#
# Test order, cheapest first, each tier a GoogleTest executable run with --gtest_fail_fast:
#   1. host_tests                                   host code, no OpenCL
#   2. cli_tests, the independent-model suites      the kernels against tests/independent_shading.h
#   3. kernel_tests                                 kernels against the C++ reference
#   4. cli_tests, the rest                          the clshade executable end to end
# The kernels and the C++ reference share kernels/shading_model.h, so a mistake planted in
# the model is caught by tier 2, not by tier 3: tier 2 runs before it.
set -u -o pipefail

repo=$(cd "$(dirname "$0")/../.." && pwd)
scratch=${CLSHADE_MUTATION_DIR:-/tmp/clshade-mutations}
src=$scratch/src
tier_timeout=${CLSHADE_MUTATION_TIMEOUT:-900}
jobs=${JOBS:-2}
independent='IndependentModel.*:IndependentVariants.*:EveryKernelShortcut.*'
all_tiers=("host_tests|*" "cli_tests|$independent" "kernel_tests|*" "cli_tests|-$independent")
tiers=()
executables=()
for i in ${CLSHADE_MUTATION_TIERS:-1 2 3 4}; do
    tiers+=("${all_tiers[$((i - 1))]}")
    executables+=("${all_tiers[$((i - 1))]%%|*}")
done
[ ${#tiers[@]} -gt 0 ] || { echo "CLSHADE_MUTATION_TIERS: no tier" >&2; exit 2; }

baseline=0
selected=()
for arg in "$@"; do
    case $arg in
    --baseline) baseline=1 ;;
    -h | --help) sed -n '2,25p' "$0"; exit 0 ;;
    *.patch) selected+=("$(cd "$(dirname "$arg")" && pwd)/$(basename "$arg")") ;;
    *) for p in "$repo"/tests/mutations/"$arg"*.patch; do selected+=("$p"); done ;;
    esac
done
if [ ${#selected[@]} -eq 0 ]; then
    selected=("$repo"/tests/mutations/[0-9]*.patch)
fi

log=$scratch/logs
mkdir -p "$src" "$log"

# The scratch copy: the working tree's files (tracked and untracked-but-not-ignored),
# copied where they differ so that the build there stays incremental.
echo "syncing $repo -> $src" >&2
(cd "$repo" && git ls-files -z --cached --others --exclude-standard) |
    while IFS= read -r -d '' f; do
        [ -f "$repo/$f" ] || continue
        if ! cmp -s "$repo/$f" "$src/$f"; then
            mkdir -p "$(dirname "$src/$f")" && cp -p "$repo/$f" "$src/$f"
        fi
    done

# build LOG TARGET...: configures once, then an incremental build of the targets.
build() {
    local out=$1
    shift
    (cd "$src" &&
        { [ -f build/CMakeCache.txt ] || cmake --preset release -DCMAKE_CXX_COMPILER_LAUNCHER=ccache >/dev/null; } &&
        cmake --build build -j"$jobs" --target "$@") >>"$out" 2>&1
}

# Runs the tiers in order, building each tier's executable just before it (a patch killed
# by the host tier never builds the kernel and cli ones); prints the first failing test
# ("executable: Suite.Name"), "BUILD" when the tree does not build, or nothing when every
# test passed.
run_tests() {
    local name=$1
    local i=0 t
    for t in "${tiers[@]}"; do
        local exe=${t%%|*} filter=${t#*|}
        i=$((i + 1))
        local out=$log/$name.tier$i.$exe.txt
        if ! build "$log/$name.build.txt" "$exe"; then
            echo BUILD
            return 0
        fi
        (cd "$src/build/tests" &&
            timeout "$tier_timeout" "./$exe" --gtest_fail_fast --gtest_filter="$filter") >"$out" 2>&1
        local rc=$?
        [ $rc -eq 0 ] && continue
        local failed
        failed=$(grep -m1 -oE '^\[  FAILED  \] [A-Za-z0-9_/.]+' "$out" | awk '{print $4}')
        if [ -z "$failed" ]; then
            # A crash or a timeout: the test that was running.
            failed=$(grep -oE '^\[ RUN      \] [A-Za-z0-9_/.]+' "$out" | tail -n1 | awk '{print $4}')
            [ $rc -eq 124 ] && failed="TIMEOUT ${failed:-?}" || failed="CRASH(rc $rc) ${failed:-?}"
        fi
        echo "$exe: $failed"
        return 0
    done
}

echo "building the unpatched tree (log: $log/baseline.build.txt)" >&2
if ! build "$log/baseline.build.txt" "${executables[@]}"; then
    echo "the unpatched tree does not build: see $log/baseline.build.txt" >&2
    exit 2
fi
if [ $baseline -eq 1 ]; then
    echo "running the unpatched suite" >&2
    first=$(run_tests baseline)
    if [ -n "$first" ]; then
        echo "the unpatched suite fails ($first): verdicts would mean nothing" >&2
        exit 2
    fi
fi

table=$scratch/mutations.md
{
    echo "| patch | what it plants | verdict | first failing test |"
    echo "|---|---|---|---|"
} >"$table"
survived=0 errors=0
for patch in "${selected[@]}"; do
    name=$(basename "$patch" .patch)
    what=$(head -n1 "$patch" | sed -e 's/^Plants: //' -e 's/|/\\|/g')
    start=$(date +%s)
    : >"$log/$name.build.txt"
    if ! (cd "$src" && git apply "$patch") 2>"$log/$name.apply.txt"; then
        verdict="ERROR (does not apply)" first=""
        errors=$((errors + 1))
    else
        first=$(run_tests "$name")
        if [ "$first" = BUILD ]; then
            verdict="ERROR (build fails)" first=""
            errors=$((errors + 1))
        elif [ -n "$first" ]; then
            verdict=KILLED
        else
            verdict=SURVIVED
            survived=$((survived + 1))
        fi
    fi
    (cd "$src" && git apply -R "$patch") 2>/dev/null
    row="| $name | $what | $verdict | ${first:+\`$first\`} |"
    echo "$row" >>"$table"
    echo "$row"
    echo "  ($(($(date +%s) - start)) s)" >&2
done
# Leave the scratch build matching the unpatched tree.
build "$log/restore.build.txt" "${executables[@]}" || true
echo "table: $table; ${#selected[@]} patches, $survived survived, $errors errors" >&2
[ $survived -eq 0 ] && [ $errors -eq 0 ]
