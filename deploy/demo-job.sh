#!/usr/bin/env bash
# Runs the main job on an already built tree: starts the four services on loopback DDS, submits
# the paper's experiment (0 → 0.6 m, 0.4 m cable, Vmax 0.3 m/s, α = 5) with
# `cranectl submit --wait`, prints the final status, and shuts the services down again.
#
#   deploy/demo-job.sh [BUILD_DIR]        (default: build/)
#
# Environment: CRANE_CONFIG (plant file, default configs/lab-crane.yaml), CRANE_DOMAIN_ID (DDS
# domain, default from the plant file), CRANE_LOG_DIR (service logs, default a temporary folder).
# Exit status: cranectl's (0 only when the job succeeded).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
config="${CRANE_CONFIG:-$root/configs/lab-crane.yaml}"
logs="${CRANE_LOG_DIR:-$(mktemp -d -t crane-demo.XXXXXX)}"
mkdir -p "$logs"

pids=()
stop_services() {
  local pid
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
}
trap stop_services EXIT

for service in simulator controller planner dispatcher; do
  "$build/services/$service/crane-$service" --config "$config" >"$logs/$service.log" 2>&1 &
  pids+=("$!")
done
echo "services started (logs in $logs); submitting the paper's experiment job" >&2

set +e
"$build/services/cranectl/cranectl" submit --config "$config" --job "paper-experiment-$(date -u +%Y%m%dT%H%M%S)-$$" \
  --to 0.6 --cable-travel 0.4 --cable-end 0.4 --vmax 0.3 --alpha 5 --wait --timeout 60
status=$?
set -e
if [ "$status" -ne 0 ]; then
  echo "the job did not succeed (cranectl exit $status); service logs:" >&2
  tail -n 20 "$logs"/*.log >&2
fi
exit "$status"
