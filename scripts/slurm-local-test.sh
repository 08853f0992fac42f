#!/usr/bin/env bash
# A sweep on a real SLURM scheduler, on this machine.
#
# Installs Debian's slurm-wlm and munge with apt-get if they are missing
# (as root), starts munged (unless one runs), slurmctld and slurmd as a
# one-node cluster (configuration, state, spool, pid and log files under a
# temporary directory; free ports), then:
#
#   1. submits a small sweep as a 4-task array job with
#      `driftlock slurm --submit`, waits for its merge job, and checks that
#      the merged trials.csv and summary.csv equal a local unsharded run's
#      byte for byte (trials.csv without its wall_ms column);
#   2. submits it again, kills task 2 with scancel while it runs, resubmits
#      that task alone (`sbatch --array=2`, it resumes its directory) and a
#      merge after it, and checks the same result.
#
# Prints the job ids, the merged and the local results' hashes and its
# time; stops the daemons it started by their pids and leaves nothing
# running. Usage: scripts/slurm-local-test.sh (DRIFTLOCK_BIN=path to use a
# built binary; KEEP=1 keeps the temporary directory).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
t_start=$(date +%s)
say() { printf 'slurm-local-test: %s\n' "$*"; }
die() { say "FAILED: $*" >&2; exit 1; }

[ "$(id -u)" = 0 ] || die "run as root (it installs packages and starts daemons)"
bin=${DRIFTLOCK_BIN:-$root/target/release/driftlock}
if [ ! -x "$bin" ]; then
    cargo build --release -p driftlock
fi
command -v python3 >/dev/null || die "python3 is needed to compare the CSVs"

# --- Packages -------------------------------------------------------------
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
    say "installing slurm-wlm and munge"
    # Keep the packages' scripts from starting services: we start our own.
    if [ ! -e /usr/sbin/policy-rc.d ]; then
        printf '#!/bin/sh\nexit 101\n' > /usr/sbin/policy-rc.d
        chmod +x /usr/sbin/policy-rc.d
        trap 'rm -f /usr/sbin/policy-rc.d' EXIT
        made_policy=1
    fi
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
    if [ "${made_policy:-0}" = 1 ]; then
        rm -f /usr/sbin/policy-rc.d
        trap - EXIT
    fi
fi
say "$(slurmctld -V)"

