#!/usr/bin/env bash
# The crane system spread over three hosts, for real: three network namespaces on one bridge
# (a fourth namespace), DDS over UDPv4 unicast between them with configs/plant-network-profile.xml
# (no shared memory, no multicast), each host its own copy of configs/lab-crane.yaml, the bus
# secured with DDS Security (deploy/security/make-plant-certs.sh; each host holds only the
# identities of its own services).
#
#   control host 10.213.0.1   crane-dispatcher, crane-planner
#   crane host   10.213.0.2   crane-controller, crane-simulator
#   MES host     10.213.0.3   cranectl (submit --wait, watch --csv)
#
# 1. The paper's experiment job succeeds across the hosts.
# 2. A second job; mid-move the link between the control and the crane host is cut (iptables
#    on the crane host drops everything to and from the control host). The crane comes to rest
#    under the controller's loss-of-supervision policy (POLICY: finish or stop), the dispatcher
#    reports the lost link within dispatcher.component_timeout_s; the link comes back; the job's
#    final state is what the crane did, as the MES saw it on the crane's own telemetry.
# 3. The next job succeeds.
# 4. Every host sent nothing multicast and nothing outside 10.213.0.0/24 (iptables counters).
#
#   tests/deploy/multihost_test.sh BUILD_DIR [SOURCE_DIR] [POLICY]
#
# Needs root (ip netns, iptables). Environment: CRANE_DOMAIN_ID (default 63), CRANE_TEST_KEEP=1
# keeps the work folder (logs, profiles, telemetry CSV).
set -euo pipefail
CRANE_TEST_NAME=multihost-test CRANE_WAIT_POLL_S=0.05
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
build="$(cd "${1:?usage: multihost_test.sh BUILD_DIR [SOURCE_DIR] [POLICY]}" && pwd)"
src="$(cd "${2:-$(dirname "${BASH_SOURCE[0]}")/../..}" && pwd)"
policy="${3:-finish}"
export CRANE_DOMAIN_ID="${CRANE_DOMAIN_ID:-63}" SKIP_DEFAULT_XML_FILE=1
case "$policy" in finish | stop) ;; *) fail "POLICY must be finish or stop, got '$policy'" ;; esac
for tool in ip iptables jq awk; do command -v "$tool" >/dev/null || fail "$tool missing (deploy/install-deps.sh)"; done
[ "$(id -u)" -eq 0 ] || fail "needs root (network namespaces)"

