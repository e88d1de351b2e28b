#!/usr/bin/env bash
# tools/slurm_local.sh --dry-run, without a cluster: the job scripts carry the
# array range, the shard argument from Slurm's array variables and the merge,
# the merge is submitted afterok on the array; then the scripts themselves run
# the way Slurm would run them (each array task with its SLURM_ARRAY_* values,
# out of order), a merge before the last shard is refused, and the merged
# dataset equals a single-process run byte for byte.
# Usage: slurm_dry_run.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam="$(realpath "$1")"
src="$2"
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"

script="$src/tools/slurm_local.sh"
work="$tmp/w"
"$script" --dry-run --simslam "$simslam" --work "$work" --frames 8 >"$tmp/dry.txt"
render="$work/jobs/render.sbatch"
merge="$work/jobs/merge.sbatch"
[ -f "$render" ] && [ -f "$merge" ] || fail "dry run wrote no job scripts: $(ls -R "$work")"
[ ! -e "$work/slurm.conf" ] && [ ! -e "$work/run" ] || fail "dry run set up a cluster: $(ls "$work")"

# expect FILE LITERAL: FILE has a line containing LITERAL.
expect() { grep -Fq -e "$2" "$1" || fail "$(basename "$1"): no line with '$2': $(cat "$1")"; }
expect "$render" "#SBATCH --array=0-3"
expect "$render" "#SBATCH --output=$work/log/render_%A_%a.log"
expect "$render" "\"$simslam\" generate \"$work/config.yaml\" --out \"$work/sharded\" --frames 8 -q"
expect "$render" '--shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}"'
expect "$merge" "\"$simslam\" generate \"$work/config.yaml\" --out \"$work/sharded\" --frames 8 -q --merge"
! grep -q -e "--array\|--shard" "$merge" || fail "merge.sbatch: is an array or a shard: $(cat "$merge")"
expect "$tmp/dry.txt" "render=\$(sbatch --parsable $render)"
expect "$tmp/dry.txt" "sbatch --parsable --kill-on-invalid-dep=yes --dependency=afterok:\${render} $merge"
for f in "$render" "$merge"; do
  bash -n "$f" || fail "$(basename "$f"): not valid bash"
  expect "$tmp/dry.txt" "=== $f"
done

# Bad arguments: one line of usage, exit 2.
status=0
"$script" --shards-please >/dev/null 2>"$tmp/stderr" || status=$?
[ "$status" -eq 2 ] || fail "unknown argument: exit $status, expected 2"
grep -q "unknown argument '--shards-please'" "$tmp/stderr" || fail "unknown argument: $(cat "$tmp/stderr")"

# Run the scripts as Slurm would: array tasks in any order, then the merge.
run_task() { SLURM_ARRAY_TASK_ID="$1" SLURM_ARRAY_TASK_COUNT=4 bash "$render" >/dev/null; }
for i in 3 0 2; do run_task "$i"; done
status=0
bash "$merge" >/dev/null 2>"$tmp/stderr" || status=$?
[ "$status" -eq 2 ] || fail "merge with shard 1 missing: exit $status, expected 2"
grep -q "run the missing shards" "$tmp/stderr" || fail "merge with shard 1 missing: $(cat "$tmp/stderr")"
run_task 1
bash "$merge" >/dev/null
"$simslam" generate "$work/config.yaml" --out "$tmp/single" --frames 8 -q >/dev/null
[ "$(ls "$tmp/single/rgb" | wc -l)" -eq 8 ] || fail "single run: not 8 RGB frames"
diff -r "$tmp/single" "$work/sharded" >"$tmp/diff.txt" || fail "sharded != single: $(head -n 5 "$tmp/diff.txt")"
echo "slurm_dry_run: ok"
