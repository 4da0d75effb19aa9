#!/bin/bash
# kcacc sweep `quick_grid`: the combined report of every job that has results.
# After the array: sbatch --dependency=afterany:<array job id> <DIR>/collect.sh
# (afterany: it runs even if some tasks failed, and lists those.) Also runs as a plain script.
#SBATCH --job-name=kcac-quick_grid-collect
#SBATCH --chdir=<DIR>
#SBATCH --output=<DIR>/logs/collect_%j.out
#SBATCH --partition=cpu
#SBATCH --cpus-per-task=1
set -euo pipefail
SWEEP_DIR='<DIR>'
KCACC="${KCACC:-/opt/kcac/bin/kcacc}"
cd "$SWEEP_DIR"
# Jobs that have not finished are listed; every grid point with results is reported
# (one line per point, its seeds pooled; points/ links each point to its jobs).
unfinished=()
while IFS=$'\t' read -r index id seed plan dir; do
    [ "$index" = index ] && continue
    grep -q '"event":"finished"' "$dir/seed_$seed/events.jsonl" 2>/dev/null || unfinished+=("#$index($id)")
done <jobs.tsv
if [ ${#unfinished[@]} -gt 0 ]; then
    echo "kcac sweep: ${#unfinished[@]} job(s) have not finished: ${unfinished[*]}" >&2
fi
points=()
while IFS=$'\t' read -r index dir jobs; do
    [ "$index" = index ] && continue
    if compgen -G "$dir/seed_*/episodes.csv" >/dev/null; then points+=("$dir"); fi
done <points.tsv
if [ ${#points[@]} -eq 0 ]; then
    echo "kcac sweep: no job has results yet" >&2
    exit 1
fi
exec "$KCACC" report "${points[@]}" --out report
