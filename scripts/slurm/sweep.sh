#!/usr/bin/env bash
# Runs a graspopt sweep on a Slurm cluster: one shard per array task, then a merge.
#
#   scripts/slurm/sweep.sh SCENARIO.toml SHARDS OUT.csv|OUT.parquet [sbatch options…]
#
# Submits
#   1. an array job of SHARDS tasks; task K runs
#        graspopt sweep SCENARIO --resume --shard K/SHARDS -o OUT.parts/part.K.EXT
#      (EXT = csv or parquet, that of OUT) so a task that is requeued (preempted, node
#      failure, `scontrol requeue`) continues from the rows it already wrote (the finished
#      row groups, for Parquet) instead of starting again;
#   2. a job that starts once every task has succeeded (afterok) and runs
#        graspopt merge --scenario SCENARIO OUT OUT.parts/part.*.EXT
#      which joins the shard tables (checking columns, gaps and overlaps; Parquet parts by
#      copying their row groups) and, when the scenario has [select], merges the shards' best
#      lists (CSV in both cases) into OUT.best.csv.
# It waits for the merge job (sbatch --wait) and exits with its status. The sbatch options
# (partition, --time, --cpus-per-task, --requeue, …) apply to both jobs; each task uses
# $SLURM_CPUS_PER_TASK threads (1 when --cpus-per-task is not given).
#
# It runs $GRASPOPT when set, else the graspopt on PATH, and works from any current folder:
# paths are made absolute before submission, and the jobs run in OUT.parts/ (logs there too).
set -euo pipefail

die() { echo "sweep.sh: $*" >&2; exit 2; }

# The job steps (this file is also the batch script of both jobs).
case "${1:-}" in
_task)
    # _task GRASPOPT SCENARIO SHARDS PARTS EXT
    k="$SLURM_ARRAY_TASK_ID"
    exec "$2" sweep "$3" --quiet --resume --threads "${SLURM_CPUS_PER_TASK:-1}" \
        --shard "$k/$4" -o "$5/part.$(printf %05d "$k").$6"
    ;;
_merge)
    # _merge GRASPOPT SCENARIO SHARDS PARTS OUT EXT
    parts=()
    for ((k = 0; k < $4; k++)); do parts+=("$5/part.$(printf %05d "$k").$7"); done
    status=0
    "$2" merge --scenario "$3" "$6" "${parts[@]}" || status=$?
    # What the submitting script reads: sbatch --wait does not tell a merge job that was
    # cancelled before it ran (a failed task) from one that succeeded.
    echo "$status" >"$5/merge.status"
    exit "$status"
    ;;
esac

[[ $# -ge 3 ]] || die "usage: sweep.sh SCENARIO.toml SHARDS OUT.csv|OUT.parquet [sbatch options…]"
scenario="$1" shards="$2" out="$3"
shift 3
[[ "$shards" =~ ^[1-9][0-9]*$ ]] || die "SHARDS must be a whole number ≥ 1, got '$shards'"
[[ -f "$scenario" ]] || die "no scenario file '$scenario'"
case "$out" in
*.csv) ext=csv ;;
*.parquet) ext=parquet ;;
*) die "OUT must end in .csv or .parquet, got '$out'" ;;
esac
command -v sbatch >/dev/null || die "sbatch is not on PATH: is this a Slurm login node?"

exe="${GRASPOPT:-graspopt}"
if [[ "$exe" != */* ]]; then
    found="$(command -v "$exe")" || die "'$exe' is not on PATH (set GRASPOPT to the binary)"
    exe="$found"
fi
[[ -x "$exe" ]] || die "'$exe' is not an executable (GRASPOPT)"
exe="$(realpath "$exe")"
scenario="$(realpath "$scenario")"
out="$(realpath -m "$out")"
self="$(realpath "${BASH_SOURCE[0]}")"
parts="${out%.*}.parts"
mkdir -p "$parts"
# Fail here, not in SHARDS tasks, on a bad scenario.
"$exe" check "$scenario" || die "$scenario does not validate"

name="$(basename "${out%.*}")"
array=$(sbatch --parsable --job-name="$name.sweep" --array="0-$((shards - 1))" \
    --chdir="$parts" --output="$parts/slurm-%A_%a.out" "$@" \
    "$self" _task "$exe" "$scenario" "$shards" "$parts" "$ext")
array="${array%%;*}"
echo "sweep.sh: array job $array: $shards shards of $scenario into $parts/"

# --wait: sbatch returns when the merge job has ended. If a task fails for good, the
# dependency can never be met and Slurm cancels the merge (kill-on-invalid-dep); sbatch may
# then return 0, so the merge job's own status file is what decides.
log="$parts/slurm-merge.out"
rm -f "$parts/merge.status" "$log"
set +e
merge=$(sbatch --parsable --wait --job-name="$name.merge" --dependency="afterok:$array" \
    --kill-on-invalid-dep=yes --chdir="$parts" --output="$log" "$@" \
    "$self" _merge "$exe" "$scenario" "$shards" "$parts" "$out" "$ext")
waited=$?
set -e
[[ -f "$log" ]] && cat "$log"
if [[ -f "$parts/merge.status" ]]; then
    status="$(cat "$parts/merge.status")"
else
    echo "sweep.sh: the merge job ${merge%%;*} did not run: a shard task failed (see $parts/slurm-${array}_*.out)" >&2
    status=$((waited == 0 ? 1 : waited))
fi
if [[ "$status" -ne 0 ]]; then
    echo "sweep.sh: the merge did not succeed (status $status); see $parts/slurm-*.out" >&2
    exit "$status"
fi
echo "sweep.sh: merged into $out"
