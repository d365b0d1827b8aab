#!/usr/bin/env bash
# Regenerates docs/accuracy/: the convergence study of three shipped scenes, with plots
# (needs python3-matplotlib). About 3-4 minutes on 2 cores.
set -euo pipefail
py=python3
[ -x /usr/bin/python3 ] && py=/usr/bin/python3  # Debian's python, where python3-matplotlib lives
cd "$(dirname "$0")/.."
for s in cornell caustic imported; do
  ./build/ntraycer study "scenes/$s.json" --out "docs/accuracy/$s" --width 128 --height 128 --spp-max 256 \
    --reference-spp 4096
  "$py" tools/plot_study.py "docs/accuracy/$s"
done
rm -f docs/accuracy/*/reference-*.exr  # cached references: large, regenerated on demand
