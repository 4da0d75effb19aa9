#!/bin/bash
# kcacc sweep `quick_grid`: queue the 4-task array, then the report after it.
# Extra arguments go to the array's sbatch (e.g. --qos=...).
set -euo pipefail
SWEEP_DIR='<DIR>'
array="$(sbatch --parsable "$@" "$SWEEP_DIR/array.sbatch")"
array="${array%%;*}"
collect="$(sbatch --parsable --dependency=afterany:"$array" "$SWEEP_DIR/collect.sh")"
collect="${collect%%;*}"
echo "submitted array job $array (4 tasks) and collect job $collect (runs after it)"
echo "watch: squeue -j $array,$collect   logs: $SWEEP_DIR/logs/"