# --- Cleanup: everything this script started, by pid ----------------------
tmp=$(mktemp -d /tmp/driftlock-slurm.XXXXXX)
started_munged=""
stop_pid() { # pid name
    local pid=$1 name=$2 i
    [ -n "$pid" ] || return 0
    kill -0 "$pid" 2>/dev/null || return 0
    kill "$pid" 2>/dev/null || true
    for i in $(seq 1 100); do
        kill -0 "$pid" 2>/dev/null || return 0
        sleep 0.1
    done
    say "$name ($pid) did not stop on SIGTERM; SIGKILL"
    kill -9 "$pid" 2>/dev/null || true
}
cleanup() {
    local rc=$?
    set +e
    if [ -f "$tmp/slurm.conf" ] && [ -f "$tmp/slurmctld.pid" ]; then
        SLURM_CONF=$tmp/slurm.conf scancel --user=root >/dev/null 2>&1
        # Jobs end before the daemons do (at most ~20 s).
        for i in $(seq 1 100); do
            [ -z "$(SLURM_CONF=$tmp/slurm.conf squeue -h 2>/dev/null)" ] && break
            sleep 0.2
        done
    fi
    [ -f "$tmp/slurmd.pid" ] && stop_pid "$(cat "$tmp/slurmd.pid")" slurmd
    [ -f "$tmp/slurmctld.pid" ] && stop_pid "$(cat "$tmp/slurmctld.pid")" slurmctld
    [ -n "$started_munged" ] && stop_pid "$started_munged" munged
    if [ "$rc" != 0 ]; then
        for log in "$tmp"/slurmctld.log "$tmp"/slurmd.log "$tmp"/*/slurm/logs/*.out; do
            [ -f "$log" ] && { say "--- tail of $log"; tail -n 20 "$log"; }
        done
    fi
    if [ "${KEEP:-0}" = 1 ]; then say "kept $tmp"; else rm -rf "$tmp"; fi
    say "time $(( $(date +%s) - t_start )) s"
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# --- munge ----------------------------------------------------------------
if ! (munge -n 2>/dev/null | unmunge >/dev/null 2>&1); then
    if [ ! -s /etc/munge/munge.key ]; then
        mkdir -p /etc/munge
        dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key status=none
        chown munge:munge /etc/munge/munge.key
        chmod 0400 /etc/munge/munge.key
    fi
    mkdir -p /run/munge /var/lib/munge /var/log/munge
    chown munge:munge /run/munge /var/lib/munge /var/log/munge
    chmod 0755 /run/munge
    chmod 0700 /var/lib/munge /var/log/munge
    rm -f /run/munge/munged.pid
    su munge -s /bin/sh -c /usr/sbin/munged
    for i in $(seq 1 50); do [ -s /run/munge/munged.pid ] && break; sleep 0.1; done
    started_munged=$(cat /run/munge/munged.pid)
    say "started munged (pid $started_munged)"
    munge -n | unmunge >/dev/null || die "munge does not work"
else
    say "munged already runs: using it"
fi

# --- A one-node cluster ---------------------------------------------------
host=$(hostname -s)
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("", 0))
print(*[x.getsockname()[1] for x in s])')
mem=$(free -m | awk '/^Mem:/ { print int($2 * 0.9) }')
mkdir -p "$tmp/state" "$tmp/spool"
cat > "$tmp/slurm.conf" <<EOF
ClusterName=driftlock-test
SlurmctldHost=$host
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
MinJobAge=3600
KillWait=5
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
NodeName=$host CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$tmp/slurm.conf
slurmctld -f "$SLURM_CONF"
for i in $(seq 1 100); do [ -s "$tmp/slurmctld.pid" ] && break; sleep 0.1; done
slurmd -f "$SLURM_CONF"
for i in $(seq 1 100); do [ -s "$tmp/slurmd.pid" ] && break; sleep 0.1; done
say "started slurmctld (pid $(cat "$tmp/slurmctld.pid")) and slurmd (pid $(cat "$tmp/slurmd.pid")) on $host, ports $ctld_port/$slurmd_port"
for i in $(seq 1 300); do
    state=$(sinfo -h -o %T 2>/dev/null || true)
    [ "$state" = idle ] && break
    sleep 0.2
done
[ "$state" = idle ] || die "the node is not idle after 60 s (sinfo: ${state:-nothing})"
say "node $host idle, $(nproc) CPUs, $mem MiB"

# --- The sweep ------------------------------------------------------------
exp=$tmp/cluster.toml
cat > "$exp" <<'EOF'
kind = "lock-in"
name = "cluster"
description = "A small sweep run as a SLURM array job by scripts/slurm-local-test.sh."
seed = 11
poses = { sample = 4, seed = 5 }
sigmas_in = [6, 12]
offsets_in = [0, 6, 12]
directions = 4
trials = 8
scans = 2
estimators = ["thesis-grid", "exhaustive", "nelder-mead"]
EOF

# Job state of every line of `scontrol show job ID` (array tasks one a line).
states() { scontrol -o show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p'; }
# Waits until job $1 has ended; fails unless it COMPLETED (every task).
wait_done() {
    local id=$1 what=$2 i s
    for i in $(seq 1 3000); do
        s=$(states "$id" | sort -u | tr '\n' ' ')
        case "$s" in
            *PENDING*|*RUNNING*|*CONFIGURING*|*COMPLETING*|"") sleep 0.2 ;;
            "COMPLETED ") return 0 ;;
            *) die "$what (job $id) ended $s" ;;
        esac
    done
    die "$what (job $id) still not done after 10 minutes: $s"
}
# Prints trials.csv without wall_ms, then summary.csv.
normalised() {
    python3 - "$1" <<'EOF'
import csv, sys
rows = list(csv.reader(open(sys.argv[1] + "/trials.csv", newline="")))
i = rows[0].index("wall_ms")
w = csv.writer(sys.stdout, lineterminator="\n")
for r in rows:
    w.writerow(r[:i] + r[i + 1:])
EOF
    cat "$1/summary.csv"
}
hash_of() { normalised "$1" | sha256sum | cut -d' ' -f1; }
check_same() { # dir label
    cmp -s "$1/summary.csv" "$tmp/local/cluster/summary.csv" || die "$2: summary.csv differs from the local run's"
    cmp -s <(normalised "$1") <(normalised "$tmp/local/cluster") || die "$2: trials.csv differs from the local run's"
}
job_ids() { # stdout of `driftlock slurm --submit` -> "ARRAY MERGE"
    local a m
    a=$(sed -n 's/^array job \([0-9]*\) .*/\1/p' <<<"$1")
    m=$(sed -n 's/^merge job \([0-9]*\) .*/\1/p' <<<"$1")
    [ -n "$a" ] && [ -n "$m" ] || die "no job ids in: $1"
    echo "$a $m"
}

