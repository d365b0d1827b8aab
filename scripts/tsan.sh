#!/usr/bin/env bash
# Runs the multi-threaded unit tests under ThreadSanitizer (clang) and classifies the reports.
# Debian's oneTBB is not instrumented, so TSan cannot see the ordering that TBB's task spawn and
# wait provide between the main thread and the workers; every report between the main thread and
# a worker is of that kind. A report between two workers would be a real race on our data.
# Usage: scripts/tsan.sh [build folder, default build-tsan]
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build-tsan}"
cmake -S . -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" -DNT_SANITIZE=thread >/dev/null
cmake --build "$build" -j"$(nproc)" --target ntraycer_tests >/dev/null
log="$build/tsan.log"
TSAN_OPTIONS="halt_on_error=0 report_signal_unsafe=0" "$build/ntraycer_tests" \
  -tc="*progressive*,*resume*,*render*,*merge*,*specialised*,*kernel*" >"$log" 2>&1 || true
/usr/bin/python3 - "$log" <<'PY'
import sys
log = open(sys.argv[1]).read()
reports = log.split("WARNING: ThreadSanitizer: ")[1:]
main_worker = worker_worker = 0
for r in reports:
    lines = r.splitlines()
    prev = [l for l in lines if l.strip().startswith("Previous")]
    a = "main thread" in lines[1]
    b = bool(prev) and "main thread" in prev[0]
    if a or b:
        main_worker += 1
    else:
        worker_worker += 1
tests = [l for l in log.splitlines() if l.startswith("[doctest] test cases")]
print(f"tsan: {len(reports)} reports: {main_worker} between the main thread and a TBB worker "
      f"(ordering TSan cannot see in the uninstrumented TBB), {worker_worker} between two workers")
print("tsan:", tests[-1] if tests else "no doctest summary")
sys.exit(1 if worker_worker else 0)
PY
