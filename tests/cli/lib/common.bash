# Sourced by every command-line test (tests/cli/*.sh): a scratch folder
# removed on exit, fail, and the run half of the bad-input check (exit
# status 2 and exactly one line on stderr). Each script greps the line its
# own way (regex, literal) and checks what its command must leave behind;
# small_config writes the small sequence config most of them generate.
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

# expect_status2 LABEL COMMAND...: COMMAND exits 2 with one line of stderr,
# left in "$tmp/stderr" for the caller's message check.
expect_status2() {
  local label="$1"
  shift
  local status=0
  "$@" >"$tmp/stdout" 2>"$tmp/stderr" || status=$?
  [ "$status" -eq 2 ] || fail "$label: exit status $status, expected 2: $(cat "$tmp/stderr")"
  [ "$(wc -l <"$tmp/stderr")" -eq 1 ] || fail "$label: expected one stderr line, got: $(cat "$tmp/stderr")"
}

# small_config FILE WIDTH HEIGHT [LINE...]: the tests' small, fast sequence
# config (a two-room flat, a 10 Hz tour, the fast preset, Kinect v1 depth),
# then any further top-level YAML lines (a pair: section, ...).
small_config() {
  local file="$1" width="$2" height="$3"
  shift 3
  {
    echo "scene: {type: procedural, num_rooms: 2, total_area: 30, texture_resolution: 32, seed: 4}"
    echo "trajectory: {type: tour, rate_hz: 10, max_speed: 0.6}"
    echo "camera: {width: $width, height: $height, hfov_deg: 80}"
    echo "renderer: {preset: fast}"
    echo "sensor: {depth: {model: kinect_v1}}"
    [ $# -eq 0 ] || printf '%s\n' "$@"
  } >"$file"
}
