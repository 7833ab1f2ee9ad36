#!/usr/bin/env bash
# Unpacks the sample pictures of Debian's python3-skimage package into build/photos/skimage, for
# `alight eval ellipses --truth data/photos/skimage_samples.yaml`. The package is only downloaded
# and unpacked (dpkg -x), not installed: its Python dependencies are not needed. Idempotent.
set -euo pipefail
dest="${1:-build/photos}"
data="$dest/skimage/usr/lib/python3/dist-packages/skimage/data"
if [ -f "$data/coins.png" ]; then
  exit 0
fi
mkdir -p "$dest"
cd "$dest"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
if ! apt-get download -qq python3-skimage 2>/dev/null; then
  $SUDO apt-get update -qq
  apt-get download -qq python3-skimage
fi
deb=$(ls -t python3-skimage_*.deb | head -1)
dpkg -x "$deb" skimage
rm -f "$deb"
echo "fetch-skimage-photos: unpacked $deb into $dest/skimage"
