#!/usr/bin/env bash
# Command 2 of the README: build and run the whole test suite — the Release build (GCC), then
# everything again built by clang under AddressSanitizer + UndefinedBehaviorSanitizer with the
# libFuzzer targets, their regression files, and a short fuzzing run of every target
# (NT_FUZZ_SECONDS per target, default 15; skip the sanitizer half with NT_NO_SANITIZE=1).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="$(nproc)"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DNT_WERROR=ON >/dev/null
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure -j"$jobs"
# A one-node Slurm cluster renders a frame as array-job parts plus a merge job (as root; it skips
# when not root, except under CI=true, where a skip would hide a broken setup and fails instead).
NT_REQUIRE_SLURM="${NT_REQUIRE_SLURM:-${CI:+1}}" bash tests/slurm/cluster_test.sh build/ntraycer
if [ "${NT_NO_SANITIZE:-0}" != "1" ]; then
  # -O1 -g1: sanitizer builds compile faster and still run the statistical tests quickly.
  cmake -S . -B build-san -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" -DNT_WERROR=ON -DNT_SANITIZE=address,undefined \
    -DNT_FUZZ=ON >/dev/null
  cmake --build build-san -j"$jobs" --target ntraycer_tests ntraycer fuzz_scene_json fuzz_gltf \
    fuzz_glb fuzz_obj
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ASAN_OPTIONS=detect_leaks=1 \
    ctest --test-dir build-san --output-on-failure -j"$jobs" -E '^bench\.'
  bash scripts/fuzz.sh "${NT_FUZZ_SECONDS:-15}" build-san
fi
