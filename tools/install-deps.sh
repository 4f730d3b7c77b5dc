#!/usr/bin/env bash
# Installs the Debian 12 packages handvdb needs. Idempotent and quiet when all are present.
# Usage: tools/install-deps.sh [extra-package ...]
set -euo pipefail
packages=(cmake g++ make pkg-config
          libopenvdb-dev libboost-iostreams-dev libtbb-dev libeigen3-dev libembree-dev
          libgtest-dev nlohmann-json3-dev libcli11-dev libpng-dev
          blender        # the test that imports our .vdb sequences (tests/test_blender.cpp)
          clang libclang-rt-14-dev # the ASan/UBSan build and the libFuzzer targets (docs/errors.md)
          "$@")
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -ne 0 ]; then
  echo "handvdb: missing Debian packages: ${missing[*]} (run as root or: sudo apt-get install ${missing[*]})" >&2
  exit 1
fi
echo "handvdb: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
