#!/bin/sh
# Configures a preset of CMakePresets.json (both build with Ninja):
#
#   tools/configure_preset.sh release|sanitize
#
# A build folder that another generator made (Unix Makefiles, which the presets used
# before) cannot be reconfigured with Ninja: its CMake cache and CMake's own files are
# removed first, so that the one command works on any existing checkout. Prints CMake's
# output only when it fails.
set -eu

ROOT=$(cd "$(dirname "$0")/.." && pwd)
PRESET=${1:-}
# The presets' binaryDir (CMakePresets.json).
case "$PRESET" in
  release) DIR=$ROOT/build ;;
  sanitize) DIR=$ROOT/build-sanitize ;;
  *) echo "tools/configure_preset.sh: got \"$PRESET\", expected release or sanitize" >&2; exit 2 ;;
esac
if ! command -v ninja >/dev/null 2>&1; then
  echo "tools/configure_preset.sh: the presets build with Ninja, which is not installed (apt-get install ninja-build)" >&2
  exit 1
fi

if [ -f "$DIR/CMakeCache.txt" ] && ! grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$' "$DIR/CMakeCache.txt"; then
  echo "tools/configure_preset.sh: $DIR was made by another generator; clearing its CMake cache for Ninja"
  rm -rf "$DIR/CMakeCache.txt" "$DIR/CMakeFiles"
fi
LOG=$(mktemp)
trap 'rm -f "$LOG"' EXIT
if ! (cd "$ROOT" && cmake --preset "$PRESET") >"$LOG" 2>&1; then
  cat "$LOG"
  exit 1
fi
