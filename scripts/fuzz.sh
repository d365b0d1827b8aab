#!/usr/bin/env bash
# Runs every libFuzzer target for a bounded time under ASan + UBSan, seeded from the repository's
# scenes and models. Usage: scripts/fuzz.sh [seconds per target, default 60] [build folder]
# The build folder must be configured with clang and -DNT_FUZZ=ON (scripts/test.sh does that).
# Crashes are saved in BUILD/fuzz/artifacts/; a summary line per target is printed.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
build="${2:-build-san}"
jobs="$(nproc)"
cmake --build "$build" -j"$jobs" --target fuzz_scene_json fuzz_gltf fuzz_glb fuzz_obj >/dev/null
declare -A seeds=(
  [scene_json]="scenes/*.json scenes/hard/*.json tests/data/bad/*.json"
  [gltf]="assets/blender/*.gltf tests/data/gltf/*.gltf tests/data/bad_models/*.gltf"
  [glb]="assets/blender/*.glb tests/data/gltf/*.glb tests/data/bad_models/*.glb"
  [obj]="assets/blender/*.obj tests/data/gltf/*.obj tests/data/bad_models/*.obj"
)
status=0
export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
run_target() {
  local t="$1" corpus="$build/fuzz/corpus/$1" art="$build/fuzz/artifacts/$1/"
  mkdir -p "$corpus" "$art"
  # shellcheck disable=SC2086
  cp -n ${seeds[$t]} tests/data/fuzz/$t/* "$corpus"/ 2>/dev/null || true
  local log="$build/fuzz/$t.log"
  if "$build/fuzz_$t" "$corpus" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=3072 \
      -max_len=65536 -print_final_stats=1 -artifact_prefix="$art" >"$log" 2>&1; then
    local execs
    execs="$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')"
    echo "fuzz: $t: ${execs} executions in ${seconds}s, no crash (corpus $(ls "$corpus" | wc -l) files)"
  else
    echo "fuzz: $t: CRASH, see $log and $art"
    grep -m5 -E "ERROR|SUMMARY|runtime error" "$log" || true
    return 1
  fi
}
pids=()
for t in scene_json gltf glb obj; do
  run_target "$t" & pids+=($!)
  # at most $jobs targets at once
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do sleep 1; done
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
exit $status
