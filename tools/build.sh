#!/usr/bin/env bash
# Configures and builds tracksettle in build/ (Release). Extra arguments go to cmake.
#   tools/build.sh [CMAKE_ARGS...]
#   tools/build.sh --target aarch64 [CMAKE_ARGS...]
#       cross-builds the runtime-only build (-DTRACKSETTLE_RUNTIME_ONLY=ON) for 64-bit ARM in
#       build-aarch64/ (or $TRACKSETTLE_AARCH64_DIR) with Debian's crossbuild-essential-arm64
#       against the arm64 packages unpacked in build-aarch64/sysroot (tools/cross_aarch64.sh
#       installs and fetches what is missing; exit 77 where arm64 packages cannot be had).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${TRACKSETTLE_BUILD_DIR:-$root/build}
cross=()
if [ "${1:-}" = "--target" ]; then
  [ "${2:-}" = aarch64 ] || { echo "error: --target: \"${2:-}\": expected aarch64" >&2; exit 2; }
  shift 2
  build=${TRACKSETTLE_AARCH64_DIR:-$root/build-aarch64}
  mkdir -p "$build"
  "$root/tools/cross_aarch64.sh" "$build/sysroot"
  cross=(-DCMAKE_TOOLCHAIN_FILE="$root/tools/cmake/aarch64-linux-gnu.cmake" -DTRACKSETTLE_AARCH64_SYSROOT="$build/sysroot"
    -DTRACKSETTLE_RUNTIME_ONLY=ON)
fi
generator=()
command -v ninja > /dev/null && [ ! -f "$build/Makefile" ] && generator=(-G Ninja)
cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release "${cross[@]}" "$@" > "$build.cmake.log" 2>&1 \
  || { cat "$build.cmake.log"; exit 1; }
cmake --build "$build" --parallel "$(nproc)"
