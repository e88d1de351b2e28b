#!/usr/bin/env bash
# The one-node Slurm proof (docs/slurm.md): starts munge + slurmctld + slurmd
# on localhost from a temporary folder (nothing under /etc), renders a small
# sequence as a 4-task `generate --shard` job array plus a `--merge` job that
# depends on it (afterok), byte-compares the merged dataset with a
# single-process `generate`, optionally runs a suite with `--backend slurm`,
# and stops the daemons and removes the folder on any exit.
#
# Usage: tools/slurm_local.sh [--simslam BIN] [--dry-run] [--suite SUITE.yaml]
#                             [--frames N] [--work DIR] [--keep] [--timeout SECONDS]
#   --dry-run  print the job scripts and the sbatch commands; no daemon starts
#   --suite    also run `simslam suite SUITE --backend slurm` on the cluster
#   --work     use DIR (new or empty) instead of a temporary folder; it is kept
#   --keep     leave the temporary folder (logs, datasets) for inspection
# Exit: 0 proven, 1 a step failed, 2 bad arguments, 77 Slurm cannot start here
# (not installed, not root, a daemon did not come up): ctest's skip code.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
simslam="$repo/build/bin/simslam"
dry_run=0
keep=0
work=""
suite=""
frames=24           # 6 frames per shard: enough that every shard renders some
shards=4
timeout_s=600       # per wait on the queue; the whole proof takes about a minute
# Two free ports (not Slurm's 6817/6818, so a real Slurm here is untouched,
# and two proofs at once do not collide); SIMSLAM_SLURM_PORT=P picks P, P+1.
free_port() { /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

usage() { sed -n '/^# Usage:/,/^# Exit:/p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --simslam) simslam="$2"; shift 2 ;;
    --dry-run) dry_run=1; shift ;;
    --suite) suite="$2"; shift 2 ;;
    --frames) frames="$2"; shift 2 ;;
    --work) work="$2"; keep=1; shift 2 ;;
    --keep) keep=1; shift ;;
    --timeout) timeout_s="$2"; shift 2 ;;
    -h | --help) usage ;;
    *) echo "slurm_local: unknown argument '$1'" >&2; usage ;;
  esac
done
simslam="$(realpath -m "$simslam")"
[ -n "$suite" ] && suite="$(realpath -m "$suite")"
if [ "$dry_run" -eq 0 ] && [ ! -x "$simslam" ]; then
  echo "slurm_local: $simslam: no simslam binary (build it, or pass --simslam)" >&2
  exit 2
fi

skip() {
  echo "slurm_local: SKIP: $*" >&2
  exit 77
}
fail() {
  echo "slurm_local: FAIL: $*" >&2
  exit 1
}
say() { echo "slurm_local: $*"; }

if [ -n "$work" ]; then
  [ -z "$(ls -A "$work" 2>/dev/null)" ] || { echo "slurm_local: $work: not empty" >&2; exit 2; }
  mkdir -p "$work" && work="$(realpath "$work")"
else
  work="$(mktemp -d "${TMPDIR:-/tmp}/simslam-slurm.XXXXXX")"