say "local unsharded run"
"$bin" run "$exp" --out "$tmp/local" >/dev/null 2>"$tmp/local.log" || die "the local run failed: $(tail -n 3 "$tmp/local.log")"
local_hash=$(hash_of "$tmp/local/cluster")

# 1. The whole sweep.
out=$("$bin" slurm "$exp" --tasks 4 --cpus-per-task 1 --time 30:00 --out "$tmp/a" --submit)
printf '%s\n' "$out" | sed 's/^/    /'
ids=$(job_ids "$out")
read -r job merge <<<"$ids"
say "submitted array job $job (4 tasks) and merge job $merge"
wait_done "$job" "the array job"
wait_done "$merge" "the merge job"
check_same "$tmp/a/cluster" "the merged result"
merged_hash=$(hash_of "$tmp/a/cluster")
say "merged result of jobs $job+$merge equals the local run: sha256 $merged_hash (local $local_hash)"

# 2. A task killed with scancel and resubmitted alone.
out=$("$bin" slurm "$exp" --tasks 4 --cpus-per-task 1 --out "$tmp/b" --submit)
ids=$(job_ids "$out")
read -r job2 merge2 <<<"$ids"
say "submitted array job $job2 and merge job $merge2; killing task 2 while it runs"
shard=$tmp/b/shards/2/cluster
for i in $(seq 1 3000); do
    s=$(scontrol -o show job "${job2}_2" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
    lines=$( [ -f "$shard/trials.csv" ] && wc -l < "$shard/trials.csv" || echo 0)
    if [ "$s" = RUNNING ] && [ "$lines" -ge 4 ]; then break; fi
    case "$s" in COMPLETED|FAILED|CANCELLED) die "task 2 ended ($s) before it could be killed";; esac
    sleep 0.1
done
[ "$s" = RUNNING ] || die "task 2 never ran ($s)"
scancel "${job2}_2"
for i in $(seq 1 600); do
    s=$(scontrol -o show job "${job2}_2" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
    [ "$s" = CANCELLED ] && break
    sleep 0.1
done
[ "$s" = CANCELLED ] || die "task 2 is $s after scancel"
grep -q '"status": "running"' "$shard/manifest.json" || die "task 2 finished before it was killed"
killed_at=$(($(wc -l < "$shard/trials.csv") - 1))
# The other tasks complete; the merge waits for ever (its dependency failed).
for i in $(seq 1 3000); do
    s=$(states "$job2" | sort -u | tr '\n' ' ')
    case "$s" in *PENDING*|*RUNNING*|*COMPLETING*|*CONFIGURING*) sleep 0.2 ;; *) break ;; esac
done
say "array job $job2 ended: $s; task 2 was killed after $killed_at rows; merge $merge2: $(states "$merge2")"
scancel "$merge2"
script=$tmp/b/slurm/driftlock-cluster.sbatch
job3=$(sbatch --parsable --array=2 "$script" | cut -d';' -f1)
merge3=$(sbatch --parsable --dependency=afterok:"$job3" "$tmp/b/slurm/driftlock-cluster-merge.sbatch" | cut -d';' -f1)
say "resubmitted task 2 alone as job $job3, merge job $merge3"
wait_done "$job3" "the resubmitted task"
wait_done "$merge3" "the second merge job"
grep -h "cluster: .* trials in" "$tmp/b/slurm/logs/task-2.out" | sed 's/^/    resubmitted task 2: /'
check_same "$tmp/b/cluster" "the result after a killed and resubmitted task"
resumed_hash=$(hash_of "$tmp/b/cluster")
say "result after scancel and resubmission equals the local run: sha256 $resumed_hash"

say "job ids: $job $merge (sweep), $job2 $merge2 $job3 $merge3 (killed task 2, resubmitted)"
say "merged sha256 $merged_hash"
say "local  sha256 $local_hash"
[ "$merged_hash" = "$local_hash" ] && [ "$resumed_hash" = "$local_hash" ] || die "hashes differ"
say "PASS"
