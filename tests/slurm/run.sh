#!/usr/bin/env bash
# `make slurm-test`: the README's Slurm recipe ("Splitting a run over machines") on a real
# one-node Slurm cluster started here. Installs slurm-wlm and munge if missing, starts munged,
# slurmctld and slurmd with a configuration in a temporary directory (one node: this machine's
# hostname, 2 CPUs), submits the README's job script as a 4-task array of a small sweep with
# --cpus-per-task=1, SIGKILLs one task midway and requeues it (its --resume continues the
# shard), merges the shards with the README's merge command, compares every CSV with the
# unsharded run, and stops every daemon it started, by PID.
#
# Exit codes: 0 passed; 1 failed; 77 Slurm cannot run on this machine (the reason is printed).
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
BIN_DIR=${BIN_DIR:-$ROOT/target/debug}
SMALL=(--trials 4 --iterations 2 --criterion-repeats 1 --test-episodes 2 --steps 6)
TASKS=4
KILLED=2

TAG=slurm-test
[ -x "$BIN_DIR/activepi" ] || { echo "slurm-test [${SECONDS} s]: no $BIN_DIR/activepi; build it first (cargo build --locked)" >&2; exit 1; }
# shellcheck source=tests/slurm/cluster.sh
source "$ROOT/tests/slurm/cluster.sh"

# The README's job script, verbatim (the first ```sh block after its Slurm heading).
awk '/^##+ Splitting a run over machines/ {on = 1} on && /^```sh$/ {grab = 1; next} grab && /^```$/ {exit} grab {print}' \
    README.md >"$T/work/job.sh"
grep -q -- '--resume' "$T/work/job.sh" || { echo "slurm-test [${SECONDS} s]: the README's job script has no --resume" >&2; exit 1; }
export PATH=$BIN_DIR:$PATH
cd "$T/work"
JOB=$(sbatch --parsable --array=1-$TASKS --cpus-per-task=1 job.sh "${SMALL[@]}")
echo "slurm-test [${SECONDS} s]: submitted job array $JOB: sbatch --array=1-$TASKS --cpus-per-task=1 job.sh ${SMALL[*]}" >&2

state() { scontrol show job "${JOB}_$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1; }
jobs_kept() { find "shards/$1/jobs" -name '*.csv' 2>/dev/null | wc -l; }
deadline=$((SECONDS + 240))
until [ "$(jobs_kept $KILLED)" -ge 2 ]; do
    [ $SECONDS -lt $deadline ] || { echo "slurm-test [${SECONDS} s]: task $KILLED never started" >&2; exit 1; }
    [ "$(state $KILLED)" != COMPLETED ] || { echo "slurm-test [${SECONDS} s]: task $KILLED finished before it could be killed" >&2; exit 1; }
    sleep 0.05
done
# SIGKILL the task's activepi process, as an out-of-memory killer or a lost node would.
VICTIM=""
TASK_ID=$(scontrol show job "${JOB}_$KILLED" | sed -n 's/^JobId=\([0-9]*\) .*/\1/p' | head -n 1)
for pid in $(scontrol listpids "$TASK_ID" 2>/dev/null | awk 'NR > 1 {print $1}'); do
    [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = activepi ] && VICTIM=$pid
done
[ -n "$VICTIM" ] || { echo "slurm-test [${SECONDS} s]: no activepi process in task $KILLED: $(scontrol listpids "$TASK_ID" 2>&1)" >&2; exit 1; }
kill -KILL "$VICTIM"
until [ "$(state $KILLED)" = FAILED ]; do
    [ $SECONDS -lt $deadline ] || { echo "slurm-test [${SECONDS} s]: task $KILLED did not fail after SIGKILL: $(state $KILLED)" >&2; exit 1; }
    sleep 0.1
done
KEPT=$(jobs_kept $KILLED)
TOTAL=$(python3 -c 'import json,sys; print(len(json.load(open(sys.argv[1]))["jobs"]))' "shards/$KILLED/manifest.json")
cp "shards/$KILLED/manifest.json" killed-manifest.json
echo "slurm-test [${SECONDS} s]: task $KILLED SIGKILLed with $KEPT of its $TOTAL jobs kept; requeueing it" >&2
scontrol requeue "${JOB}_$KILLED"
# A requeued job waits for its begin time (Slurm holds it back a while); let it start now.
scontrol update JobId="${JOB}_$KILLED" StartTime=now
for task in $(seq $TASKS); do
    until [ "$(state "$task")" = COMPLETED ]; do
        s=$(state "$task")
        case $s in FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY) echo "slurm-test [${SECONDS} s]: task $task ended $s" >&2; cat slurm-*"_$task".out >&2 || true; exit 1 ;; esac
        [ $SECONDS -lt $deadline ] || { echo "slurm-test [${SECONDS} s]: task $task not done in time: $s" >&2; exit 1; }
        sleep 0.2
    done
done
RESTARTS=$(scontrol show job "${JOB}_$KILLED" | sed -n 's/.*Restarts=\([0-9]*\).*/\1/p')
# The jobs the killed attempt finished keep the times it measured: the requeued one reran none.
REUSED=$(python3 -c '
import json, sys
before, after = (json.load(open(f))["timing"]["job_seconds"] for f in sys.argv[1:])
print(sum(1 for k, v in before.items() if after.get(k) == v))' killed-manifest.json "shards/$KILLED/manifest.json")
FINISHED=1
echo "slurm-test [${SECONDS} s]: all $TASKS tasks completed; task $KILLED restarted $RESTARTS time(s) and reused the $REUSED jobs its killed attempt finished" >&2
[ "$REUSED" -ge "$KEPT" ] || { echo "slurm-test [${SECONDS} s]: the requeued task reran jobs its killed attempt had finished" >&2; exit 1; }

# The README's merge command, then the unsharded run, file by file.
awk '/^##+ Splitting a run over machines/ {on = 1} on && /^```sh$/ {n++; if (n == 2) {grab = 1; next}} grab && /^```$/ {exit} grab {print}' \
    "$ROOT/README.md" >merge.sh
bash -eu merge.sh
SWEEP=$(sed -n 's/^activepi \(batting sweep .*\) \\$/\1/p' job.sh)
# shellcheck disable=SC2086
activepi $SWEEP "${SMALL[@]}" --quiet --out whole
status=0
for f in whole/*.csv; do
    name=$(basename "$f")
    if cmp "$f" "results/my-sweep/$name"; then
        echo "slurm-test [${SECONDS} s]: $name identical ($(wc -l <"$f") lines)" >&2
    else
        status=1
    fi
done
[ "$RESTARTS" -ge 1 ] || { echo "slurm-test [${SECONDS} s]: task $KILLED was not requeued" >&2; status=1; }
if [ $status = 0 ]; then
    echo "slurm-test [${SECONDS} s]: passed: merged shards equal the unsharded run after SIGKILL and requeue with --resume" >&2
    rm -rf "$T"
else
    echo "slurm-test [${SECONDS} s]: FAILED (files kept in $T)" >&2
fi
exit $status
