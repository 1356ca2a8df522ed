#!/usr/bin/env bash
# Vendor interop, end to end on loopback: the four services (Fast DDS 2.9) and an MES client
# written against Eclipse Cyclone DDS's C API (tests/interop/mes_client.c, types from
# idl/crane.idl by Cyclone's idlc). The client submits the paper's experiment (0 -> 0.6 m,
# cable 0.4 m, Vmax 0.3 m/s, alpha 5) and follows its status to `succeeded` and the crane's
# telemetry; then it emergency-stops the crane until the dispatcher's heartbeat lists it, and
# releases it with a ResetCommand (crane/reset_command, interface version 5) until it no longer
# does. The test checks what it saw, and that both services logged the reset as a safety event.
#
#   tests/interop/cyclone_mes_test.sh BUILD_DIR MES_CLIENT [SOURCE_DIR]
#
# Network: the services use the plant file tests/integration/lab-crane-it.yaml, whose profile
# is configs/loopback-profile.xml (UDPv4 on 127.0.0.1, unicast peers, no multicast); the client
# uses tests/interop/cyclone-loopback.xml (CYCLONEDDS_URI: interface 127.0.0.1, no multicast,
# peer 127.0.0.1). Nothing is sent outside 127.0.0.0/8.
# Environment: CRANE_DOMAIN_ID (default 50), CRANE_TEST_KEEP=1 keeps the work folder (logs),
# CRANE_INTEROP_CYCLONE_VERBOSITY (Cyclone's trace level, default config).
# Exit 0 when the job succeeded as the Cyclone client saw it; 1 with the reason otherwise.
set -euo pipefail
CRANE_TEST_NAME=interop-cyclone-mes
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "$here/../deploy/lib.sh"
build="$(cd "${1:?usage: cyclone_mes_test.sh BUILD_DIR MES_CLIENT [SOURCE_DIR]}" && pwd)"
client="${2:?usage: cyclone_mes_test.sh BUILD_DIR MES_CLIENT [SOURCE_DIR]}"
src="$(cd "${3:-$here/../..}" && pwd)"
[ -x "$client" ] || fail "MES client '$client' is not an executable"

export CRANE_DOMAIN_ID="${CRANE_DOMAIN_ID:-50}" SKIP_DEFAULT_XML_FILE=1
# The plant file names the loopback profile; no other profile may take over.
unset FASTRTPS_DEFAULT_PROFILES_FILE FASTDDS_DEFAULT_PROFILES_FILE
# The integration tests' plant file: the lab crane, the loopback profile.
plant="$src/tests/integration/lab-crane-it.yaml"
job_id="cyclone-mes-$$"

work="$(mktemp -d -t crane-interop.XXXXXX)"
# The dispatcher's job store in the test's folder (not next to the shared plant file).
export CRANE_JOB_STORE="$work/jobs.sqlite"
export CYCLONEDDS_URI="file://$here/cyclone-loopback.xml" CRANE_INTEROP_LOG_DIR="$work"
services=(simulator controller planner dispatcher)
pids=()

