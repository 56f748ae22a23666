#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for tests/slurm/run.sh (`make slurm-test`) and
# studies/batting/decisive.sh: source this file after setting TAG (the log prefix). It installs
# slurm-wlm and munge if missing, starts munged, slurmctld and slurmd with a configuration in a
# temporary directory $T (one node: this machine's hostname, 2 CPUs), exports SLURM_CONF, and
# stops every daemon it started, by PID, when the sourcing script exits (with the job $JOB
# cancelled unless FINISHED=1). Exits 77 when Slurm cannot run here, after saying why.

cannot_run() {
    echo "$TAG [${SECONDS} s]: cannot run Slurm here: $*" >&2
    exit 77
}
SUDO=$([ "$(id -u)" = 0 ] || echo sudo)
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
    echo "$TAG [${SECONDS} s]: installing slurm-wlm and munge" >&2
    $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq slurm-wlm munge >/dev/null \
        || cannot_run "apt-get could not install slurm-wlm and munge"
fi

T=$(mktemp -d /tmp/activepi-slurm.XXXXXX)
export SLURM_CONF=$T/slurm.conf
PIDS=()
JOB=""
FINISHED=0
stop_daemons() {
    local pid
    if [ -n "$JOB" ] && [ "$FINISHED" != 1 ]; then
        timeout 10 scancel "$JOB" 2>/dev/null || true
        for _ in $(seq 20); do [ -z "$(timeout 2 squeue -h -j "$JOB" -t PD,R,CG,CF,S 2>/dev/null)" ] && break; sleep 0.5; done
    fi
    # The step daemons slurmd started for this cluster's jobs carry its SLURM_CONF.
    for pid in $(ls /proc | grep -E '^[0-9]+$'); do
        [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = slurmstepd ] || continue
        tr '\0' '\n' <"/proc/$pid/environ" 2>/dev/null | grep -qx "SLURM_CONF=$SLURM_CONF" && PIDS+=("$pid")
    done
    for pid in "${PIDS[@]}"; do
        kill "$pid" 2>/dev/null || true
    done
    for pid in "${PIDS[@]}"; do
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$pid" 2>/dev/null || true
    done
    echo "$TAG [${SECONDS} s]: stopped PIDs ${PIDS[*]}" >&2
}
trap stop_daemons EXIT

# munge, on a socket and key of its own.
mkdir -p "$T/munge" "$T/state" "$T/spool" "$T/work"
chmod 700 "$T/munge"
dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge/munge.key"
munged --foreground --force --key-file="$T/munge/munge.key" --socket="$T/munge/socket" \
    --pid-file="$T/munge/munged.pid" --log-file="$T/munge/munged.log" --seed-file="$T/munge/seed" 2>>"$T/munge/munged.log" &
PIDS+=($!)
for _ in $(seq 50); do [ -S "$T/munge/socket" ] && break; sleep 0.1; done
[ -S "$T/munge/socket" ] || cannot_run "munged did not start: $(tail -n 3 "$T/munge/munged.log" 2>/dev/null)"

# A one-node cluster: this host, 2 CPUs, ports nobody else uses.
NODE=$(hostname -s)
PORT=$((20000 + RANDOM % 20000))
cat >"$SLURM_CONF" <<EOF
ClusterName=activepi
SlurmctldHost=$NODE
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=$(id -un)
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge/socket
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
ReturnToService=2
MpiDefault=none
JobRequeue=1
# Keep finished jobs' records for a day: a long run's scripts poll every task's state, and with
# the default (300 s) a task that finished early would vanish before the last one ends.
MinJobAge=86400
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
NodeName=$NODE CPUs=2 State=UNKNOWN
PartitionName=test Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -i -f "$SLURM_CONF" 2>>"$T/slurmctld.log" &
PIDS+=($!)
slurmd -D -f "$SLURM_CONF" 2>>"$T/slurmd.log" &
PIDS+=($!)
for _ in $(seq 100); do
    sinfo -h -N -o '%T' 2>/dev/null | grep -Eq '^idle' && break
    sleep 0.2
done
sinfo -h -N -o '%T' 2>/dev/null | grep -Eq '^idle' \
    || cannot_run "the node did not come up: $(tail -n 3 "$T/slurmctld.log" "$T/slurmd.log" 2>/dev/null)"
echo "$TAG [${SECONDS} s]: cluster up (slurmctld, slurmd and munged as PIDs ${PIDS[*]}; config $SLURM_CONF)" >&2
