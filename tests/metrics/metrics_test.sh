#!/usr/bin/env bash
# Prometheus metrics of the real services, through a real Prometheus server, on loopback: the four
# services with --metrics 127.0.0.1:0 (each takes a free port and logs it), a Prometheus server
# (/usr/bin/prometheus) scraping them every second, the paper's experiment submitted with
# cranectl; then Prometheus's HTTP query API must show the job as succeeded in crane_jobs_total
# and one metric of every other service, and process_resident_memory_bytes of all four.
#
#   tests/metrics/metrics_test.sh BUILD_DIR SOURCE_DIR
#
# Everything listens on 127.0.0.1 only. Environment: CRANE_DOMAIN_ID (set by CTest),
# CRANE_PROMETHEUS (the server binary, default: prometheus on PATH), CRANE_TEST_KEEP=1 keeps the
# work folder (logs, Prometheus config and storage).
set -euo pipefail
build="$(cd "${1:?usage: metrics_test.sh BUILD_DIR SOURCE_DIR}" && pwd)"
src="$(cd "${2:?usage: metrics_test.sh BUILD_DIR SOURCE_DIR}" && pwd)"
CRANE_TEST_NAME=metrics-test
source "$src/tests/deploy/lib.sh"
export CRANE_DOMAIN_ID="${CRANE_DOMAIN_ID:-47}" SKIP_DEFAULT_XML_FILE=1
unset CRANE_SECURITY_DIR FASTRTPS_DEFAULT_PROFILES_FILE
prometheus_bin="${CRANE_PROMETHEUS:-$(command -v prometheus || echo /usr/bin/prometheus)}"
[ -x "$prometheus_bin" ] || fail "prometheus missing (deploy/install-deps.sh installs it)"
for tool in curl jq ss; do
  command -v "$tool" >/dev/null || fail "$tool missing (deploy/install-deps.sh installs it)"
done
cranectl_bin="$build/services/cranectl/cranectl"
services=(simulator controller planner dispatcher)
crane=lab-crane

