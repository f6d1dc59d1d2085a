#!/usr/bin/env bash
# Installs the Debian 12 packages tracksettle needs, only those missing (idempotent and quick
# when nothing is missing). Extra package names may be given as arguments (e.g. lammps).
set -euo pipefail
packages=(cmake ninja-build g++ pkg-config
  libeigen3-dev libnlopt-cxx-dev liblcm-dev liblcm-bin libsqlite3-dev sqlite3 catch2
  libtomlplusplus-dev libcli11-dev libopenmpi-dev openmpi-bin libbenchmark-dev libsodium-dev
  chromium python3 "$@")  # chromium, python3: the reports' headless screenshot test (tests/plan)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "deps: installing ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" > /dev/null
fi
