#!/usr/bin/env bash
# The Slurm example of docs/sweep.md on a real single-node Slurm cluster: start munged,
# slurmctld and slurmd (Debian's slurm-wlm and munge; as root, no systemd) with a generated
# configuration in a temporary folder, submit scripts/slurm-sweep.sbatch as a 3-task array over
# tests/sweep-small.toml, merge the shards in a job that depends on the array, and check that the
# merged folder holds the same files, byte for byte, as an unsharded run of the same sweep.
# The daemons are stopped by the pids in their pid files when the script ends, also on failure.
#
# Usage: bash scripts/slurm-test.sh       (from anywhere; as root)
#   SOFTSWITCH=path/to/softswitch   binary to test (default: cargo build --release, then
#                                   target/release/softswitch; scripts/test.sh passes the binary
#                                   its `cargo test` step built)
#   KEEP=1                          keep the temporary folder (configuration, logs, outputs)
set -euo pipefail
cd "$(dirname "$0")/.."

PATH=$PATH:/usr/sbin:/sbin # munged, slurmctld, slurmd
say() { printf 'slurm-test: %s\n' "$*"; }
fail() { say "FAILED: $*" >&2; exit 1; }

[ "$(id -u)" = 0 ] || fail "run as root (it starts munged, slurmctld and slurmd)"
for tool in munged mungekey slurmctld slurmd sbatch squeue sinfo scontrol; do
  command -v "$tool" >/dev/null || fail "$tool not found: apt-get install -y slurm-wlm munge (.ci/run does)"
done

if [ -z "${SOFTSWITCH:-}" ]; then
  cargo build --release -p softswitch-cli --quiet
  SOFTSWITCH=target/release/softswitch
fi
[ -x "$SOFTSWITCH" ] || fail "no binary at $SOFTSWITCH"
SOFTSWITCH=$(cd "$(dirname "$SOFTSWITCH")" && pwd)/$(basename "$SOFTSWITCH")
export SOFTSWITCH

T=$(mktemp -d "${TMPDIR:-/tmp}/softswitch-slurm.XXXXXX")
chmod 755 "$T" # munged runs as the munge user and needs to reach its folder
export SLURM_CONF="$T/slurm.conf"
jobs=""

# wait_for SECONDS WHAT COMMAND...: poll COMMAND every 0.2 s until it succeeds, or fail
wait_for() {
  local limit=$1 what=$2 t=0
  shift 2
  until "$@" >/dev/null 2>&1; do
    t=$((t + 1))
    [ "$t" -le $((limit * 5)) ] || fail "$what: not after ${limit} s"
    sleep 0.2
  done
}

# stop the daemon whose pid is in file $1: SIGTERM, up to 10 s, then SIGKILL
stop() {
  local pid
  [ -s "$1" ] || return 0
  pid=$(cat "$1")
  kill "$pid" 2>/dev/null || return 0
  for _ in $(seq 50); do
    kill -0 "$pid" 2>/dev/null || return 0
    sleep 0.2
  done
  kill -9 "$pid" 2>/dev/null || true
}

cleanup() {
  local rc=$?
  set +e
  [ -n "$jobs" ] && [ -s "$T/slurmctld.pid" ] && timeout 5 scancel $jobs 2>/dev/null
  stop "$T/slurmd.pid"
  stop "$T/slurmctld.pid"
  stop "$T/munge/munged.pid"
  if [ "$rc" != 0 ]; then
    for log in "$T"/munge/munged.log "$T"/slurmctld.log "$T"/slurmd.log "$T"/logs/*; do
      [ -f "$log" ] && { echo "--- $log (last lines)"; tail -n 15 "$log"; }
    done >&2
  fi
  if [ -n "${KEEP:-}" ]; then say "kept $T"; else rm -rf "$T"; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# two TCP ports nobody listens on (other clusters may run on this machine)
listening=$(ss -Htln | awk '{ n = split($4, a, ":"); print a[n] }')
free_port() {
  local p
  while :; do
    p=$((20000 + RANDOM % 30000))
    grep -qx "$p" <<<"$listening" || { echo "$p"; return; }
  done
}
ctld_port=$(free_port)
slurmd_port=$(free_port)
[ "$ctld_port" != "$slurmd_port" ] || slurmd_port=$((ctld_port + 1))

# munge: its own key, socket and pid file (the machine's /etc/munge and /run/munge are untouched)
mkdir -p "$T/munge"
chown munge:munge "$T/munge"
chmod 755 "$T/munge" # munged wants its socket folder executable by all
runuser -u munge -- mungekey --create --keyfile="$T/munge/munge.key"
runuser -u munge -- munged --socket="$T/munge/munge.socket" --key-file="$T/munge/munge.key" \
  --pid-file="$T/munge/munged.pid" --log-file="$T/munge/munged.log" --seed-file="$T/munge/munged.seed"
wait_for 10 "munged pid file" test -s "$T/munge/munged.pid"

host=$(hostname -s)
mkdir -p "$T/state" "$T/spool" "$T/logs" "$T/shards"
cat >"$SLURM_CONF" <<EOF
ClusterName=softswitch-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge/munge.socket
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MailProg=/bin/true
SchedulerParameters=sched_min_interval=0
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF

slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
wait_for 10 "slurmctld pid file" test -s "$T/slurmctld.pid"
wait_for 10 "slurmd pid file" test -s "$T/slurmd.pid"
node_idle() { [ "$(sinfo -h -N -n "$host" -o %T)" = idle ]; }
wait_for 30 "node $host idle in sinfo" node_idle
say "cluster up (slurmctld port $ctld_port, slurmd port $slurmd_port)"

# the documented submission (docs/sweep.md), with 3 shards of one CPU each and logs in $T
sweep=tests/sweep-small.toml
array=$(sbatch --parsable --array=0-2 --cpus-per-task=1 --time=00:05:00 --output="$T/logs/sweep-%A_%a.log" \
  scripts/slurm-sweep.sbatch "$sweep" "$T/shards")
jobs=$array
merge=$(sbatch --parsable --dependency=afterany:"$array" --time=00:05:00 --output="$T/logs/merge-%j.log" \
  --wrap "$SOFTSWITCH merge $T/shards/* --out $T/merged")
jobs="$array $merge"
say "submitted array $array and merge $merge"
queue_empty() { [ -z "$(squeue -h -j "$array,$merge" -o %i)" ]; }
wait_for 120 "jobs $array and $merge to finish" queue_empty

states=$(scontrol -o show job "$array"; scontrol -o show job "$merge")
tasks=$(grep -c 'JobState=COMPLETED' <<<"$states" || true)
[ "$tasks" = 4 ] || fail "expected 3 array tasks and the merge COMPLETED, got: $(grep -o 'JobId=[0-9]* .*JobState=[A-Z]*' <<<"$states" | sed 's/ .*JobState=/ /')"
for k in 0 1 2; do
  [ -s "$T/shards/$k/journal.jsonl" ] || fail "shard $k wrote no journal"
done

# the same sweep without shards, then every file byte for byte
"$SOFTSWITCH" sweep "$sweep" --out "$T/whole" --quiet
[ "$(ls "$T/whole")" = "$(ls "$T/merged")" ] || fail "files differ: $(ls "$T/whole") vs $(ls "$T/merged")"
n=0
for f in "$T"/whole/*; do
  cmp "$f" "$T/merged/$(basename "$f")" || fail "$(basename "$f") differs between the merged and the unsharded run"
  n=$((n + 1))
done
say "ok in ${SECONDS} s: 3 Slurm array tasks merged into the unsharded run's $n files, byte for byte ($(cd "$T/whole" && echo *))"
