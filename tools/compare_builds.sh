#!/usr/bin/env bash
# Render time of the same scenes by two or more builds, alternating build by build so that a
# change in the machine's load hits them all alike; one thread pinned to one core. Prints, per
# scene, each build's mean render seconds, its individual runs and its ratio to the first build.
#   tools/compare_builds.sh [-r ROUNDS] [-s WxHxSPP] BUILD_DIR... -- SCENE...
#   e.g. tools/compare_builds.sh /tmp/before/build build -- scenes/cornell.json scenes/spheres.json
# NT_RENDER_ARGS adds render flags to every run (e.g. "--sampler independent" when the builds'
# defaults differ).
set -euo pipefail
rounds=5 size=256x256x32
while getopts "r:s:" o; do
    case $o in
        r) rounds=$OPTARG ;;
        s) size=$OPTARG ;;
        *) exit 2 ;;
    esac
done
shift $((OPTIND - 1))
builds=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do builds+=("$1"); shift; done
[ $# -gt 0 ] && shift
[ ${#builds[@]} -ge 1 ] && [ $# -ge 1 ] || { sed -n 2,6p "$0"; exit 2; }
IFS=x read -r w h spp <<<"$size"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
for scene in "$@"; do
    for _ in $(seq "$rounds"); do
        for b in "${builds[@]}"; do
            s=$(taskset -c 0 "$b/ntraycer" render "$scene" -o "$out/x.pfm" --width "$w" --height "$h" \
                --spp "$spp" --threads 1 ${NT_RENDER_ARGS:-} 2>&1 | grep -o "render [0-9.]*s" | tr -dc '0-9.')
            echo "$b $s"
        done
    done | awk -v scene="$scene" '
        { if (!($1 in n)) order[k++] = $1; sum[$1] += $2; n[$1]++; runs[$1] = runs[$1] " " $2 }
        END {
            print scene
            for (i = 0; i < k; i++) {
                b = order[i]; mean = sum[b] / n[b]; if (i == 0) first = mean
                printf "  %-40s %.4f s  x%.3f  (%s )\n", b, mean, mean / first, runs[b]
            }
        }'
done
