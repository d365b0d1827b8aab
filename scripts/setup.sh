#!/usr/bin/env bash
# Command 1 of the README: install dependencies, build Release, render scenes/cornell.json.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
./build/ntraycer render scenes/cornell.json -o cornell.png
echo "setup: rendered cornell.png with ./build/ntraycer"
