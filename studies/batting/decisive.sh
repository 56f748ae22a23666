#!/usr/bin/env bash
# The decisive Figure 6 runs of docs/batting-study.md §5, through the README's Slurm recipe on a
# one-node cluster started here (tests/slurm/cluster.sh): a job array of shards, one shard
# SIGKILLed midway and requeued (its --resume keeps what it finished), then `activepi merge`.
#
#   studies/batting/decisive.sh PRESET TRIALS [activepi flags...]
#   studies/batting/decisive.sh paper 2400
#   NAME=paper-cumulative studies/batting/decisive.sh paper 400 --j-mode cumulative
#   STRATEGIES=k=1,k=2,AL studies/batting/decisive.sh paper 100
#
# The strategies default to the paper's four, the passive baselines and the controls of
# docs/method.md §1.8: k=1,k=2,k=3,AL,on-policy,random,random:k=2+k=3,anti-AL.
# Writes results/studies/batting/decisive/${NAME:-PRESET}/ (curves, trials.csv.gz, summary with
# the claims, figures and policies).
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
PRESET=$1
TRIALS=$2
shift 2
# The shards run in the cluster's work directory: a relative `--config FILE` (relative to the
# repository root, where this script runs) is made absolute, or every shard would exit 2.
FLAGS=()
PREVIOUS=
for ARG in "$@"; do
    if [ "$PREVIOUS" = --config ] && [ "${ARG#/}" = "$ARG" ]; then ARG=$ROOT/$ARG; fi
    FLAGS+=("$ARG")
    PREVIOUS=$ARG
done
set -- "${FLAGS[@]}"
NAME=${NAME:-$PRESET}
SHARDS=${SHARDS:-8}
BIN_DIR=${BIN_DIR:-$ROOT/target/release}
OUT=$ROOT/results/studies/batting/decisive/$NAME
TAG="decisive $NAME"
[ -x "$BIN_DIR/activepi" ] || { echo "$TAG: no $BIN_DIR/activepi; build it first (make build)" >&2; exit 1; }
# shellcheck source=tests/slurm/cluster.sh
source "$ROOT/tests/slurm/cluster.sh"
# Every shard, requeued ones too, runs this copy: a rebuild meanwhile cannot mix two binaries.
mkdir -p "$T/bin"
cp "$BIN_DIR/activepi" "$T/bin/activepi"
BIN_DIR=$T/bin

cat >"$T/work/job.sh" <<'JOB'
#!/bin/bash
#SBATCH --requeue
#SBATCH --open-mode=append
activepi batting fig6 \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
    --out "shards/$SLURM_ARRAY_TASK_ID" --resume --quiet "$@"
JOB
export PATH=$BIN_DIR:$PATH
cd "$T/work"
STRATEGIES=${STRATEGIES:-k=1,k=2,k=3,AL,on-policy,random,random:k=2+k=3,anti-AL}
ARGS=(--preset "$PRESET" --trials "$TRIALS" --strategies "$STRATEGIES" "$@")
JOB=$(sbatch --parsable --array=1-$SHARDS --cpus-per-task=1 job.sh "${ARGS[@]}")
echo "$TAG [${SECONDS} s]: submitted job array $JOB: activepi batting fig6 ${ARGS[*]} in $SHARDS shards" >&2

state() { scontrol show job "${JOB}_$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1; }
jobs_kept() { find "shards/$1/jobs" -name '*.csv' 2>/dev/null | wc -l; }
# Kill shard 1 once it has finished a few jobs, as a lost node would, and requeue it.
until [ "$(jobs_kept 1)" -ge 12 ]; do sleep 1; done
for pid in $(scontrol listpids "$(scontrol show job "${JOB}_1" | sed -n 's/^JobId=\([0-9]*\) .*/\1/p' | head -n 1)" 2>/dev/null | awk 'NR > 1 {print $1}'); do
    [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = activepi ] && kill -KILL "$pid" && echo "$TAG [${SECONDS} s]: shard 1 SIGKILLed with $(jobs_kept 1) jobs kept" >&2
done
until [ "$(state 1)" = FAILED ]; do sleep 0.5; done
scontrol requeue "${JOB}_1"
scontrol update JobId="${JOB}_1" StartTime=now
until [ "$(state 1)" != FAILED ]; do sleep 0.5; done
REQUEUES=1
for task in $(seq "$SHARDS"); do
    until [ "$(state "$task")" = COMPLETED ]; do
        # A requeue issued while the killed task was still completing can be overtaken by its
        # failure: requeue it again (a few times) rather than give up on the run.
        if [ "$task" = 1 ] && [ "$(state 1)" = FAILED ] && [ "$REQUEUES" -lt 4 ]; then
            REQUEUES=$((REQUEUES + 1))
            echo "$TAG [${SECONDS} s]: shard 1 is FAILED again after its requeue; requeueing it (attempt $REQUEUES)" >&2
            scontrol requeue "${JOB}_1" && scontrol update JobId="${JOB}_1" StartTime=now || true
            sleep 2
            continue
        fi
        case $(state "$task") in FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY)
            echo "$TAG [${SECONDS} s]: shard $task ended $(state "$task")" >&2; cat slurm-*"_$task".out >&2 || true; exit 1 ;;
        esac
        sleep 2
    done
done
FINISHED=1
echo "$TAG [${SECONDS} s]: all $SHARDS shards completed; shard 1 restarted $(scontrol show job "${JOB}_1" | sed -n 's/.*Restarts=\([0-9]*\).*/\1/p') time(s)" >&2
mkdir -p "$(dirname "$OUT")"
activepi merge shards/* --out "$OUT" --force
# The trials are kept compressed (every reader takes trials.csv.gz): `activepi merge "$OUT"`
# recomputes the curves, claims and figures from them.
gzip -9nf "$OUT/trials.csv"
echo "$TAG [${SECONDS} s]: shards kept in $T/work/shards (activepi merge them again to rebuild the summary)" >&2
echo "$TAG [${SECONDS} s]: merged into $OUT ($(du -sh "$OUT" | cut -f1))" >&2
