#!/usr/bin/env bash
# Installs the Debian 12 packages alight needs, only those that are missing. Idempotent.
# Extra packages for one task come as arguments (`make eval-photos` asks for opencv-doc).
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config clang
  libopencv-dev libopencv-contrib-dev libeigen3-dev libceres-dev
  libavcodec-dev libavutil-dev libswscale-dev libx264-dev
  libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev libyaml-cpp-dev
  libgtest-dev libgmock-dev libbenchmark-dev libplplot-dev plplot-driver-cairo
 "$@"
)
missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
