#!/usr/bin/env bash
# Installs the Debian 12 packages ntraycer builds and tests with (nothing else is downloaded).
set -euo pipefail
packages=(
  cmake g++ make pkg-config clang libclang-rt-14-dev clang-format
  nlohmann-json3-dev libglm-dev libopenimageio-dev libopenexr-dev libtbb-dev libcli11-dev doctest-dev
  libtinygltf-dev libtinyobjloader-dev libdraco-dev libmeshoptimizer-dev
  openimageio-tools  # OpenImageIO's CMake config refuses to load without /usr/bin/iconvert (Debian 12)
  python3 python3-jsonschema python3-imath python3-numpy  # numpy: tools/embree_far_origin.py (CTest)
  slurm-wlm munge
  libembree-dev
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all packages present"
  exit 0
fi
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "install-deps: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
