#!/usr/bin/env bash
# Starts a one-node Slurm cluster from Debian's packages (munge, slurmctld, slurmd; as root; all
# state in a temporary folder; the node is this machine with its CPUs), renders a scene through
# tools/slurm/submit.sh as a 4-task array plus the dependent merge job, compares the result with a
# single-process render, and stops the daemons by their pid files.
# Usage: tests/slurm/cluster_test.sh path/to/ntraycer   (skips with exit 0 when not root, unless
# NT_REQUIRE_SLURM=1; as root the packages must be there: scripts/install-deps.sh installs them)
set -euo pipefail
src="$(cd "$(dirname "$0")/../.." && pwd)"
exe="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
skip() {
  if [ "${NT_REQUIRE_SLURM:-0}" = 1 ]; then echo "slurm test: cannot run: $1" >&2; exit 1; fi
  echo "slurm test: skipped: $1"; exit 0
}
[ "$(id -u)" = 0 ] || skip "needs root to run slurmd"
for b in munged slurmctld slurmd sbatch squeue scontrol; do
  command -v "$b" >/dev/null || { echo "slurm test: $b not installed (scripts/install-deps.sh installs slurm-wlm and munge)" >&2; exit 1; }
done
t="$(mktemp -d /tmp/nt-slurm.XXXXXX)"
chmod 700 "$t"
cleanup() {
  for pid in "$t/slurmd.pid" "$t/slurmctld.pid" "$t/munged.pid"; do
    [ -f "$pid" ] && kill "$(cat "$pid")" 2>/dev/null || true
  done
  sleep 1
  for pid in "$t/slurmd.pid" "$t/slurmctld.pid" "$t/munged.pid"; do
    [ -f "$pid" ] && kill -9 "$(cat "$pid")" 2>/dev/null || true
  done
  [ "${NT_KEEP_SLURM_DIR:-0}" = 1 ] || rm -rf "$t"
}
trap cleanup EXIT
host="$(hostname -s)"
cpus="$(nproc)"
mem_mb=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512 ))
free_port() { /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
ctld_port="$(free_port)"
d_port="$(free_port)"
mkdir -p "$t/state" "$t/spool" "$t/work"
dd if=/dev/urandom of="$t/munge.key" bs=1024 count=1 status=none
chmod 400 "$t/munge.key"
munged --force --key-file="$t/munge.key" --socket="$t/munge.sock" --pid-file="$t/munged.pid" \
  --log-file="$t/munged.log" --seed-file="$t/munged.seed"
cat >"$t/slurm.conf" <<CONF
ClusterName=ntraycer-ci
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
AuthType=auth/munge
AuthInfo=socket=$t/munge.sock
CredType=cred/munge
StateSaveLocation=$t/state
SlurmdSpoolDir=$t/spool
SlurmctldPidFile=$t/slurmctld.pid
SlurmdPidFile=$t/slurmd.pid
SlurmctldLogFile=$t/slurmctld.log
SlurmdLogFile=$t/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$host CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$t/slurm.conf"
slurmctld -f "$t/slurm.conf"
slurmd -f "$t/slurm.conf"
for _ in $(seq 60); do
  sinfo -h -o "%T" 2>/dev/null | grep -qE "^idle" && break
  sleep 0.5
done
sinfo -h -o "%T" | grep -qE "^idle" || { echo "slurm test: the node did not come up"; tail -20 "$t"/*.log; exit 1; }
echo "slurm test: one-node cluster up ($host, $cpus CPUs)"

scene="$src/scenes/cornell.json"
args=(--width 64 --height 48 --spp 16 --max-depth 6)
status=0
"$exe" render "$scene" -o "$t/work/single.pfm" "${args[@]}" -q
"$exe" render "$scene" -o "$t/work/single.exr" "${args[@]}" -q
for split in tiles samples; do
  start=$(date +%s%N)
  bash "$src/tools/slurm/submit.sh" "$scene" --parts 4 --split "$split" --threads 1 --mem 1G \
    --out "$t/work/$split.pfm" --ntraycer "$exe" --wait -- "${args[@]}" || { status=1; tail -20 "$t/work/$split.pfm.parts/logs/"*.log; }
  echo "slurm test: $split split: submit to merged image in $(( ($(date +%s%N) - start) / 1000000 )) ms"
  ls "$t/work/$split.pfm.parts/"part-*.exr | wc -l | xargs echo "slurm test: parts written:"
done
/usr/bin/python3 - "$t/work" <<'PY' || status=1
import struct, sys, pathlib
w = pathlib.Path(sys.argv[1])
def pfm(p):
    data = p.read_bytes()
    head = data.split(b"\n", 3)
    return struct.unpack(f"<{(len(data) - sum(len(h) + 1 for h in head[:3])) // 4}f", head[3])
single = pfm(w / "single.pfm")
tiles = pfm(w / "tiles.pfm")
samples = pfm(w / "samples.pfm")
ok_tiles = tiles == single
worst = max(abs(a - b) / max(b, 1e-30) for a, b in zip(samples, single) if a != b) if samples != single else 0.0
ok_samples = all(abs(a - b) <= 3 * 2**-24 * max(a, b) + 1e-38 for a, b in zip(samples, single))
print(f"slurm test: tile split merged == single render bit for bit: {ok_tiles}")
print(f"slurm test: sample split within 3 float roundings of the single render: {ok_samples} (worst relative {worst:.3g})")
sys.exit(0 if ok_tiles and ok_samples else 1)
PY
scontrol shutdown >/dev/null 2>&1 || true
[ "$status" = 0 ] && echo "slurm test: passed" || echo "slurm test: FAILED (logs in $t, kept with NT_KEEP_SLURM_DIR=1)"
exit "$status"
