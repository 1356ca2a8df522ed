# Shared by the tests/deploy scripts (sourced): progress lines, failing, and polling with a
# timeout. Set CRANE_TEST_NAME (the log prefix) and, optionally, CRANE_WAIT_POLL_S (how often
# wait_until polls, default 0.2 s) before sourcing.

exec 3>&2  # log and fail write here, also from inside redirected wait conditions
crane_test_t0=$(date +%s.%N)

# Seconds since $1 (a `date +%s.%N` stamp; default: the start of the test), 3 decimals.
elapsed() { awk -v now="$(date +%s.%N)" -v t="${1:-$crane_test_t0}" 'BEGIN { printf "%.3f", now - t }'; }
# True when the awk expression over a and b holds (numbers as Fast DDS and jq print them).
holds() { awk -v a="$1" -v b="$2" "BEGIN { exit !($3) }"; }
log() { printf '[%s %6.2fs] %s\n' "$CRANE_TEST_NAME" "$(elapsed)" "$*" >&3; }
fail() { log "FAIL: $*"; exit 1; }

# Polls `$@` every CRANE_WAIT_POLL_S until it succeeds, or fails after `timeout_s` seconds.
wait_until() {
  local timeout_s=$1 what=$2
  shift 2
  local start
  start=$(date +%s.%N)
  until "$@" >/dev/null 2>&1; do
    holds "$(elapsed "$start")" "$timeout_s" 'a < b' || fail "timed out after ${timeout_s}s waiting for $what"
    sleep "${CRANE_WAIT_POLL_S:-0.2}"
  done
}
