#!/usr/bin/env bash
# A single-node Slurm on this machine, for trying `kcacc sweep --slurm` and for the test
# `cargo test --test sweep_slurm`. Idempotent: installs Debian's slurm-wlm and munge if
# they are missing, writes a one-node configuration under $KCAC_SLURM_DIR
# (default /tmp/kcac-slurm), and starts munged, slurmctld and slurmd unless they already run.
#
#   scripts/slurm-local.sh          # = start
#   scripts/slurm-local.sh start    # install if needed, configure, start; prints SLURM_CONF
#   scripts/slurm-local.sh status   # is the controller answering?
#   scripts/slurm-local.sh stop     # stop the daemons this script started
#
# Clients find the configuration through SLURM_CONF (printed by `start`); the sweep test
# also looks at $KCAC_SLURM_DIR/slurm.conf by itself. Needs root to install packages and to
# start munged; everything else lives in the state directory. No cgroups, no accounting
# database: proctrack/linuxproc, task/none, select/cons_tres.
set -euo pipefail

STATE="${KCAC_SLURM_DIR:-/tmp/kcac-slurm}"
CONF="$STATE/slurm.conf"
ACTION="${1:-start}"

say() { printf 'slurm-local: %s\n' "$*" >&2; }
die() { say "$*"; exit 1; }

alive() { # pid file -> is that process running?
    [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null
}

controller_answers() {
    SLURM_CONF="$CONF" timeout 10 scontrol ping 2>/dev/null | grep -q 'is UP'
}

install_if_missing() {
    local missing=()
    for tool in munged slurmctld slurmd sbatch; do
        command -v "$tool" >/dev/null 2>&1 || missing+=("$tool")
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    say "missing: ${missing[*]}; installing slurm-wlm and munge from Debian's archive"
    [ "$(id -u)" -eq 0 ] || die "installing needs root: run  apt-get install -y slurm-wlm munge  first"
    command -v apt-get >/dev/null 2>&1 || die "no apt-get here; install Slurm and munge by hand"
    export DEBIAN_FRONTEND=noninteractive
    timeout 300 apt-get update -qq >"$STATE/apt.log" 2>&1 || die "apt-get update failed (see $STATE/apt.log)"
    timeout 600 apt-get install -y -qq --no-install-recommends slurm-wlm munge >>"$STATE/apt.log" 2>&1 \
        || die "apt-get install failed (see $STATE/apt.log)"
}

start_munge() {
    if timeout 5 munge -n </dev/null 2>/dev/null | timeout 5 unmunge >/dev/null 2>&1; then
        return 0 # a munged (ours or the system's) already answers
    fi
    [ "$(id -u)" -eq 0 ] || die "munged is not running and starting it needs root"
    if [ ! -s /etc/munge/munge.key ]; then
        if command -v mungekey >/dev/null 2>&1; then mungekey --create --keyfile=/etc/munge/munge.key
        else dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 2>/dev/null; fi
        chown munge:munge /etc/munge/munge.key 2>/dev/null || true
        chmod 600 /etc/munge/munge.key
    fi
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
    # Run as the munge user when it exists (munged dislikes running as root).
    if id munge >/dev/null 2>&1 && command -v runuser >/dev/null 2>&1; then
        runuser -u munge -- munged
    else
        munged --force
    fi
    echo started >"$STATE/munged.ours"
    for _ in $(seq 50); do
        if munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then return 0; fi
        sleep 0.1
    done
    die "munged did not come up"
}

write_config() {
    local node cpus mem user
    node="$(hostname -s)"
    # slurmd -C reports what this machine has, in slurm.conf syntax.
    cpus="$(slurmd -C | sed -n 's/.*CPUs=\([0-9]*\).*/\1/p' | head -1)"
    mem="$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' | head -1)"
    [ -n "$cpus" ] || cpus="$(nproc)"
    [ -n "$mem" ] || mem=1024
    mem=$((mem * 9 / 10)) # leave room for the OS so the node is never drained for memory
    user="$(id -un)"
    mkdir -p "$STATE/spool/ctld" "$STATE/spool/d" "$STATE/log"
    cat >"$CONF.new" <<EOF
# Written by scripts/slurm-local.sh: one node, this machine.
ClusterName=kcac-local
SlurmctldHost=$node(127.0.0.1)
SlurmUser=$user
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$STATE/spool/ctld
SlurmdSpoolDir=$STATE/spool/d
SlurmctldPidFile=$STATE/slurmctld.pid
SlurmdPidFile=$STATE/slurmd.pid
SlurmctldLogFile=$STATE/log/slurmctld.log
SlurmdLogFile=$STATE/log/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=2
MinJobAge=600
KillWait=10
InactiveLimit=0
SlurmdTimeout=60
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$node Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
EOF
    if [ -f "$CONF" ] && cmp -s "$CONF" "$CONF.new"; then rm -f "$CONF.new"; else mv "$CONF.new" "$CONF"; fi
}

start() {
    mkdir -p "$STATE"
    install_if_missing
    start_munge
    write_config
    if ! alive "$STATE/slurmctld.pid"; then
        # -c: start clean, so that jobs of an earlier bring-up do not come back.
        slurmctld -c -f "$CONF"
    fi
    if ! alive "$STATE/slurmd.pid"; then
        slurmd -f "$CONF" -N "$(hostname -s)"
    fi
    for _ in $(seq 100); do
        if controller_answers; then break; fi
        sleep 0.2
    done
    controller_answers || die "slurmctld does not answer (logs in $STATE/log/)"
    # A node that was down in an earlier bring-up stays down until told otherwise.
    for _ in $(seq 50); do
        local state
        state="$(SLURM_CONF="$CONF" sinfo -h -N -o '%T' 2>/dev/null | head -1)"
        case "$state" in
            idle* | mixed* | allocated*) break ;;
            down* | drain*) SLURM_CONF="$CONF" scontrol update nodename="$(hostname -s)" state=resume 2>/dev/null || true ;;
        esac
        sleep 0.2
    done
    say "up: $(SLURM_CONF="$CONF" sinfo -h -o '%P %D node(s) %c cpus %T' 2>/dev/null | head -1)"
    say "use it with:  export SLURM_CONF=$CONF"
    say "stop it with: $0 stop"
    echo "export SLURM_CONF=$CONF"
}

stop_pid() { # name pid: SIGTERM, then wait (up to 15 s) so that a restart finds the ports free
    kill "$2" 2>/dev/null || return 0
    for _ in $(seq 150); do
        kill -0 "$2" 2>/dev/null || { say "stopped $1"; return 0; }
        sleep 0.1
    done
    say "$1 (pid $2) did not stop in 15 s"
}

stop() {
    for d in slurmd slurmctld; do
        if alive "$STATE/$d.pid"; then
            stop_pid "$d" "$(cat "$STATE/$d.pid")"
        fi
    done
    if [ -f "$STATE/munged.ours" ]; then
        local pid
        pid="$(cat /run/munge/munged.pid 2>/dev/null || true)"
        if [ -n "$pid" ]; then stop_pid munged "$pid"; fi
        rm -f "$STATE/munged.ours"
    fi
}

case "$ACTION" in
    start) start ;;
    stop) stop ;;
    status)
        if controller_answers; then
            say "up (SLURM_CONF=$CONF)"; SLURM_CONF="$CONF" sinfo
        else
            say "down"; exit 1
        fi ;;
    *) die "usage: $0 [start|status|stop]" ;;
esac
