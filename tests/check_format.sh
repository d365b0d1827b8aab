#!/usr/bin/env bash
# Fails if a C++ file of the repository differs from what clang-format (the repo's .clang-format)
# makes of it, naming the files. Fix with: clang-format -i FILE...
set -euo pipefail
cd "${1:-$(dirname "$0")/..}"
bad=()
while IFS= read -r -d '' f; do
    clang-format --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done < <(find include src tests bench fuzz \( -name '*.cpp' -o -name '*.h' -o -name '*.inc' \) -print0 | sort -z)
if [ ${#bad[@]} -gt 0 ]; then
    echo "clang-format: ${#bad[@]} file(s) not formatted: ${bad[*]}"
    echo "run: clang-format -i ${bad[*]}"
    exit 1
fi
echo "clang-format: every C++ file formatted"
