# Sourced by every command-line test (tests/cli/*.sh): a scratch folder
# removed on exit, fail, and the run half of the bad-input check (exit
# status 2 and exactly one line on stderr). Each script greps the line its
# own way (regex, literal) and checks what its command must leave behind.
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
