#!/usr/bin/env bash
# Prepares the aarch64 cross build (tools/build.sh --target aarch64, tools/test.sh --target
# aarch64): installs Debian's crossbuild-essential-arm64 and qemu-user if missing, enables the
# arm64 architecture in dpkg/apt if it is not, and unpacks the arm64 library packages the
# runtime-only build needs into SYSROOT (LCM's liblcm1/liblcm-dev are not multiarch-installable
# beside the amd64 ones, so nothing of arm64 is installed: the packages are downloaded and
# unpacked). Exit 77 with a message when arm64 packages cannot be had here.
#   tools/cross_aarch64.sh SYSROOT
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
sysroot=${1:?usage: tools/cross_aarch64.sh SYSROOT}
"$root/tools/deps.sh" crossbuild-essential-arm64 qemu-user
if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
if ! dpkg --print-foreign-architectures | grep -qx arm64; then
  echo "cross: enabling the arm64 architecture (dpkg --add-architecture arm64; apt-get update)"
  if ! $SUDO dpkg --add-architecture arm64 || ! $SUDO apt-get update -qq; then
    echo "SKIP: multiarch (dpkg --add-architecture arm64) cannot be enabled here" >&2
    exit 77
  fi
fi
# The runtime-only build's libraries and their run-time dependencies (LCM needs glib, glib
# needs pcre2), and Catch2's headers for the tests.
pkgs=(liblcm1 liblcm-dev libglib2.0-0 libpcre2-8-0 libsqlite3-0 libsqlite3-dev libtomlplusplus3
  libtomlplusplus-dev libsodium23 libsodium-dev catch2)
stamp="$sysroot/.tracksettle-packages"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "${pkgs[*]}" ]; then exit 0; fi
debs="$sysroot.debs"
rm -rf "$sysroot" "$debs"; mkdir -p "$sysroot" "$debs"
missing=()
for p in "${pkgs[@]}"; do
  (cd "$debs" && apt-get download -qq "$p:arm64" > /dev/null 2>&1) || missing+=("$p:arm64")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "SKIP: these Debian packages cannot be downloaded here: ${missing[*]}" >&2
  exit 77
fi
for f in "$debs"/*.deb; do dpkg-deb -x "$f" "$sysroot"; done
# Symlinks the -dev packages make to absolute paths (e.g. /lib/...) are made relative to the tree.
find "$sysroot" -type l -lname '/*' | while read -r l; do ln -sfn "$sysroot$(readlink "$l")" "$l"; done
echo "${pkgs[*]}" > "$stamp"
echo "cross: arm64 packages unpacked in $sysroot"