# Stops every process this test started (TERM, then KILL after 10 s), also on failure and on
# a signal; prints the logs when the test failed.
teardown() {
  local status=$? pid i t0
  trap - EXIT INT TERM
  t0=$(date +%s.%N)
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for ((i = 0; i < 50; ++i)); do
    local alive=0
    for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ "$alive" -eq 0 ] && break
    sleep 0.2
  done
  for pid in "${pids[@]}"; do
    if kill -0 "$pid" 2>/dev/null; then
      log "process $pid ignored SIGTERM for 10 s: killing it"
      kill -KILL "$pid" 2>/dev/null || true
    fi
    wait "$pid" 2>/dev/null || true
  done
  log "stopped every process of the test in $(elapsed "$t0") s"
  if [ "$status" -ne 0 ]; then
    for f in "$work"/*.log; do
      [ -f "$f" ] || continue
      log "--- $(basename "$f")"
      tail -n 15 "$f" >&2
    done
  fi
  if [ "${CRANE_TEST_KEEP:-0}" = 1 ] || [ "$status" -ne 0 ]; then log "logs in $work"; else rm -rf "$work"; fi
  exit "$status"
}
trap teardown EXIT
trap 'log "interrupted"; exit 130' INT TERM

for s in "${services[@]}"; do
  [ -x "$build/services/$s/crane-$s" ] || fail "crane-$s is not built in $build"
done

log "domain $CRANE_DOMAIN_ID, work folder $work"
for s in "${services[@]}"; do
  "$build/services/$s/crane-$s" --config "$plant" --health-file "$work/$s.health" >"$work/$s.log" 2>&1 &
  pids+=("$!")
done
service_up() {  # $1 index into services / pids
  kill -0 "${pids[$1]}" 2>/dev/null || fail "crane-${services[$1]} exited: $(tail -n 5 "$work/${services[$1]}.log")"
  test -f "$work/${services[$1]}.health"
}
for i in "${!services[@]}"; do
  wait_until 20 "crane-${services[$i]} to be up" service_up "$i"
  grep -qE "UDPv4\[127\.0\.0\.1\](,|\$)" "$work/${services[$i]}.log" ||
    fail "crane-${services[$i]} is not on the loopback profile: $(head -n 1 "$work/${services[$i]}.log")"
done
log "services up on loopback; the Cyclone DDS client submits job $job_id"

# The client has its own timeouts (matching 20 s, the job 60 s); this one only guards a hang.
# It runs in the background so that a signal to this script is handled at once.
timeout -k 5 100 "$client" --job-id "$job_id" --crane-id lab-crane --to 0.6 --cable-travel 0.4 \
  --cable-end 0.4 --vmax 0.3 --alpha 5 --match-timeout-s 20 --job-timeout-s 60 --estop-and-reset \
  >"$work/result.txt" 2>"$work/mes_client.log" &
client_pid=$!
pids+=("$client_pid")
set +e
wait "$client_pid"
rc=$?
set -e
sed 's/^/    /' "$work/mes_client.log" >&2
case "$rc" in
  0) ;;
  124) fail "the MES client hung (killed after 100 s)" ;;
  *) fail "the MES client exited $rc: $(cat "$work/result.txt")" ;;
esac

# What the Cyclone client saw: the job's own id, `succeeded`, telemetry of the crane.
result="$(cat "$work/result.txt")"
field() { sed -n "s/.* $1=\([^ ]*\).*/\1/p" <<<" $result"; }
[ "$(field job_id)" = "$job_id" ] || fail "the result is not about job $job_id: $result"
[ "$(field state)" = succeeded ] || fail "job $job_id did not succeed: $result"
holds "$(field statuses)" 1 'a >= b' || fail "no status of job $job_id reached the client: $result"
holds "$(field telemetry)" 1 'a >= b' || fail "no telemetry of lab-crane reached the client: $result"
# Its emergency stop latched the crane, and its reset (crane/reset_command, version 5) released it:
# both services read the Cyclone samples, and logged the reset as a safety event.
holds "$(field estop_latched_s)" 0 'a >= b' || fail "the Cyclone client's emergency stop did not latch: $result"
holds "$(field reset_released_s)" 0 'a >= b' || fail "the Cyclone client's reset did not release: $result"
for s in controller dispatcher; do
  grep -q "safety: reset.*person 'cyclone-interop' as identity 'operator'" "$work/$s.log" ||
    fail "crane-$s did not log the Cyclone client's reset"
done

# Every service must have survived the foreign client.
for i in "${!services[@]}"; do
  kill -0 "${pids[$i]}" 2>/dev/null || fail "crane-${services[$i]} exited during the test"
done
# Cyclone must have run on the loopback interface only (its trace, at verbosity config or
# finer, names the interfaces it selected).
selected="$(grep -m1 "selected interfaces:" "$work/cyclonedds.log" 2>/dev/null || true)"
[ -n "$selected" ] || fail "no 'selected interfaces' line in $work/cyclonedds.log (CYCLONEDDS_URI not taken?)"
grep -qE "selected interfaces: lo \(index [0-9]+ priority [0-9]+\)\$" <<<"$selected" ||
  fail "Cyclone DDS not on the loopback interface only: ${selected#*: }"
log "PASS: $result"