id=$(($$ % 100000))
declare -A ns=([control]="crane-ctl-$id" [crane]="crane-crn-$id" [mes]="crane-mes-$id")
declare -A ip=([control]=10.213.0.1 [crane]=10.213.0.2 [mes]=10.213.0.3)
switch="crane-sw-$id"
work="$(mktemp -d -t crane-multihost.XXXXXX)"
pids=()
teardown() {
  local status=$? pid n
  trap - EXIT
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  # Anything else still running on the test's hosts (a cranectl of a failed step).
  for n in "${ns[@]}"; do
    for pid in $(ip netns pids "$n" 2>/dev/null); do kill -KILL "$pid" 2>/dev/null || true; done
  done
  if [ "$status" -ne 0 ]; then
    for f in "$work"/*/*.log "$work"/*.log; do
      [ -f "$f" ] || continue
      log "--- ${f#"$work"/}"
      tail -n 25 "$f" >&2
    done
  fi
  for n in "${ns[@]}" "$switch"; do ip netns del "$n" 2>/dev/null || true; done
  if [ "${CRANE_TEST_KEEP:-0}" = 1 ] || [ "$status" -ne 0 ]; then log "work folder $work"; else rm -rf "$work"; fi
  exit "$status"
}
trap teardown EXIT

# ------------------------------------------------------------------------------ the network
ip netns add "$switch"
ip -n "$switch" link add br0 type bridge
ip -n "$switch" link set br0 up
for host in control crane mes; do
  n="${ns[$host]}"
  ip netns add "$n"
  ip -n "$n" link set lo up
  ip -n "$switch" link add "p-$host" type veth peer name eth0 netns "$n"
  ip -n "$switch" link set "p-$host" master br0 up
  ip -n "$n" addr add "${ip[$host]}/24" dev eth0
  ip -n "$n" link set eth0 up
  # Counters (and a guarantee): multicast, and anything leaving for outside the test's subnet.
  ip netns exec "$n" iptables -A OUTPUT -d 224.0.0.0/4 -j DROP
  ip netns exec "$n" iptables -A OUTPUT -o eth0 ! -d 10.213.0.0/24 -j DROP
done
in_ns() {
  local host=$1
  shift
  ip netns exec "${ns[$host]}" "$@"
}
in_ns control ping -c 1 -W 2 "${ip[crane]}" >/dev/null || fail "no link control -> crane"
in_ns mes ping -c 1 -W 2 "${ip[control]}" >/dev/null || fail "no link mes -> control"
log "network: control ${ip[control]}, crane ${ip[crane]}, MES ${ip[mes]} on a bridge (namespaces *-$id)"

# -------------------------------------------------------------------- per-host configuration
# The bus is secured (a plant network profile is refused without dds.security_dir): one plant
# CA, and each host gets the CA, the governance and only the identities of its own services.
bash "$src/deploy/security/make-plant-certs.sh" "$work/issued" >/dev/null
declare -A roles=([control]="dispatcher planner" [crane]="controller simulator" [mes]="mes")
for host in control crane mes; do
  mkdir -p "$work/$host/security"
  cp "$work/issued/ca.cert.pem" "$work/issued/governance.p7s" "$work/$host/security/"
  for role in ${roles[$host]}; do cp "$work/issued/$role".{cert,key,permissions.p7s}* "$work/$host/security/"; done
  sed -e "/this host/ s|192\.0\.2\.[0-9]*|${ip[$host]}|" \
    -e "/control host/ s|192\.0\.2\.[0-9]*|${ip[control]}|" \
    -e "/crane host/ s|192\.0\.2\.[0-9]*|${ip[crane]}|" \
    -e "/MES host/ s|192\.0\.2\.[0-9]*|${ip[mes]}|" \
    "$src/configs/plant-network-profile.xml" >"$work/$host/network-profile.xml"
  ! grep -q '<address>192\.0\.2\.' "$work/$host/network-profile.xml" || fail "an address of the template is left in $host's profile"
  sed -e 's|^\( *profile_file:\).*|\1 network-profile.xml|' \
    -e 's|^\( *profile_file:\).*|&\n  security_dir: security|' \
    -e 's|^\( *on_supervision_loss:\).*|\1 '"$policy"'|' \
    "$src/configs/lab-crane.yaml" >"$work/$host/plant.yaml"
  grep -q 'profile_file: network-profile.xml' "$work/$host/plant.yaml" || fail "could not set dds.profile_file"
  grep -q 'security_dir: security' "$work/$host/plant.yaml" || fail "could not set dds.security_dir"
  grep -q "on_supervision_loss: $policy" "$work/$host/plant.yaml" || fail "could not set controller.on_supervision_loss"
done
plant_value() { sed -n "s/^ *$1: *\([0-9.]*\).*/\1/p" "$work/control/plant.yaml" | head -n1; }
component_timeout=$(plant_value component_timeout_s)
component_timeout=${component_timeout:-1.0}  # dispatcher.component_timeout_s, default 1 s

start() {  # `ip netns exec` execs the service: $! is the service's pid
  local host=$1 service=$2
  ip netns exec "${ns[$host]}" "$build/services/$service/crane-$service" --config "$work/$host/plant.yaml" \
    --health-file "$work/$host/$service.health" >"$work/$host/$service.log" 2>&1 &
  pids+=("$!")
}
start crane simulator
start crane controller
start control planner
start control dispatcher
for hs in crane/simulator crane/controller control/planner control/dispatcher; do
  host=${hs%/*} service=${hs#*/}
  wait_until 20 "crane-$service on the $host host" test -f "$work/$hs.health"
  grep -qE "profile $work/$host/network-profile.xml, UDPv4\[${ip[$host]//./\\.}\], secured as $service " "$work/$hs.log" ||
    fail "crane-$service not on UDPv4[${ip[$host]}] only, secured as $service: $(head -n1 "$work/$hs.log")"
done
log "services up, each on UDPv4 bound to its host's address only (no SHM), secured with its own identity"

cranectl() { in_ns mes "$build/services/cranectl/cranectl" "$@"; }
# The MES watches the crane's own telemetry (crane host -> MES host: not the cut link).
ip netns exec "${ns[mes]}" "$build/services/cranectl/cranectl" watch --config "$work/mes/plant.yaml" \
  --csv "$work/telemetry.csv" >"$work/mes/watch.out" 2>"$work/mes/watch.log" &
pids+=("$!")
wait_until 20 "telemetry at the MES host" test -s "$work/telemetry.csv"
# The newest telemetry sample as the MES saw it: "time x speed swing".
latest() { tail -n 2 "$work/telemetry.csv" | head -n 1 | awk -F, '{print $4, $5, $6, $9}'; }
[ "$(head -n 1 "$work/telemetry.csv" | cut -d, -f4-6,9)" = "time_s,trolley_position_m,trolley_speed_mps,swing_rad" ] ||
  fail "unexpected telemetry CSV columns: $(head -n 1 "$work/telemetry.csv")"

check_outcome() {  # FILE: the job succeeded within the loopback test's bounds
  jq -e '.state == "succeeded"
    and .outcome.final_position_error_mm < 2
    and .outcome.residual_swing_deg < 0.5
    and .outcome.max_swing_rad <= 1.1 * .plan.peak_swing_rad' "$1" >/dev/null ||
    fail "outcome of $(basename "$1") out of bounds: $(cat "$1")"
}
submit() {  # JOB TARGET [VMAX]: submit and wait; the final status JSON goes to $work/JOB.json
  cranectl submit --config "$work/mes/plant.yaml" --job "$1" --to "$2" --cable-travel 0.4 --cable-end 0.4 \
    --vmax "${3:-0.3}" --alpha 5 --wait --timeout 90 >"$work/$1.json" 2>"$work/mes/$1.log"
}

# ------------------------------------------------------------------ 1. the paper's experiment
submit mh-experiment 0.6 || fail "the experiment job did not succeed: $(cat "$work/mh-experiment.json")"
check_outcome "$work/mh-experiment.json"
log "1. experiment across hosts: $(jq -c '{error_mm: .outcome.final_position_error_mm, residual_deg: .outcome.residual_swing_deg, max_rad: .outcome.max_swing_rad, planned_rad: .plan.peak_swing_rad}' "$work/mh-experiment.json")"

# --------------------------------------------------------------- 2. link cut in the middle
# At 0.1 m/s: a cruise of about 5 s, longer than the controller's supervision timeout, so that
# the policy acts while the trolley cruises.
submit mh-cut 0.0 0.1 &
cut_job=$!
moving_back() { latest | awk '{exit !($2 < 0.5)}'; }  # cruising from 0.6 towards 0.0
wait_until 30 "the second move to be under way" moving_back
cut() { in_ns crane iptables "$1" INPUT -s "${ip[control]}" -j DROP && in_ns crane iptables "$1" OUTPUT -d "${ip[control]}" -j DROP; }
cut -I
t_cut=$(date +%s.%N)
log "2. link control <-> crane cut at x = $(latest | awk '{print $2}') m"

reported() { grep -q "job 'mh-cut': link_lost" "$work/control/dispatcher.log"; }
wait_until 5 "the dispatcher to report the lost link" reported
# Measured from the stamp of the dispatcher's own log line, not from when this script saw it (a
# loaded machine delays the script's polling). The dispatcher declares the link lost after half
# of component_timeout of silence, on its next 20 ms tick: within component_timeout.
stamp=$(grep -m1 "job 'mh-cut': link_lost" "$work/control/dispatcher.log" | awk '{ print $1 }')  # (cut is this script's link cutter)
detect=$(awk -v r="$(date -d "$stamp" +%s.%N)" -v c="$t_cut" 'BEGIN { printf "%.3f", r - c }')
bound=$component_timeout
log "   dispatcher reported link_lost ${detect} s after the cut (bound ${bound} s)"
holds "$detect" "$bound" 'a <= b' || fail "lost link reported after $detect s > $bound s"
grep -q "supervision lost" "$work/crane/controller.log" ||
  wait_until 5 "the controller to notice the loss of supervision" grep -q "supervision lost" "$work/crane/controller.log"
log "   controller: $(grep -m1 "supervision lost" "$work/crane/controller.log" | sed 's/^.* crane-controller: //')"

# The crane comes to rest by itself (MES view): still for half a second, swing under 0.5 deg.
at_rest() {
  tail -n 250 "$work/telemetry.csv" | awk -F, 'NR > 1 { n++; if ($6 > 1e-3 || $6 < -1e-3 || $9 > 0.0087 || $9 < -0.0087) moving = 1 }
    END { exit !(n >= 100 && !moving) }'
}
wait_until 20 "the crane to come to rest without supervision" at_rest
moved() { grep -qE "job 'mh-cut': move (completed|stopped)" "$work/crane/controller.log"; }
wait_until 10 "the controller to end the move" moved
read -r _ x_rest _ _ < <(latest)
log "   crane at rest at x = $x_rest m, $(grep -m1 -oE "job 'mh-cut': move .*" "$work/crane/controller.log"); link still cut"
cut -D
log "   link restored after $(elapsed "$t_cut") s"

wait "$cut_job" || true
jq -e . "$work/mh-cut.json" >/dev/null || fail "no final status for mh-cut: $(cat "$work/mes/mh-cut.log")"
log "   final: $(jq -c '{state, reason_code, reason_text, final_m: .outcome.final_position_m}' "$work/mh-cut.json")"
final_m=$(jq -r '.outcome.final_position_m' "$work/mh-cut.json")
holds "$final_m" "$x_rest" '(a - b) ^ 2 < 0.001 ^ 2' ||
  fail "the job's final position $final_m m is not where the crane came to rest ($x_rest m)"
grep -q "link_lost" "$work/mes/mh-cut.log" || fail "the MES was not told about the lost link: $(cat "$work/mes/mh-cut.log")"
if [ "$policy" = finish ]; then
  check_outcome "$work/mh-cut.json"
  jq -e '.reason_text | test("contact .* was lost")' "$work/mh-cut.json" >/dev/null ||
    fail "the final status does not say that contact was lost: $(jq -r .reason_text "$work/mh-cut.json")"
else
  jq -e '.state == "failed" and .reason_code == "supervision_lost"' "$work/mh-cut.json" >/dev/null ||
    fail "policy stop: expected failed supervision_lost, got $(jq -c '{state, reason_code}' "$work/mh-cut.json")"
  holds "$x_rest" 0.01 'a > b' || fail "policy stop: the crane went all the way to the target"
fi

# --------------------------------------------------------------------------- 3. the next job
submit mh-after 0.6 || fail "the job after the link cut did not succeed: $(cat "$work/mh-after.json")"
check_outcome "$work/mh-after.json"
log "3. next job: $(jq -c '{state, error_mm: .outcome.final_position_error_mm}' "$work/mh-after.json")"

# ------------------------------------------------------------------------ 4. nothing outside
for host in control crane mes; do
  counts=$(in_ns "$host" iptables -L OUTPUT -v -n -x | awk '$3 == "DROP" && ($9 ~ /^224/ || $9 ~ /^!10\.213/) {print $1}' | paste -sd' ')
  [ "$counts" = "0 0" ] || fail "$host host: packets to multicast / outside the test subnet: $counts"
done
log "4. no multicast and nothing outside 10.213.0.0/24 sent by any host"
log "PASS (policy $policy)"
