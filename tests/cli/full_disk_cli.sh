#!/usr/bin/env bash
# A full disk, made real: a small tmpfs mounted in a private mount namespace.
# `generate` and `slam` stop with one stderr line that names the file and
# says the disk is full, exit non-zero, and leave no manifest.json / run.json
# that would pass for complete. Nothing complete is lost: with the disk
# grown, `generate --resume` ends in the same bytes as a run on a roomy disk,
# and `slam` reruns into its folder. Exits 77 (skipped) where no mount
# namespace can be made.
# Usage: full_disk_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
if [ -z "${SIMSLAM_FULL_DISK_NS:-}" ]; then
  # Root gets a plain mount namespace, anyone else a user namespace too.
  for flags in -m -rm; do
    if unshare "$flags" true 2>/dev/null; then
      exec unshare "$flags" env SIMSLAM_FULL_DISK_NS=1 bash "$0" "$@"
    fi
  done
  echo "SKIP: cannot make a mount namespace (unshare -m / -rm)"
  exit 77
fi
simslam="$1"
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"

# A sequence of a few MB: 160x120, 30 frames.
small_config "$tmp/seq.yaml" 160 120
"$simslam" generate "$tmp/seq.yaml" --out "$tmp/roomy" --frames 30 -q >/dev/null
total_kb=$(du -sk "$tmp/roomy" | cut -f1)

mkdir -p "$tmp/disk"
mount -t tmpfs -o size=$((total_kb / 2))k tmpfs "$tmp/disk" || {
  echo "SKIP: cannot mount a tmpfs here"
  exit 77
}
trap 'umount "$tmp/disk" 2>/dev/null; rm -rf "$tmp"' EXIT

# expect_full LABEL COMMAND...: non-zero exit, one error line (notes aside)
# naming the file and saying the disk is full.
expect_full() {
  local label="$1" status=0
  shift
  "$@" >"$tmp/stdout" 2>"$tmp/stderr" || status=$?
  [ "$status" -ne 0 ] || fail "$label: exit 0 on a full disk"
  grep -v '^simslam: note: ' "$tmp/stderr" >"$tmp/errors" || true
  [ "$(wc -l <"$tmp/errors")" -eq 1 ] || fail "$label: expected one error line, got: $(cat "$tmp/stderr")"
  grep -q "^simslam: $tmp/disk/.*: No space left on device" "$tmp/errors" ||
    fail "$label: the line does not name the file and the full disk: $(cat "$tmp/errors")"
}

# --- generate: stops, then resumes to the bytes of the roomy run
expect_full "generate" "$simslam" generate "$tmp/seq.yaml" --out "$tmp/disk/out" --frames 30 -q
[ ! -e "$tmp/disk/out/manifest.json" ] || fail "generate: manifest.json written on a full disk"
done_frames=$(ls "$tmp/disk/out/.simslam/frames" 2>/dev/null | wc -l)
[ "$done_frames" -ge 1 ] && [ "$done_frames" -lt 30 ] ||
  fail "generate: $done_frames frames committed before the disk filled (make the disk larger or smaller)"
mount -o remount,size=64m "$tmp/disk"
"$simslam" generate "$tmp/seq.yaml" --out "$tmp/disk/out" --frames 30 --resume -q >"$tmp/stdout" ||
  fail "generate --resume after the disk grew"
diff -r "$tmp/roomy" "$tmp/disk/out" >/dev/null ||
  fail "resumed dataset differs: $(diff -rq "$tmp/roomy" "$tmp/disk/out" | head -3)"
"$simslam" info "$tmp/disk/out" >/dev/null || fail "info: the resumed dataset does not check clean"

# --- slam: fill all but a few kB, then free it and rerun into the same folder
rm -rf "$tmp/disk/out"
mount -o remount,size=4m "$tmp/disk"
head -c $((4096 * 1024 - 96 * 1024)) /dev/zero >"$tmp/disk/filler" 2>/dev/null || true
expect_full "slam" "$simslam" slam "$tmp/roomy" --out "$tmp/disk/run" -q
[ ! -e "$tmp/disk/run/run.json" ] || fail "slam: run.json written on a full disk"
status=0
"$simslam" eval run "$tmp/roomy" "$tmp/disk/run" --out "$tmp/report" >/dev/null 2>"$tmp/stderr" || status=$?
[ "$status" -eq 2 ] || fail "eval run of the cut run: exit $status, expected 2 (refused)"
rm "$tmp/disk/filler"
"$simslam" slam "$tmp/roomy" --out "$tmp/disk/run" -q >/dev/null || fail "slam rerun after the disk was freed"
[ -s "$tmp/disk/run/run.json" ] || fail "slam rerun: no run.json"
echo "full_disk_cli: ok"
