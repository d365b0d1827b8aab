#!/usr/bin/env bash
# Prints a SHA-256 per shipped scene and model (rendered small to PFM, which holds no metadata)
# and per bench ray set (NTHITS1 per-ray results), so that a refactoring can show that every
# image and per-ray result is byte-identical: run before and after, then diff the two outputs.
#   tools/golden.sh build > before.txt ; ... ; tools/golden.sh build > after.txt ; diff before.txt after.txt
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
render() {  # name, then the render arguments
    local name="$1"; shift
    "$build/ntraycer" render "$@" -o "$tmp/out.pfm" -q --threads 2 >/dev/null 2>&1 || echo "$name: exit $?"
    [ -f "$tmp/out.pfm" ] && echo "$(sha256sum < "$tmp/out.pfm" | cut -c1-16)  $name"
    rm -f "$tmp/out.pfm"
}
for s in scenes/*.json scenes/hard/*.json; do
    render "$s" "$s" --width 64 --height 48 --spp 8
    render "$s sobol" "$s" --width 32 --height 24 --spp 4 --sampler sobol
done
for m in assets/blender/*.glb assets/blender/*.obj tests/data/gltf/*.gltf; do
    [ -f "$m" ] && render "$m" "$m" --width 48 --height 48 --spp 4
done
for i in bsdf nee mis; do
    render "cornell $i generic" scenes/cornell.json --width 32 --height 32 --spp 4 --integrator "$i" --generic
done
for kind in primary incoherent shell; do
    "$build/ntraycer_bench" --triangles 30000 --foliage 0.5 --ray-kind "$kind" --ray-count 20000 \
        --out "$tmp/hits" >/dev/null 2>&1
    echo "$(sha256sum < "$tmp/hits" | cut -c1-16)  bench $kind"
done
