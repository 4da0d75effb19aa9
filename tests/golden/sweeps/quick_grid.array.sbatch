#!/bin/bash
# kcacc sweep `quick_grid`: 4 jobs of curriculum `quickstart`.
# Written by `kcacc sweep --slurm`; regenerate it rather than editing it.
# Submit: sbatch <DIR>/array.sbatch   (or <DIR>/submit.sh: this, then the report)
# Array task i runs the job with index i in jobs.tsv:
#   kcacc run <plan> --seed <seed> --out <dir> --resume
# --resume: a requeued or resubmitted task continues from its last checkpoint, and a
# finished job returns at once. Set KCACC=/path/to/kcacc to run another binary.
#SBATCH --job-name=kcac-quick_grid
#SBATCH --array=0-3%2
#SBATCH --requeue
#SBATCH --chdir=<DIR>
#SBATCH --output=<DIR>/logs/%A_%a.out
#SBATCH --open-mode=append
#SBATCH --partition=cpu
#SBATCH --time=0:30:00
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
set -euo pipefail
SWEEP_DIR='<DIR>'
KCACC="${KCACC:-/opt/kcac/bin/kcacc}"
: "${SLURM_ARRAY_TASK_ID:?submit this script with sbatch: it is a job array}"
cd "$SWEEP_DIR"
line="$(awk -F '\t' -v i="$SLURM_ARRAY_TASK_ID" 'NR > 1 && $1 == i { print; exit }' jobs.tsv)"
if [ -z "$line" ]; then
    echo "kcac sweep: no job with index $SLURM_ARRAY_TASK_ID in $SWEEP_DIR/jobs.tsv" >&2
    exit 2
fi
IFS=$'\t' read -r index id seed plan dir <<<"$line"
echo "kcac sweep quick_grid: array task $SLURM_ARRAY_TASK_ID of job ${SLURM_ARRAY_JOB_ID:-?} = job $id (seed $seed) on $(hostname), restart ${SLURM_RESTART_COUNT:-0}"
exec "$KCACC" run "$plan" --seed "$seed" --out "$dir" --resume
