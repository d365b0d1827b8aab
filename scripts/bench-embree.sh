#!/usr/bin/env bash
# BVH build and traversal against Embree 3 (Debian's libembree-dev) on the meshes and ray kinds of
# the performance issue: 100k triangles (half bumpy sphere, half random "foliage"), 1M and 4M
# bumpy spheres; primary and incoherent (cosine bounce) rays; 1 and 2 threads. Ratios are
# ours / Embree measured in the same run, each traversal timed NT_REPEATS times (default 3), ours and
# Embree's alternating; medians. With NT_ROBUST_TOO=1 every run also traces with a second Embree
# scene in its robust mode (--embree-robust-too), so both references are measured in one process.
# Usage: scripts/bench-embree.sh [build folder]
set -euo pipefail
cd "$(dirname "$0")/.."
b="${1:-build}"
for spec in "100000 0.5" "1000000 0" "4000000 0"; do
  set -- $spec
  for kind in primary incoherent; do
    echo "== $1 triangles (foliage $2), $kind rays"
    "$b/ntraycer_bench" --triangles "$1" --foliage "$2" --ray-kind "$kind" --ray-count 1000000 \
      --embree ${NT_ROBUST_TOO:+--embree-robust-too} --repeats "${NT_REPEATS:-3}" --threads "$(nproc)" |
      grep -E "bvh build|embree build|ours /|agreement"
  done
done
