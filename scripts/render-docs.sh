#!/usr/bin/env bash
# Renders the README's images from the shipped scenes with their own settings.
set -euo pipefail
cd "$(dirname "$0")/.."
for s in cornell spheres materials pbr_sweep textured foliage; do
  ./build/ntraycer render "scenes/$s.json" -o "docs/images/$s.jpg"
done
