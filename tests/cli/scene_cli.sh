#!/usr/bin/env bash
# `simslam scene`: every committed scene config exports a PLY whose face count
# is the printed triangle count; OBJ export reloads to the same size; bad
# input exits 2 with one stderr line naming the file and leaves no output.
# Usage: scene_cli.sh SIMSLAM_BINARY SOURCE_DIR
set -euo pipefail
simslam="$1"
src="$2"
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.bash"


# The number before " triangles" in the command's summary line.
triangles_of() { grep -Eo '[0-9]+ triangles' "$1" | head -n1 | cut -d' ' -f1; }
# The face count in a PLY header (the header is text even in binary files).
ply_faces() { grep -a -m1 '^element face ' "$1" | cut -d' ' -f3 | tr -d '\r'; }

# --- every config in configs/scenes exports and reports its size
configs=("$src"/configs/scenes/*.yaml)
[ ${#configs[@]} -ge 2 ] || fail "expected at least two configs in configs/scenes"
for config in "${configs[@]}"; do
  name="$(basename "$config" .yaml)"
  out="$tmp/ok/$name.ply"
  "$simslam" scene "$config" --out "$out" >"$tmp/stdout" 2>"$tmp/stderr" || fail "$name: exit status $?: $(cat "$tmp/stderr")"
  [ -s "$out" ] || fail "$name: no PLY written"
  [ "$(head -n1 "$out")" = "ply" ] || fail "$name: $out is not a PLY"
  grep -Eq "^scene '$name': [1-9][0-9]* triangles, .* [0-9]+ rooms, " "$tmp/stdout" ||
    fail "$name: summary line missing: $(cat "$tmp/stdout")"
  [ "$(triangles_of "$tmp/stdout")" = "$(ply_faces "$out")" ] || fail "$name: printed triangles != PLY faces"
done

# The mesh-file example: a known room (74 triangles, no floor plan, 12 m^2 of floor).
"$simslam" scene "$src/configs/scenes/mesh_file.yaml" --out "$tmp/mesh_file.ply" >"$tmp/stdout"
grep -q "74 triangles, .* 0 rooms, .* floor area 12.0 m^2" "$tmp/stdout" || fail "mesh_file: $(cat "$tmp/stdout")"

# The default apartment has rooms; its OBJ export reloads with the same triangle count.
"$simslam" scene default --out "$tmp/obj/scene.obj" >"$tmp/stdout"
grep -Eq "triangles, .* [1-9][0-9]* rooms" "$tmp/stdout" || fail "default: no rooms: $(cat "$tmp/stdout")"
default_triangles="$(triangles_of "$tmp/stdout")"
[ -s "$tmp/obj/scene.obj" ] && [ -s "$tmp/obj/scene.mtl" ] || fail "default: OBJ or MTL missing"
ls "$tmp/obj/scene_textures/"*.png >/dev/null 2>&1 || fail "default: no PNG textures beside the OBJ"
grep -q '^map_Kd scene_textures/' "$tmp/obj/scene.mtl" || fail "default: MTL texture paths are not relative"
"$simslam" scene "$tmp/obj/scene.obj" --out "$tmp/back.ply" >"$tmp/stdout"
[ "$(triangles_of "$tmp/stdout")" = "$default_triangles" ] || fail "OBJ reload: $(cat "$tmp/stdout")"

# --- bad input: exit 2, exactly one stderr line that names `want`, no output
expect_bad() {
  local label="$1" want="$2" input="$3" out_name="${4:-out.ply}"
  local out_dir="$tmp/bad_$label"
  mkdir -p "$out_dir"
  expect_status2 "$label" "$simslam" scene "$input" --out "$out_dir/$out_name"
  grep -qF -- "$want" "$tmp/stderr" || fail "$label: stderr does not say '$want': $(cat "$tmp/stderr")"
  [ -z "$(ls -A "$out_dir")" ] || fail "$label: left output behind: $(ls -A "$out_dir")"
}

mkdir -p "$tmp/in"
expect_bad missing_file "$tmp/in/missing.obj: no such file" "$tmp/in/missing.obj"

printf 'scene:\n  type: procedural\n  num_room: 3\n' >"$tmp/in/bad_key.yaml"
expect_bad unknown_key "$tmp/in/bad_key.yaml:3: scene.num_room: unknown key" "$tmp/in/bad_key.yaml"

printf 'scene:\n  type: procedural\n  furniture_density: lots\n' >"$tmp/in/bad_value.yaml"
expect_bad bad_value "$tmp/in/bad_value.yaml:3: scene.furniture_density:" "$tmp/in/bad_value.yaml"

printf 'o broken\nv 0 0 0\nv 1 0 0\nv 1 nan 1\nf 1 2 3\n' >"$tmp/in/nan.obj"
expect_bad nan_mesh "$tmp/in/nan.obj: vertex 2 of mesh 'broken' is not finite" "$tmp/in/nan.obj"

: >"$tmp/in/empty.obj"
expect_bad empty_mesh "$tmp/in/empty.obj: file is empty" "$tmp/in/empty.obj"

printf 'v 0 0 0\nv 1 0 0\nv 1 1 0\n' >"$tmp/in/no_faces.obj"
expect_bad no_faces "$tmp/in/no_faces.obj: contains no triangles" "$tmp/in/no_faces.obj"

printf 'scene:\n  type: file\n  file: nan.obj\n' >"$tmp/in/nan_mesh.yaml"
expect_bad nan_via_config "$tmp/in/nan_mesh.yaml:3: scene.file: $tmp/in/nan.obj: vertex 2" "$tmp/in/nan_mesh.yaml"

expect_bad unknown_format "out.stl: unknown scene export format '.stl'" "$src/configs/scenes/mesh_file.yaml" out.stl

# --- a missing texture is a warning, not an error
printf 'newmtl m\nKd 0.5 0.5 0.5\nmap_Kd gone.png\n' >"$tmp/in/tex.mtl"
printf 'mtllib tex.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nusemtl m\nf 1 2 3\n' >"$tmp/in/tex.obj"
"$simslam" scene "$tmp/in/tex.obj" --out "$tmp/tex.ply" >"$tmp/stdout" 2>"$tmp/stderr" ||
  fail "missing texture: exit status $?"
[ "$(wc -l <"$tmp/stderr")" -eq 1 ] && grep -qF "warning: $tmp/in/tex.obj: texture 'gone.png' not found" "$tmp/stderr" ||
  fail "missing texture: expected one warning, got: $(cat "$tmp/stderr")"
[ -s "$tmp/tex.ply" ] || fail "missing texture: no PLY written"

echo "scene_cli: all checks passed"
