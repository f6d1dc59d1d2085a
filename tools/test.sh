#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test. Ends with ctest's summary line.
#
#   tools/test.sh                     Release build in build/ (or $TRACKSETTLE_BUILD_DIR), every test
#   tools/test.sh --sanitize [CMAKE_ARGS...]
#                                     AddressSanitizer + UndefinedBehaviorSanitizer build in
#                                     build-sanitize/ (or $TRACKSETTLE_SANITIZE_DIR), every test; the
#                                     first report aborts its test (-fno-sanitize-recover=all).
#                                     CMAKE_ARGS go to cmake, e.g. -DTRACKSETTLE_RUNTIME_ONLY=ON.
#   tools/test.sh --target aarch64    the runtime-only build cross-built for 64-bit ARM in
#                                     build-aarch64/ (tools/build.sh --target aarch64), its tests
#                                     run under qemu-user (qemu-aarch64 -L; no binfmt needed);
#                                     skipped (exit 77, saying why) where arm64 packages cannot
#                                     be had.
# The sanitizer build uses the Release build's instruction set (x86-64-v3; TRACKSETTLE_ARCH=auto),
# so that its trajectories, and so the tests' samples, are the Release build's. (It used none:
# GCC 12 with -march=native reported a false uninitialised value inside Eigen's AVX-512 code under
# the sanitizers; x86-64-v3 has no AVX-512, and -Wmaybe-uninitialized is dropped here anyway.) For the same reason it drops
# -Wmaybe-uninitialized (GCC 12 under -fsanitize also reports one inside libstdc++'s
# std::regex, used by Catch2); the Release build keeps that warning as an error. UBSan's vptr
# check is off: it misfires on LCM 1.3.1's C++ subscription wrapper (lcm-cpp-impl.hpp,
# cb_func's static_cast of its own user_data) in a ten-line program that uses nothing but LCM,
# which runs clean under ASan and under every other UBSan check; all other checks stay on.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
usage() { sed -n '2,22p' "$0" | sed 's/^# \{0,1\}//'; }
sanitize=0
case "${1:-}" in
  "") ;;
  --sanitize) sanitize=1; shift ;;
  --target)
    [ "${2:-}" = aarch64 ] || { echo "error: --target: \"${2:-}\": expected aarch64" >&2; exit 2; }
    "$root/tools/deps.sh"
    rc=0; "$root/tools/build.sh" --target aarch64 || rc=$?
    [ $rc = 0 ] || exit $rc
    cd "${TRACKSETTLE_AARCH64_DIR:-$root/build-aarch64}"
    # Emulated: several times slower than native, and the machine's other work shares it.
    exec ctest --output-on-failure --parallel "$(nproc)" --timeout 1800 ;;
  --help | -h) usage; exit 0 ;;
  *) echo "error: unknown argument \"$1\"" >&2; usage >&2; exit 2 ;;
esac
[ $sanitize = 1 ] || [ $# = 0 ] || { echo "error: unknown argument \"$1\"" >&2; usage >&2; exit 2; }
"$root/tools/deps.sh"
if [ $sanitize = 0 ]; then
  "$root/tools/build.sh"
  cd "${TRACKSETTLE_BUILD_DIR:-$root/build}"
  ctest --output-on-failure --parallel "$(nproc)" --timeout 1200
  exit
fi
build=${TRACKSETTLE_SANITIZE_DIR:-$root/build-sanitize}
san="-fsanitize=address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all -fno-omit-frame-pointer"
TRACKSETTLE_BUILD_DIR=$build "$root/tools/build.sh" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS=$san -Wno-maybe-uninitialized" "-DCMAKE_EXE_LINKER_FLAGS=$san" "-DCMAKE_SHARED_LINKER_FLAGS=$san" "$@"
# Every report is fatal and names its stack; leaks are reported too.
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
cd "$build"
# Instrumented code runs 2-5x slower: a longer per-test limit.
ctest --output-on-failure --parallel "$(nproc)" --timeout 3600
