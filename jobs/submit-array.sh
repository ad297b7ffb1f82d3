#!/usr/bin/env bash
# jobs/submit-array.sh - submit the chunked sweep: jobs/array.sbatch as a job array and
# jobs/merge.sbatch after it (--dependency=afterok:<array job id>), so nobody has to
# copy a job id by hand.
#
#   jobs/submit-array.sh [-n CHUNKS] [--] [SWEEP RUN ARGS...]
#   e.g. jobs/submit-array.sh -n 8 --grid g.toml --out cube.nc --set N=161
#
#   -n CHUNKS   split into CHUNKS array tasks (--array=0-(CHUNKS-1)); without it, the
#               '#SBATCH --array' line of jobs/array.sbatch decides
#   ARRAY_SBATCH_OPTS / MERGE_SBATCH_OPTS   extra sbatch options for either job,
#               e.g. ARRAY_SBATCH_OPTS="--time=02:00:00 --ntasks=2"
#
# Run it from the directory the logs and relative paths belong to, with the venv
# active (or STEMSWEEP_VENV set in the templates).  Prints, on stdout,
#   ARRAY_JOB_ID=<id> MERGE_JOB_ID=<id>
# If a chunk fails, the merge is cancelled (--kill-on-invalid-dep=yes) instead of
# waiting forever; fix, resubmit the failed chunks (NCHUNKS=N sbatch --array=K ...)
# and the merge (sbatch --dependency=afterok:<new id> jobs/merge.sbatch ARGS).
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ARRAY_SCRIPT=${ARRAY_SCRIPT:-$HERE/array.sbatch}
MERGE_SCRIPT=${MERGE_SCRIPT:-$HERE/merge.sbatch}

usage() { sed -n '6,12p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
CHUNKS=""
while [ $# -gt 0 ]; do
  case "$1" in
    -n) [ $# -ge 2 ] || usage; CHUNKS=$2; shift 2 ;;
    -n*) CHUNKS=${1#-n}; shift ;;
    -h|--help) usage ;;
    --) shift; break ;;
    *) break ;;
  esac
done
command -v sbatch >/dev/null || { echo "submit-array.sh: sbatch not found (not on a Slurm login node?)" >&2; exit 2; }

array_opts=()
merge_env=ALL
if [ -n "$CHUNKS" ]; then
  [[ "$CHUNKS" =~ ^[1-9][0-9]*$ ]] || { echo "submit-array.sh: -n $CHUNKS: need a positive integer" >&2; exit 2; }
  array_opts+=(--array="0-$((CHUNKS - 1))")
  merge_env=ALL,NCHUNKS=$CHUNKS
fi

# shellcheck disable=SC2086
aid=$(sbatch --parsable "${array_opts[@]}" ${ARRAY_SBATCH_OPTS:-} "$ARRAY_SCRIPT" "$@")
aid=${aid%%;*}                               # --parsable prints "id" or "id;cluster"
echo "submit-array.sh: array job $aid (${ARRAY_SCRIPT##*/} ${array_opts[*]:-as in its #SBATCH --array})" >&2
# shellcheck disable=SC2086
if ! mid=$(sbatch --parsable --dependency="afterok:$aid" --kill-on-invalid-dep=yes \
             --export="$merge_env" ${MERGE_SBATCH_OPTS:-} "$MERGE_SCRIPT" "$@"); then
  echo "submit-array.sh: submitting the merge failed; cancelling array job $aid" >&2
  scancel "$aid" || true
  exit 1
fi
mid=${mid%%;*}
echo "submit-array.sh: merge job $mid (${MERGE_SCRIPT##*/}, starts when every task of $aid has succeeded)" >&2
echo "ARRAY_JOB_ID=$aid MERGE_JOB_ID=$mid"
