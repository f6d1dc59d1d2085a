# Cross build for 64-bit ARM (aarch64) with Debian's crossbuild-essential-arm64, against a tree of
# the arm64 library packages unpacked in TRACKSETTLE_AARCH64_SYSROOT (tools/cross_aarch64.sh makes
# it: LCM's packages are not multiarch-installable beside the amd64 ones, so they are unpacked,
# not installed). Tests run under qemu-user (CMAKE_CROSSCOMPILING_EMULATOR).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
if(NOT TRACKSETTLE_AARCH64_SYSROOT)
  set(TRACKSETTLE_AARCH64_SYSROOT "$ENV{TRACKSETTLE_AARCH64_SYSROOT}")
endif()
if(NOT TRACKSETTLE_AARCH64_SYSROOT)
  message(FATAL_ERROR "TRACKSETTLE_AARCH64_SYSROOT: the unpacked arm64 packages (tools/cross_aarch64.sh)")
endif()
set(_sr "${TRACKSETTLE_AARCH64_SYSROOT}")
# Keep it for try_compile and the test wrappers.
set(ENV{TRACKSETTLE_AARCH64_SYSROOT} "${_sr}")
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES TRACKSETTLE_AARCH64_SYSROOT)
set(CMAKE_FIND_ROOT_PATH "${_sr}" /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)  # lcm-gen runs on the build machine
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
# liblcm needs libglib, which needs libpcre2: the linker finds them in the tree.
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,-rpath-link,${_sr}/usr/lib/aarch64-linux-gnu -Wl,-rpath-link,${_sr}/lib/aarch64-linux-gnu")
set(ENV{PKG_CONFIG_LIBDIR} "${_sr}/usr/lib/aarch64-linux-gnu/pkgconfig:${_sr}/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${_sr}")
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L /usr/aarch64-linux-gnu
    -E "LD_LIBRARY_PATH=${_sr}/usr/lib/aarch64-linux-gnu:${_sr}/lib/aarch64-linux-gnu")
