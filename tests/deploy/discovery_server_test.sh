#!/usr/bin/env bash
# Discovery through a Fast DDS Discovery Server, end to end on loopback: starts
# `fastdds discovery` from the crane_ds_server profile of configs/discovery-server-profile.xml,
# the four services and cranectl as its clients (a copy of configs/lab-crane.yaml whose
# dds.profile_file names that profile), checks that every service runs on loopback-only
# transports, submits the paper's experiment and checks the outcome.
#
#   tests/deploy/discovery_server_test.sh BUILD_DIR [SOURCE_DIR]
#
# Environment: CRANE_DOMAIN_ID (default 62), CRANE_DS_PORT (server port, default 11811),
# CRANE_TEST_KEEP=1 keeps the work folder (logs).
set -euo pipefail
CRANE_TEST_NAME=discovery-server-test
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
build="$(cd "${1:?usage: discovery_server_test.sh BUILD_DIR [SOURCE_DIR]}" && pwd)"
src="$(cd "${2:-$(dirname "${BASH_SOURCE[0]}")/../..}" && pwd)"
export CRANE_DOMAIN_ID="${CRANE_DOMAIN_ID:-62}" SKIP_DEFAULT_XML_FILE=1
port="${CRANE_DS_PORT:-11811}"
command -v jq >/dev/null || fail "jq missing (deploy/install-deps.sh installs it)"

work="$(mktemp -d -t crane-ds-test.XXXXXX)"
pids=()
teardown() {
  local status=$? pid
  trap - EXIT
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  if [ "$status" -ne 0 ]; then
    for f in "$work"/*.log; do log "--- $(basename "$f")"; tail -n 15 "$f" >&2; done
  fi
  if [ "${CRANE_TEST_KEEP:-0}" = 1 ] || [ "$status" -ne 0 ]; then log "logs in $work"; else rm -rf "$work"; fi
  exit "$status"
}
trap teardown EXIT

# The shipped profile and plant file, with this test's server port.
sed "s|<port>11811</port>|<port>$port</port>|" "$src/configs/discovery-server-profile.xml" >"$work/discovery-server-profile.xml"
grep -q "<port>$port</port>" "$work/discovery-server-profile.xml" || fail "no server port in the profile"
sed 's|^\( *profile_file:\).*|\1 discovery-server-profile.xml|' "$src/configs/lab-crane.yaml" >"$work/plant.yaml"
grep -q 'profile_file: discovery-server-profile.xml' "$work/plant.yaml" || fail "could not point the plant file at the profile"

# `fastdds discovery ARGS` runs `fast-discovery-server ARGS` as a child of a Python wrapper that
# does not pass SIGTERM on: start the server binary itself so that the teardown stops it.
server="$(command -v fast-discovery-server || true)"
[ -n "$server" ] || fail "fast-discovery-server (fastdds-tools) missing"
"$server" -x "crane_ds_server@$work/discovery-server-profile.xml" >"$work/server.log" 2>&1 &
pids+=("$!")
server_running() {
  kill -0 "${pids[0]}" 2>/dev/null || fail "the discovery server exited: $(cat "$work/server.log")"
  grep -q "Server is running" "$work/server.log"
}
wait_until 15 "the discovery server" server_running
grep -q "UDPv4:\[127.0.0.1\]:$port" "$work/server.log" || fail "server not on 127.0.0.1:$port: $(cat "$work/server.log")"
log "discovery server on 127.0.0.1:$port"

for s in simulator controller planner dispatcher; do
  "$build/services/$s/crane-$s" --config "$work/plant.yaml" --health-file "$work/$s.health" >"$work/$s.log" 2>&1 &
  pids+=("$!")
done
for s in simulator controller planner dispatcher; do
  wait_until 20 "crane-$s to be up" test -f "$work/$s.health"
  # A profile named by dds.profile_file is taken as it is: check it gave loopback-only transports.
  grep -qE "profile $work/discovery-server-profile.xml, UDPv4\[127\.0\.0\.1\](,|\$)" "$work/$s.log" ||
    fail "crane-$s not on the discovery-server profile's loopback transports: $(head -n1 "$work/$s.log")"
done
log "services up as discovery-server clients; submitting the paper's experiment"

set +e
"$build/services/cranectl/cranectl" submit --config "$work/plant.yaml" --job "ds-test-$$" \
  --to 0.6 --cable-travel 0.4 --cable-end 0.4 --vmax 0.3 --alpha 5 --wait --timeout 60 \
  >"$work/result.json" 2>"$work/cranectl.log"
rc=$?
set -e
[ "$rc" -eq 0 ] || fail "cranectl submit exited $rc: $(cat "$work/result.json")"
jq -e '
  .state == "succeeded"
  and .outcome.final_position_error_mm < 2
  and .outcome.residual_swing_deg < 0.5
  and .outcome.max_swing_rad <= 1.1 * .plan.peak_swing_rad' "$work/result.json" >/dev/null ||
  fail "outcome out of tolerance: $(cat "$work/result.json")"
log "PASS: $(jq -c '{error_mm: .outcome.final_position_error_mm, residual_deg: .outcome.residual_swing_deg, max_deg: .outcome.max_swing_deg, planned_deg: .plan.peak_swing_deg}' "$work/result.json")"
