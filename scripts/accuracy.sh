#!/usr/bin/env bash
# Regenerates docs/accuracy/: the convergence study of three shipped scenes, with the plots the
# study draws itself (SVG). About 3-4 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
for s in cornell caustic imported; do
  ./build/ntraycer study "scenes/$s.json" --out "docs/accuracy/$s" --width 128 --height 128 --spp-max 256 \
    --reference-spp 4096
done
rm -f docs/accuracy/*/reference-*.exr  # cached references: large, regenerated on demand
