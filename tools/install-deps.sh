#!/usr/bin/env bash
# Installs what building and testing epirect needs on Debian 12, only the
# packages that are missing. Run as root (or with sudo available).
#   bash tools/install-deps.sh
set -euo pipefail

pkgs=(gcc libc6-dev meson ninja-build pkg-config python3 libpng-dev libjpeg62-turbo-dev libyaml-dev libcmocka-dev
      gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm
      gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user
      clang libclang-rt-14-dev cppcheck clang-tidy)   # fuzz targets (libFuzzer) and static checks

missing=()
for p in "${pkgs[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done
if [ ${#missing[@]} -eq 0 ]; then
    echo "install-deps: all packages present"
    exit 0
fi

sudo=()
if [ "$(id -u)" -ne 0 ]; then
    sudo=(sudo)
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update
"${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${missing[@]}"