fi
chmod 755 "$work"  # munged insists that every folder above its socket is searchable
started=()         # "name:pidfile" of each daemon this script started
submitted=()       # job ids, cancelled on an early exit
cleanup() {
  local status=$?
  set +e
  if [ ${#submitted[@]} -gt 0 ]; then scancel "${submitted[@]}" 2>/dev/null; fi
  if [ ${#started[@]} -gt 0 ]; then
    # slurmd and slurmctld first (they need munge to shut down), munged last.
    scontrol shutdown >/dev/null 2>&1
    local entry pid
    for entry in "${started[@]}"; do
      pid="$(cat "${entry#*:}" 2>/dev/null)"
      [ -n "$pid" ] || continue
      for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
      kill -0 "$pid" 2>/dev/null && kill -TERM "$pid" 2>/dev/null && sleep 1
      kill -0 "$pid" 2>/dev/null && kill -KILL "$pid" 2>/dev/null
    done
  fi
  if [ "$status" -ne 0 ] && [ "$status" -ne 77 ] && [ -d "$work/log" ]; then
    for f in "$work"/log/*; do
      [ -f "$f" ] && { echo "--- $f (last 15 lines)" >&2; tail -n 15 "$f" >&2; }
    done
  fi
  if [ "$keep" -eq 0 ]; then
    rm -rf "$work"
  elif [ "$dry_run" -eq 0 ]; then
    echo "slurm_local: kept $work" >&2
  fi
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

config="$work/config.yaml"
out="$work/sharded"
single="$work/single"
mkdir -p "$work/jobs" "$work/log"

# A short 160x120 sequence; smoothing 1 is what sharding needs (docs/slurm.md).
cat >"$config" <<'YAML'
scene: {type: procedural, num_rooms: 2, total_area: 30, texture_resolution: 32, seed: 4}
trajectory: {type: tour, rate_hz: 10, max_speed: 0.6}
camera: {width: 160, height: 120, hfov_deg: 80}
renderer: {preset: fast}
sensor: {depth: {model: kinect_v1}}
seed: 7
YAML

# The job scripts are the ones docs/slurm.md shows, with this proof's paths.
cat >"$work/jobs/render.sbatch" <<EOF
#!/bin/bash
# render.sbatch: one array task per shard.
#SBATCH --job-name=simslam-render
#SBATCH --array=0-$((shards - 1))
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
#SBATCH --output=$work/log/render_%A_%a.log
set -euo pipefail
"$simslam" generate "$config" --out "$out" --frames $frames -q \\
  --shard "\${SLURM_ARRAY_TASK_ID}/\${SLURM_ARRAY_TASK_COUNT}"
EOF
cat >"$work/jobs/merge.sbatch" <<EOF
#!/bin/bash
# merge.sbatch: after every shard succeeded.
#SBATCH --job-name=simslam-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
#SBATCH --output=$work/log/merge_%j.log
set -euo pipefail
"$simslam" generate "$config" --out "$out" --frames $frames -q --merge
EOF
# kill-on-invalid-dep: a failed shard cancels the merge instead of leaving it pending.
submit_render() { sbatch --parsable "$work/jobs/render.sbatch"; }
submit_merge() { sbatch --parsable --kill-on-invalid-dep=yes "--dependency=afterok:$1" "$work/jobs/merge.sbatch"; }

if [ "$dry_run" -eq 1 ]; then
  for f in render merge; do
    echo "=== $work/jobs/$f.sbatch"
    cat "$work/jobs/$f.sbatch"
  done
  echo "=== submit"
  echo "render=\$(sbatch --parsable $work/jobs/render.sbatch)"
  echo "sbatch --parsable --kill-on-invalid-dep=yes --dependency=afterok:\${render} $work/jobs/merge.sbatch"
  exit 0
fi

# --- the cluster: munge, then slurmctld and slurmd on this host
for tool in munged mungekey slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
  command -v "$tool" >/dev/null || skip "$tool not found (apt-get install slurm-wlm munge)"
done
[ "$(id -u)" -eq 0 ] || skip "the one-node cluster runs its daemons as root; run as root"

mkdir -m 700 "$work/munge"
mkdir -m 755 "$work/run" "$work/spool" "$work/state"
mungekey -c -k "$work/munge/munge.key" >/dev/null 2>&1 || skip "mungekey could not create a key"
socket="$work/run/munge.socket"
munged --key-file="$work/munge/munge.key" --socket="$socket" --pid-file="$work/run/munged.pid" \
  --log-file="$work/log/munged.log" --seed-file="$work/munge/munged.seed" ||
  skip "munged did not start ($(tail -n 1 "$work/log/munged.log" 2>/dev/null))"
started+=("munged:$work/run/munged.pid")

host="$(hostname -s)"
if [ -n "${SIMSLAM_SLURM_PORT:-}" ]; then
  ctld_port="$SIMSLAM_SLURM_PORT" slurmd_port=$((SIMSLAM_SLURM_PORT + 1))
else
  ctld_port="$(free_port)" slurmd_port="$(free_port)"
  while [ "$slurmd_port" = "$ctld_port" ]; do slurmd_port="$(free_port)"; done
fi
cat >"$work/slurm.conf" <<EOF
# One node, this host's $(nproc) CPUs, shared between jobs (cons_tres, CR_CPU).
ClusterName=simslam
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/run/slurmctld.pid
SlurmdPidFile=$work/run/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
# Finished jobs stay visible to scontrol for 10 minutes (no accounting here).
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$work/slurm.conf"
t_start=$(date +%s)
slurmctld -f "$SLURM_CONF" || skip "slurmctld did not start ($(tail -n 1 "$work/log/slurmctld.log" 2>/dev/null))"
started=("slurmctld:$work/run/slurmctld.pid" "${started[@]}")
slurmd -f "$SLURM_CONF" || skip "slurmd did not start ($(tail -n 1 "$work/log/slurmd.log" 2>/dev/null))"
started=("slurmd:$work/run/slurmd.pid" "${started[@]}")
for _ in $(seq 1 150); do  # the node registers within a few seconds
  state="$(sinfo -h -N -o %T 2>/dev/null | head -n 1)"
  [ "$state" = "idle" ] && break
  sleep 0.2
done
[ "$state" = "idle" ] || skip "node $host did not become idle in 30 s (state '${state:-none}')"
say "cluster up: node $host, $(nproc) CPUs, partition local ($(($(date +%s) - t_start)) s)"

# wait_jobs ID...: until none of the jobs is in the queue, at most timeout_s.
wait_jobs() {
  local ids
  ids="$(
    IFS=,
    echo "$*"
  )"
  for _ in $(seq 1 $((timeout_s * 2))); do
    [ -z "$(squeue -h -j "$ids" -o %i 2>/dev/null)" ] && return 0
    sleep 0.5
  done
  fail "jobs $ids still queued after $timeout_s s: $(squeue -j "$ids" 2>&1)"
}
# job_result ID: "STATE EXITCODE" of a finished job or array task, from scontrol.
job_result() {
  scontrol show job -o "$1" | tr ' ' '\n' | awk -F= '$1=="JobState"{s=$2} $1=="ExitCode"{e=$2} END{print s, e}'
}

# --- the sharded run: the job array, then the merge after every shard succeeded
t0=$(date +%s)
render="$(submit_render)"
submitted+=("$render")
merge="$(submit_merge "$render")"
submitted+=("$merge")
say "submitted render array $render (tasks 0-$((shards - 1))) and merge $merge (afterok:$render)"
wait_jobs "$render" "$merge"
for i in $(seq 0 $((shards - 1))); do
  result="$(job_result "${render}_$i")"
  [ "$result" = "COMPLETED 0:0" ] || fail "render task ${render}_$i: $result ($(cat "$work"/log/render_"${render}"_"$i".log))"
done
result="$(job_result "$merge")"
[ "$result" = "COMPLETED 0:0" ] || fail "merge job $merge: $result"
t_sharded=$(($(date +%s) - t0))
for i in $(seq 0 $((shards - 1))); do
  start="$(scontrol show job -o "${render}_$i" | tr ' ' '\n' | awk -F= '$1=="StartTime"{print $2}')"
  say "  task ${render}_$i: COMPLETED, exit 0:0, started $start"
done
say "  merge $merge: COMPLETED, exit 0:0, started after the array"
submitted=()

# --- the same config in one process, and the byte comparison
t0=$(date +%s)
"$simslam" generate "$config" --out "$single" --frames "$frames" -q >/dev/null
t_single=$(($(date +%s) - t0))
count="$(find "$single" -type f | wc -l)"
[ "$(find "$single/rgb" -type f | wc -l)" -eq "$frames" ] || fail "single run: not $frames RGB frames"
if ! diff -r "$single" "$out" >"$work/diff.txt" 2>&1; then
  fail "sharded and single-process datasets differ: $(head -n 5 "$work/diff.txt")"
fi
say "byte-identical: $count files of the $shards-shard Slurm run equal the single-process run" \
  "($frames frames at 160x120; Slurm $t_sharded s, single process $t_single s)"

# --- a suite through the cluster, then with the local backend: the same verdicts
if [ -n "$suite" ]; then
  t0=$(date +%s)
  status=0
  "$simslam" suite "$suite" --out "$work/suite_slurm" --cache "$work/suite_cache" --backend slurm \
    --backend-option poll=0.5 >"$work/log/suite_slurm.log" 2>&1 || status=$?
  [ "$status" -eq 0 ] || fail "suite --backend slurm exited $status: $(tail -n 20 "$work/log/suite_slurm.log")"
  t_suite=$(($(date +%s) - t0))
  # Every dataset generation and every run must have been a Slurm job.
  jobs="$(squeue -h -t all -o '%j %T' | grep -v '^simslam-render \|^simslam-merge ' | grep -c ' COMPLETED$' || true)"
  expected="$(/usr/bin/python3 -c 'import json, sys; s = json.load(open(sys.argv[1]))
print(s["datasets"]["generated"] + sum(len(sc["runs"]) for sc in s["scenarios"]))' "$work/suite_slurm/summary.json")"
  [ "$jobs" -eq "$expected" ] || fail "suite --backend slurm: $jobs completed Slurm jobs, expected $expected"
  "$simslam" suite "$suite" --out "$work/suite_local" --cache "$work/suite_cache" -j 2 \
    >"$work/log/suite_local.log" 2>&1 || fail "suite --backend local: $(tail -n 20 "$work/log/suite_local.log")"
  /usr/bin/python3 - "$work/suite_slurm/summary.json" "$work/suite_local/summary.json" <<'PY' ||
import json, sys
slurm, local = (json.load(open(p)) for p in sys.argv[1:])
# The SLAM's threads make its runs differ in the 4th digit (its repeat
# spread), so means agree within a relative tolerance; the replay exactly.
REL = 0.05
def means(s):
    return {sc["name"]: (sc["status"], {m["key"]: m["mean"] for m in sc["metrics"] if m["key"] != "wall_s"})
            for sc in s["scenarios"]}
assert slurm["backend"] == "slurm" and local["backend"] == "local", (slurm["backend"], local["backend"])
a, b = means(slurm), means(local)
assert a.keys() == b.keys(), (a, b)
for name in a:
    assert a[name][0] == b[name][0] == "pass", (name, a[name], b[name])
    for key, value in a[name][1].items():
        other = b[name][1][key]
        assert abs(value - other) <= REL * max(abs(value), abs(other)) + 1e-12, (name, key, value, other)
print(f"slurm_local: {len(a)} scenarios pass with both backends, metric means within {REL:.0%}")
PY
    fail "the slurm and local suite runs disagree"
  say "suite $suite through Slurm: passed, $jobs jobs (dataset and runs; $t_suite s)"
fi
say "ok ($(($(date +%s) - t_start)) s from cluster start)"