work="$(mktemp -d -t crane-metrics-test.XXXXXX)"
pids=()
teardown() {
  local status=$? pid
  trap - EXIT
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  if [ "$status" -ne 0 ]; then
    for f in "$work"/*.log; do [ -f "$f" ] && { log "--- $(basename "$f")"; tail -n 15 "$f" >&2; }; done
  fi
  if [ "${CRANE_TEST_KEEP:-0}" = 1 ] || [ "$status" -ne 0 ]; then log "work folder $work"; else rm -rf "$work"; fi
  exit "$status"
}
trap teardown EXIT

# The integration plant on the loopback profile (its job store, by default, next to it in $work).
sed -e "s|^\\( *profile_file:\\).*|\\1 $src/configs/loopback-profile.xml|" \
  "$src/tests/integration/lab-crane-it.yaml" >"$work/plant.yaml"

# ---- the four services, each with its metrics on a free loopback port ----
declare -A port
# metrics_port SERVICE: the port the service logged ("metrics at http://127.0.0.1:PORT/metrics").
metrics_port() {
  grep -oE 'metrics at http://127\.0\.0\.1:[0-9]+/metrics' "$work/$1.log" | head -n1 | grep -oE '[0-9]+/' | tr -d /
}
for s in "${services[@]}"; do
  "$build/services/$s/crane-$s" --config "$work/plant.yaml" --health-file "$work/$s.health" \
    --metrics 127.0.0.1:0 >"$work/$s.log" 2>&1 &
  pids+=("$!")
done
for s in "${services[@]}"; do
  wait_until 30 "crane-$s to be up" test -f "$work/$s.health"
  wait_until 10 "crane-$s to log its metrics port" metrics_port "$s"
  port[$s]=$(metrics_port "$s")
  curl -sf --max-time 5 "http://127.0.0.1:${port[$s]}/metrics" | grep -q '^process_resident_memory_bytes ' ||
    fail "crane-$s: no process_resident_memory_bytes at http://127.0.0.1:${port[$s]}/metrics"
done
log "the four services are up, metrics on 127.0.0.1 ports: $(for s in "${services[@]}"; do printf '%s %s ' "$s" "${port[$s]}"; done)"

# ---- Prometheus, scraping the four every second ----
{
  printf 'global:\n  scrape_interval: 1s\n  scrape_timeout: 1s\nscrape_configs:\n'
  for s in "${services[@]}"; do
    printf '  - job_name: %s\n    static_configs:\n      - targets: ["127.0.0.1:%s"]\n' "$s" "${port[$s]}"
  done
} >"$work/prometheus.yml"
# A free port of the ephemeral range (above the DDS ports of the test domains); taken again by
# another process between the check and the bind, Prometheus exits and the next one is tried.
prometheus_up() { curl -sf --max-time 2 "http://127.0.0.1:$prom_port/-/ready"; }
prom_pid=""
for attempt in 1 2 3 4 5; do
  prom_port=$((33000 + RANDOM % 27000))
  ss -Hltn | awk '{print $4}' | grep -q ":$prom_port\$" && continue
  "$prometheus_bin" --config.file="$work/prometheus.yml" --storage.tsdb.path="$work/tsdb" \
    --web.listen-address="127.0.0.1:$prom_port" >"$work/prometheus.log" 2>&1 &
  prom_pid=$!
  pids+=("$prom_pid")
  start=$(date +%s.%N)
  until prometheus_up >/dev/null 2>&1; do
    kill -0 "$prom_pid" 2>/dev/null || break
    holds "$(elapsed "$start")" 30 'a < b' || fail "timed out after 30s waiting for Prometheus to be ready"
    sleep 0.2
  done
  prometheus_up >/dev/null 2>&1 && break
  grep -q "address already in use" "$work/prometheus.log" || fail "Prometheus did not start"
  log "port $prom_port taken (attempt $attempt), trying another"
  prom_pid=""
done
[ -n "$prom_pid" ] || fail "Prometheus found no free port in 5 attempts"
prom="http://127.0.0.1:$prom_port"
all_up() {
  curl -sf --max-time 5 "$prom/api/v1/targets" |
    jq -e '[.data.activeTargets[] | select(.health == "up") | .labels.job] | sort == ["controller", "dispatcher", "planner", "simulator"]'
}
wait_until 30 "Prometheus to scrape all four services" all_up
log "Prometheus on $prom scrapes all four services"
# Nothing listens beyond loopback (DDS is UDP; the exposers and Prometheus's web server are the
# only TCP listeners).
for pid in "${pids[@]}"; do
  kill -0 "$pid" 2>/dev/null || continue  # a Prometheus that found its port taken
  listening=$(ss -Hltnp | grep "pid=$pid," | awk '{print $4}' || true)
  [ -n "$listening" ] || fail "process $pid has no TCP listener (ss -ltnp)"
  outside=$(grep -v '^127\.0\.0\.1:' <<<"$listening" || true)
  [ -z "$outside" ] || fail "process $pid listens beyond loopback: $outside"
done

# ---- the paper's experiment ----
rc=0
"$cranectl_bin" submit --config "$work/plant.yaml" --job "metrics-$$" --to 0.6 --cable-travel 0.4 --cable-end 0.4 \
  --vmax 0.3 --alpha 5 --wait --timeout 60 >"$work/result.json" 2>"$work/cranectl.log" || rc=$?
[ "$rc" -eq 0 ] || fail "cranectl submit exited $rc: $(cat "$work/result.json" "$work/cranectl.log")"
jq -e '.state == "succeeded"' "$work/result.json" >/dev/null || fail "the job did not succeed: $(cat "$work/result.json")"
log "the paper's experiment succeeded"

# ---- what Prometheus knows ----
# value QUERY: the value of the query's one series (nothing when it has none or several).
value() {
  curl -sfG --max-time 5 --data-urlencode "query=$1" "$prom/api/v1/query" |
    jq -er 'select(.status == "success" and (.data.result | length) == 1) | .data.result[0].value[1]'
}
# shows QUERY AWK-CONDITION: the value `a` of the query's one series satisfies the condition.
shows() {
  local v
  v=$(value "$1") || return 1
  holds "$v" 0 "$2"
}
expect() {
  wait_until 20 "Prometheus to show $1 ($2)" shows "$1" "$2"
  log "$1 = $(value "$1")"
}
expect "crane_jobs_total{job=\"dispatcher\",crane=\"$crane\",state=\"succeeded\"}" 'a == 1'
expect "crane_jobs_total{job=\"dispatcher\",crane=\"$crane\",state=\"queued\"}" 'a == 1'
expect "crane_jobs_total{job=\"dispatcher\",crane=\"$crane\",state=\"failed\"}" 'a == 0'
expect "crane_queue_length{job=\"dispatcher\",crane=\"$crane\"}" 'a == 0'
expect 'crane_jobs_active{job="dispatcher"}' 'a == 0'
expect 'crane_plans_total{job="planner",result="feasible"}' 'a == 1'
expect 'crane_plan_duration_seconds_count{job="planner"}' 'a == 1'
expect "crane_telemetry_samples_total{job=\"simulator\",crane=\"$crane\"}" 'a > 0'
expect "crane_control_tick_lateness_seconds_count{job=\"controller\",crane=\"$crane\"}" 'a > 0'
expect "crane_tracking_error_meters{job=\"controller\",crane=\"$crane\"}" 'a < 0.01 && a > -0.01'
expect "crane_swing_radians{job=\"controller\",crane=\"$crane\"}" 'a < 0.2 && a > -0.2'
rss_of_all() {
  curl -sfG --max-time 5 --data-urlencode 'query=process_resident_memory_bytes > 0' "$prom/api/v1/query" |
    jq -e '[.data.result[].metric.job] | sort == ["controller", "dispatcher", "planner", "simulator"]'
}
wait_until 20 "process_resident_memory_bytes of all four services" rss_of_all
log "process_resident_memory_bytes: $(curl -sfG --data-urlencode 'query=process_resident_memory_bytes' "$prom/api/v1/query" |
  jq -c '[.data.result[] | {(.metric.job): ((.value[1] | tonumber) / 1e6 | floor | tostring + " MB")}] | add')"
log "PASS"
