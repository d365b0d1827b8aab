#!/usr/bin/env bash
# Renders one frame on a Slurm cluster: an sbatch array job renders the parts (one per task) into
# a folder next to the output, and a merge job that depends on it (afterok) combines them.
#
#   tools/slurm/submit.sh SCENE --parts N --out FRAME [options] [-- extra ntraycer render flags]
#
#   --parts N          number of array tasks (parts)
#   --out FRAME        final image (any output format); parts go to FRAME.parts/
#   --split samples    each task renders share i/N of the samples of every pixel (default)
#   --split tiles      each task renders band i/N of the image rows
#   --threads T        threads per task = --cpus-per-task (default 2)
#   --mem SIZE         memory per task for sbatch (default 4G; also ntraycer --max-memory)
#   --time LIMIT       Slurm time limit per task (default 1:00:00)
#   --partition P      Slurm partition (default: the cluster's default)
#   --ntraycer PATH    the ntraycer binary, on the shared filesystem (default: next to this
#                      repository's build/, or ntraycer on PATH)
#   --wait             wait for the merge job and exit with its status
#
# Assumptions: SCENE, its assets, FRAME's folder and the binary are on a filesystem every node
# sees at the same path, and every node runs the same ntraycer build (merge refuses parts of
# other versions or scenes and flags parts whose statistics disagree). Prints the two job ids.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
scene="" parts="" out="" split="samples" threads=2 mem="4G" limit="1:00:00" partition="" wait=0
exe=""
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --parts) parts="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --split) split="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    --mem) mem="$2"; shift 2 ;;
    --time) limit="$2"; shift 2 ;;
    --partition) partition="$2"; shift 2 ;;
    --ntraycer) exe="$2"; shift 2 ;;
    --wait) wait=1; shift ;;
    --) shift; extra=("$@"); break ;;
    -*) echo "submit.sh: unknown option $1" >&2; exit 2 ;;
    *) [ -z "$scene" ] || { echo "submit.sh: one scene only" >&2; exit 2; }; scene="$1"; shift ;;
  esac
done
usage() { echo "submit.sh: $1 (see the comment at the top of $0)" >&2; exit 2; }
[ -n "$scene" ] || usage "no scene given"
[ -f "$scene" ] || usage "scene $scene does not exist"
[[ "$parts" =~ ^[1-9][0-9]*$ ]] || usage "--parts needs a positive number"
[ -n "$out" ] || usage "--out is required"
[ "$split" = samples ] || [ "$split" = tiles ] || usage "--split is samples or tiles"
[[ "$threads" =~ ^[1-9][0-9]*$ ]] || usage "--threads needs a positive number"
if [ -z "$exe" ]; then
  if [ -x "$here/../../build/ntraycer" ]; then exe="$here/../../build/ntraycer"; else exe="$(command -v ntraycer || true)"; fi
fi
[ -n "$exe" ] && [ -x "$exe" ] || usage "no ntraycer binary (use --ntraycer PATH)"
command -v sbatch >/dev/null || usage "sbatch not found: is this a Slurm submit host?"
abs() { (cd "$(dirname "$1")" && echo "$(pwd)/$(basename "$1")"); }
exe="$(abs "$exe")"
scene="$(abs "$scene")"
mkdir -p "$(dirname "$out")"
out="$(abs "$out")"
dir="$out.parts"
mkdir -p "$dir/logs"
rm -f "$dir"/part-*.exr
flag="--samples"
[ "$split" = tiles ] && flag="--tile"
quoted_extra=""
for a in "${extra[@]+"${extra[@]}"}"; do quoted_extra+=" $(printf '%q' "$a")"; done
part_arg=()
[ -n "$partition" ] && part_arg=(--partition="$partition")

cat >"$dir/render.sbatch" <<JOB
#!/usr/bin/env bash
#SBATCH --job-name=ntraycer-parts
#SBATCH --array=0-$((parts - 1))
#SBATCH --cpus-per-task=$threads
#SBATCH --mem=$mem
#SBATCH --time=$limit
#SBATCH --output=$dir/logs/part-%a.log
set -euo pipefail
i="\$SLURM_ARRAY_TASK_ID"
exec $(printf '%q' "$exe") render $(printf '%q' "$scene") -o "$dir/part-\$i.exr" $flag "\$i/$parts" \\
  --threads $threads --max-memory $mem -q$quoted_extra
JOB
cat >"$dir/merge.sbatch" <<JOB
#!/usr/bin/env bash
#SBATCH --job-name=ntraycer-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=$mem
#SBATCH --time=$limit
#SBATCH --output=$dir/logs/merge.log
set -euo pipefail
exec $(printf '%q' "$exe") merge "$dir"/part-*.exr -o $(printf '%q' "$out")
JOB
render_id="$(sbatch --parsable "${part_arg[@]+"${part_arg[@]}"}" "$dir/render.sbatch")"
render_id="${render_id%%;*}"
merge_id="$(sbatch --parsable "${part_arg[@]+"${part_arg[@]}"}" --dependency=afterok:"$render_id" \
  --kill-on-invalid-dep=yes "$dir/merge.sbatch")"
merge_id="${merge_id%%;*}"
echo "submit.sh: render array job $render_id ($parts parts, $split split), merge job $merge_id -> $out"
if [ "$wait" = 1 ]; then
  # Poll: sbatch --wait would need the job to be submitted with it; the merge runs after the array.
  while squeue -h -j "$render_id,$merge_id" 2>/dev/null | grep -q .; do sleep 1; done
  state="$(sacct -n -X -j "$merge_id" -o State 2>/dev/null | head -1 | tr -d ' ' || true)"
  if [ -f "$out" ] && grep -q "merged" "$dir/logs/merge.log" 2>/dev/null; then
    echo "submit.sh: done: $out"
  else
    echo "submit.sh: the merge did not produce $out${state:+ (state $state)}; see $dir/logs/" >&2
    exit 1
  fi
fi
