#!/usr/bin/env bash
# `simslam scene` on mesh files assimp's importers did not survive (issue 16):
# a binary PLY without end_header (segfault), a PLY cut inside its header
# (hang), an 801-byte PLY claiming 1e8 vertices (49 s, 2.9 GB), an MTL with
# map_Kd before newmtl (segfault). Each exits 2 at once with one line naming
# the file. And a Habitat stage config is reported as the source of the axes.
# Usage: scene_files_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam="$1"
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"

# expect_bad NAME LITERAL FILE: exit 2 within 10 s, one stderr line containing LITERAL.
expect_bad() {
  local name="$1" want="$2" file="$3"
  expect_status2 "$name" timeout 10 "$simslam" scene "$file" --out "$tmp/out_$name.ply"
  grep -qF -- "$want" "$tmp/stderr" || fail "$name: stderr lacks '$want': $(cat "$tmp/stderr")"
  [ ! -e "$tmp/out_$name.ply" ] || fail "$name: output written"
}

header='ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n'
{ printf "$header"; printf 'element face 1\nproperty list uchar int vertex_indices\n'; head -c 48 /dev/zero | tr '\0' '\1'; } \
  >"$tmp/no_end_header.ply"
expect_bad no_end_header "no_end_header.ply: PLY header has no end_header line" "$tmp/no_end_header.ply"

printf 'ply\nformat ascii 1.0\nelement vertex 3\nproper' >"$tmp/cut_header.ply"
expect_bad cut_header "cut_header.ply: PLY header has no end_header line" "$tmp/cut_header.ply"

printf 'ply\nformat binary_little_endian 1.0\nelement vertex 100000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n' \
  >"$tmp/huge.ply"
head -c $((801 - $(stat -c %s "$tmp/huge.ply"))) /dev/zero >>"$tmp/huge.ply"
[ "$(stat -c %s "$tmp/huge.ply")" -eq 801 ] || fail "huge.ply is not 801 bytes"
expect_bad huge "huge.ply: truncated: element 'vertex'" "$tmp/huge.ply"

printf 'map_Kd tex.png\nnewmtl m\n' >"$tmp/bad.mtl"
printf 'mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n' >"$tmp/bad.obj"
expect_bad mtl "bad.mtl:1: 'map_Kd' before any newmtl" "$tmp/bad.obj"

# A z-up OBJ exported as a glb would need assimp's exporter; a PLY with a
# stage config beside it shows the same: the config, not the extension,
# decides, and the summary says which.
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n4 0 0\n0 0 2\n3 0 1 2\n' \
  >"$tmp/wall.ply"
printf '{"render_asset": "wall.ply", "up": [0,1,0], "front": [0,0,-1]}' >"$tmp/wall.stage_config.json"
"$simslam" scene "$tmp/wall.ply" --out "$tmp/wall_out.ply" >"$tmp/stdout" 2>"$tmp/stderr" ||
  fail "wall: $(cat "$tmp/stderr")"
grep -qF "wall.stage_config.json" "$tmp/stdout" || fail "wall: axes source not reported: $(cat "$tmp/stdout")"
grep -qF "bounds 4.00 x 2.00 x 0.00 m" "$tmp/stdout" || fail "wall: not turned y-up: $(cat "$tmp/stdout")"
echo "scene_files_cli: all checks passed"
