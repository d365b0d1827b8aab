#!/usr/bin/env bash
# Mutation check of the core math: applies one-line bugs of the kind a developer could make, one
# at a time, to a copy of the tree at HEAD, builds it, runs the test suite's unit tests and
# reports which mutants survive (the suite stayed green with the bug in). A survivor is a
# missing test. Each mutant rebuilds what includes the mutated file, so a run takes minutes per
# mutant; it is a script to run before a release or after changing the tests, not a CTest.
#
# Usage: tools/mutants.sh [MUTANT ...]    (default: all; names below)
# Prints one line per mutant, "killed" or "SURVIVED", and exits 1 if any survived.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d /tmp/nt-mutants.XXXXXX)"
trap 'git -C "$repo" worktree remove --force "$work/tree" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
git -C "$repo" worktree add --detach "$work/tree" HEAD >/dev/null 2>&1
tree="$work/tree"

# name | file | exact text | replacement   (the text must occur exactly once in the file)
mutants=(
  "edge_sign|include/ntraycer/geometry/watertight.h|(u < 0.f \|\| v < 0.f|(u <= 0.f \|\| v < 0.f"
  "srgb_exponent|src/io/image_output.cpp|std::pow(x, 1.f / 2.4f)|std::pow(x, 1.f / 2.2f)"
  "checksum_block|src/job/checkpoint.cpp|return fnv1a64(bytes.substr(0, end));|return fnv1a64(bytes.substr(0, end - std::min<size_t>(end, 1024)));"
  "power_square|include/ntraycer/core/sampling.h|float f = pdf_f * pdf_f, g|float f = pdf_f, g"
  "roulette_weight|include/ntraycer/render/path_tracer.h|            beta /= q;|            (void)q;"
  "merge_count|src/job/merge.cpp|N[gi] += n;|N[gi] += 1;"
)

cmake -S "$tree" -B "$work/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
survivors=0
for m in "${mutants[@]}"; do
  IFS='|' read -r name file from to <<<"$(printf '%s' "$m" | sed 's/\\|/\x01/g')"
  from="${from//$'\x01'/|}"
  to="${to//$'\x01'/|}"
  if [ $# -gt 0 ] && [[ " $* " != *" $name "* ]]; then continue; fi
  git -C "$tree" checkout -q -- .
  if ! python3 - "$tree/$file" "$from" "$to" <<'EOF'
import sys
path, a, b = sys.argv[1:]
s = open(path).read()
if s.count(a) != 1:
    sys.exit(f"{path}: the mutant's text occurs {s.count(a)} times")
open(path, "w").write(s.replace(a, b))
EOF
  then
    echo "$name: not applied (the code changed; update tools/mutants.sh)"
    survivors=$((survivors + 1))
    continue
  fi
  if ! cmake --build "$work/build" -j"$(nproc)" --target ntraycer_tests >"$work/build.log" 2>&1; then
    echo "$name: killed (does not compile)"
    continue
  fi
  if (cd "$tree" && "$work/build/ntraycer_tests" -nv >"$work/test.log" 2>&1); then
    echo "$name: SURVIVED ($file)"
    survivors=$((survivors + 1))
  else
    # the test case whose check failed first (doctest prints its name above each ERROR)
    killer="$(awk '/TEST CASE:/ {tc = $0} /ERROR:/ {print tc; exit}' "$work/test.log" |
      sed 's/^TEST CASE: *//')"
    echo "$name: killed by ${killer:-a crash or a failed REQUIRE}"
  fi
done
git -C "$tree" checkout -q -- .
exit $((survivors > 0))
