#!/usr/bin/env bash
# DDS Security against the real services, on loopback: the four services secured with a plant's
# certificates (deploy/security/make-plant-certs.sh), and what strangers and wrong files get.
#
#   tests/security/security_test.sh BUILD_DIR SOURCE_DIR CASE
#
# CASE:
#   paper_job          the paper's experiment runs on the secured bus
#   strangers          a participant without security, and one whose certificate comes from
#                      another plant's CA, see nothing and their jobs never appear; the plant's own
#                      MES sees the telemetry they do not
#   operator_reset     the mes identity stops a crane but cannot release it (cranectl reset
#                      --identity mes is refused at start-up, a peer as mes is refused its reset
#                      writer, the crane stays latched); the operator's reset releases it, and
#                      both services log who asked
#   mes_limits         the mes identity is refused when it tries to publish actuator commands,
#                      telemetry or a plan to execute, also with permissions it signed itself; no
#                      crane moves
#   bad_files          a missing key, an expired certificate, a certificate of another CA, a
#                      tampered governance, permissions signed by another CA and an identity
#                      that does not exist each stop a service at start-up, naming the file
#   network_profile    the shipped plant network profile without dds.security_dir is refused at
#                      start-up; dds.security: off opens the bus explicitly
#   capture            a loopback capture (tcpdump) of a secured run does not contain the job id in
#                      clear; the same capture of an unsecured run does (root and tcpdump needed)
#
# Environment: CRANE_DOMAIN_ID (set by CTest, one domain per case), CRANE_TEST_KEEP=1 keeps the
# work folder (certificates, logs).
set -euo pipefail
build="$(cd "${1:?usage: security_test.sh BUILD_DIR SOURCE_DIR CASE}" && pwd)"
src="$(cd "${2:?usage: security_test.sh BUILD_DIR SOURCE_DIR CASE}" && pwd)"
case_name="${3:?usage: security_test.sh BUILD_DIR SOURCE_DIR CASE}"
CRANE_TEST_NAME="security-test.$case_name"
source "$src/tests/deploy/lib.sh"
export CRANE_DOMAIN_ID="${CRANE_DOMAIN_ID:-40}" SKIP_DEFAULT_XML_FILE=1
unset CRANE_SECURITY_DIR FASTRTPS_DEFAULT_PROFILES_FILE
command -v jq >/dev/null || fail "jq missing (deploy/install-deps.sh installs it)"
command -v openssl >/dev/null || fail "openssl missing (deploy/install-deps.sh installs it)"
cranectl_bin="$build/services/cranectl/cranectl"
peer_bin="$build/tests/integration/crane_hostile_peer"

work="$(mktemp -d -t crane-security-test.XXXXXX)"
pids=()
stop_all() {
  local pid
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  pids=()
}
teardown() {
  local status=$?
  trap - EXIT
  stop_all
  if [ "$status" -ne 0 ]; then
    for f in "$work"/*.log; do [ -f "$f" ] && { log "--- $(basename "$f")"; tail -n 15 "$f" >&2; }; done
  fi
  if [ "${CRANE_TEST_KEEP:-0}" = 1 ] || [ "$status" -ne 0 ]; then log "work folder $work"; else rm -rf "$work"; fi
  exit "$status"
}
trap teardown EXIT

# certs DIR: a plant's security directory (its own CA).
certs() { bash "$src/deploy/security/make-plant-certs.sh" "$1" >/dev/null; }
# plant FILE [DDS-LINE ...]: the integration plant file on the loopback profile, with these
# extra lines in its dds: section.
plant() {
  local file=$1 extra="" line
  shift
  for line in "$@"; do extra+="\\n  $line"; done
  sed -e "s|^\\( *profile_file:\\).*|\\1 $src/configs/loopback-profile.xml$extra|" \
    "$src/tests/integration/lab-crane-it.yaml" >"$file"
  grep -q "profile_file: $src/configs/loopback-profile.xml" "$file" || fail "could not write $file"
}
# The four services on PLANT, up (health files) and each secured as its own role.
start_stack() {
  local plant_file=$1 s
  for s in simulator controller planner dispatcher; do
    "$build/services/$s/crane-$s" --config "$plant_file" --health-file "$work/$s.health" >"$work/$s.log" 2>&1 &
    pids+=("$!")
  done
  for s in simulator controller planner dispatcher; do
    wait_until 30 "crane-$s to be up" test -f "$work/$s.health"
    if grep -q "security_dir:" "$plant_file"; then
      grep -q "secured as $s (" "$work/$s.log" || fail "crane-$s is not secured as $s: $(head -n1 "$work/$s.log")"
    fi
  done
  log "the four services are up on $(basename "$plant_file")"
}
# paper_job PLANT JOB OUT: the paper's experiment through cranectl submit --wait; its exit code.
paper_job() {
  local rc=0
  "$cranectl_bin" submit --config "$1" --job "$2" --to 0.6 --cable-travel 0.4 --cable-end 0.4 --vmax 0.3 \
    --alpha 5 --wait --timeout 60 >"$3" 2>"$3.log" || rc=$?
  return "$rc"
}
check_outcome() {
  jq -e '.state == "succeeded"
    and .outcome.final_position_error_mm < 2
    and .outcome.residual_swing_deg < 0.5
    and .outcome.max_swing_rad <= 1.1 * .plan.peak_swing_rad' "$1" >/dev/null ||
    fail "outcome out of tolerance: $(cat "$1")"
}
# expect_start_failure PLANT WHAT TEXT...: crane-planner on PLANT exits non-zero within 20 s
# and its error names each TEXT.
expect_start_failure() {
  local plant_file=$1 what=$2 rc=0 text
  shift 2
  timeout 20 "$build/services/planner/crane-planner" --config "$plant_file" >"$work/start.out" 2>&1 || rc=$?
  [ "$rc" -ne 0 ] || fail "$what: crane-planner started"
  [ "$rc" -ne 124 ] || fail "$what: crane-planner neither started nor stopped within 20 s"
  for text in "$@"; do
    grep -qF -- "$text" "$work/start.out" || fail "$what: the error does not say '$text': $(cat "$work/start.out")"
  done
  log "$what: refused at start-up (exit $rc): $(grep -m1 crane-planner "$work/start.out")"
}
# telemetry_rows PLANT SECONDS: telemetry samples cranectl watch sees in that time.
telemetry_rows() {
  rm -f "$work/watch.csv"
  "$cranectl_bin" watch --config "$1" --duration "$2" --csv "$work/watch.csv" >/dev/null 2>"$work/watch.log" || true
  if [ -f "$work/watch.csv" ]; then echo $(($(wc -l <"$work/watch.csv") - 1)); else echo 0; fi
}

certs "$work/plant-ca"
plant "$work/secured.yaml" "security_dir: $work/plant-ca"

case "$case_name" in
paper_job)
  start_stack "$work/secured.yaml"
  paper_job "$work/secured.yaml" "secured-$$" "$work/result.json" || fail "cranectl submit exited $?: $(cat "$work/result.json.log")"
  check_outcome "$work/result.json"
  log "the paper's experiment succeeded on the secured bus: $(jq -c '{state, outcome: {residual_swing_deg: .outcome.residual_swing_deg}}' "$work/result.json")"
  ;;

strangers)
  start_stack "$work/secured.yaml"
  certs "$work/other-ca"
  plant "$work/open.yaml"
  plant "$work/other.yaml" "security_dir: $work/other-ca"
  seen=$(telemetry_rows "$work/secured.yaml" 3)
  log "the plant's MES saw $seen telemetry samples in 3 s"
  [ "$seen" -gt 200 ] || fail "the plant's own MES saw only $seen telemetry samples in 3 s"
  for who in open other; do
    rows=$(telemetry_rows "$work/$who.yaml" 3)
    [ "$rows" -eq 0 ] || fail "the $who participant saw $rows telemetry samples"
    rc=0
    "$cranectl_bin" submit --config "$work/$who.yaml" --job "$who-$$" --to 0.3 >"$work/$who.out" 2>&1 || rc=$?
    [ "$rc" -eq 5 ] || fail "the $who participant's submit exited $rc, not 5 (no dispatcher): $(cat "$work/$who.out")"
    grep -q "no dispatcher answered" "$work/$who.out" || fail "unexpected answer to the $who participant: $(cat "$work/$who.out")"
    log "$who participant: no telemetry (the plant's MES saw $seen samples), no dispatcher, job not taken"
  done
  # A stranger of the other CA, as the other plant's dispatcher, offers a plan to execute.
  rc=0
  "$peer_bin" --case execute_beyond_rail --security-dir "$work/other-ca" --identity dispatcher \
    --match-timeout-s 5 >"$work/peer.log" 2>&1 || rc=$?
  [ "$rc" -eq 2 ] || fail "the other CA's dispatcher exited $rc, not 2 (no reader matched): $(cat "$work/peer.log")"
  for who in open other; do
    rc=0
    "$cranectl_bin" status --config "$work/secured.yaml" "$who-$$" >"$work/status.out" 2>&1 || rc=$?
    [ "$rc" -eq 1 ] || fail "job $who-$$ is known to the dispatcher (status exited $rc): $(cat "$work/status.out")"
  done
  paper_job "$work/secured.yaml" "after-strangers-$$" "$work/result.json" || fail "the plant's job failed after the strangers"
  check_outcome "$work/result.json"
  log "neither stranger's job appears; the plant's own job still runs"
  ;;

mes_limits)
  start_stack "$work/secured.yaml"
  for c in actuator_huge_force telemetry_nan execute_beyond_rail; do
    rc=0
    "$peer_bin" --case "$c" --security-dir "$work/plant-ca" --identity mes --match-timeout-s 5 >"$work/peer.log" 2>&1 || rc=$?
    [ "$rc" -eq 6 ] || fail "mes publishing $c exited $rc, not 6 (refused): $(cat "$work/peer.log")"
    grep -q "refused by access control" "$work/peer.log" || fail "no refusal reported for $c: $(cat "$work/peer.log")"
    log "mes may not publish for $c: $(grep -m1 'cannot create a writer' "$work/peer.log")"
  done
  # The same mes with permissions that grant everything, signed with a key of its own.
  cp -r "$work/plant-ca" "$work/forged"
  openssl ecparam -name prime256v1 -genkey -noout -out "$work/forged/forger.key.pem"
  openssl req -new -x509 -days 30 -key "$work/forged/forger.key.pem" -subj "/CN=forger" -out "$work/forged/forger.cert.pem"
  sed 's|<default>DENY</default>|<default>ALLOW</default>|' "$work/plant-ca/mes.permissions.xml" >"$work/forged/mes.permissions.xml"
  openssl smime -sign -text -in "$work/forged/mes.permissions.xml" -out "$work/forged/mes.permissions.p7s" \
    -signer "$work/forged/forger.cert.pem" -inkey "$work/forged/forger.key.pem"
  rc=0
  "$peer_bin" --case actuator_huge_force --security-dir "$work/forged" --identity mes --match-timeout-s 5 >"$work/peer.log" 2>&1 || rc=$?
  [ "$rc" -eq 6 ] || fail "mes with forged permissions exited $rc, not 6: $(cat "$work/peer.log")"
  grep -q "mes.permissions.p7s: signature does not verify" "$work/peer.log" || fail "forged permissions not named: $(cat "$work/peer.log")"
  log "forged permissions refused: $(grep -m1 'signature' "$work/peer.log")"
  # No crane moved: the trolley is where it started and the swing is nil.
  rows=$(telemetry_rows "$work/secured.yaml" 3)
  [ "$rows" -gt 200 ] || fail "only $rows telemetry samples in 3 s to judge the crane by"
  awk -F, 'NR > 1 { x = $5 < 0 ? -$5 : $5; v = $6 < 0 ? -$6 : $6; s = $9 < 0 ? -$9 : $9;
                    if (x > 1e-4 || v > 1e-4 || s > 1e-4) { print "moved: " $0; exit 1 } }' "$work/watch.csv" ||
    fail "the crane moved: $(awk -F, 'NR > 1' "$work/watch.csv" | tail -n 1)"
  log "the crane is at rest at 0 m ($rows samples)"
  ;;

bad_files)
  certs "$work/other-ca"
  variant() {  # NAME: a copy of the plant's directory, and a plant file pointing at it
    rm -rf "$work/$1"
    cp -r "$work/plant-ca" "$work/$1"
    plant "$work/$1.yaml" "security_dir: $work/$1"
  }
  variant missing_key
  rm "$work/missing_key/planner.key.pem"
  expect_start_failure "$work/missing_key.yaml" "missing key" "$work/missing_key/planner.key.pem" "no such file"

  variant expired
  # An identity of the plant's own CA that expired in 2020.
  printf '[ca]\ndefault_ca=plant\n[plant]\ndatabase=%s\nnew_certs_dir=%s\nserial=%s\npolicy=any\ndefault_md=sha256\nunique_subject=no\n[any]\ncommonName=supplied\norganizationName=optional\norganizationalUnitName=optional\n' \
    "$work/expired/index.txt" "$work/expired" "$work/expired/serial" >"$work/expired/ca.cnf"
  : >"$work/expired/index.txt"
  echo 01 >"$work/expired/serial"
  openssl req -new -key "$work/expired/planner.key.pem" -subj "/O=Crane Plant/OU=crane-automation/CN=planner" \
    -out "$work/expired/planner.csr.pem"
  openssl ca -batch -config "$work/expired/ca.cnf" -cert "$work/expired/ca.cert.pem" -keyfile "$work/expired/ca.key.pem" \
    -in "$work/expired/planner.csr.pem" -out "$work/expired/planner.cert.pem" -notext \
    -startdate 20200101000000Z -enddate 20200102000000Z 2>/dev/null
  expect_start_failure "$work/expired.yaml" "expired certificate" "$work/expired/planner.cert.pem" "expired"

  variant foreign_cert
  cp "$work/other-ca/planner.cert.pem" "$work/other-ca/planner.key.pem" "$work/foreign_cert/"
  expect_start_failure "$work/foreign_cert.yaml" "certificate of another CA" "$work/foreign_cert/planner.cert.pem" "not issued by"

  variant tampered
  sed -i '0,/<enable_join_access_control>true/s//<enable_join_access_control>false/' "$work/tampered/governance.p7s"
  ! cmp -s "$work/tampered/governance.p7s" "$work/plant-ca/governance.p7s" || fail "could not tamper with the governance"
  expect_start_failure "$work/tampered.yaml" "tampered governance" "$work/tampered/governance.p7s" "signature does not verify"

  variant foreign_permissions
  cp "$work/other-ca/planner.permissions.p7s" "$work/foreign_permissions/"
  expect_start_failure "$work/foreign_permissions.yaml" "permissions of another CA" \
    "$work/foreign_permissions/planner.permissions.p7s" "signature does not verify"

  plant "$work/no_dir.yaml" "security_dir: $work/nowhere"
  expect_start_failure "$work/no_dir.yaml" "missing directory" "dds.security_dir" "$work/nowhere"

  # The untouched directory starts the service (the refusals above are the files' doing).
  "$build/services/planner/crane-planner" --config "$work/secured.yaml" --health-file "$work/planner.health" \
    >"$work/planner.log" 2>&1 &
  pids+=("$!")
  wait_until 20 "crane-planner on the plant's own files" test -f "$work/planner.health"
  grep -q "secured as planner" "$work/planner.log" || fail "crane-planner not secured: $(head -n1 "$work/planner.log")"
  log "the plant's own files start crane-planner secured"
  ;;

network_profile)
  sed -e "s|^\\( *profile_file:\\).*|\\1 $src/configs/plant-network-profile.xml|" \
    "$src/tests/integration/lab-crane-it.yaml" >"$work/network.yaml"
  expect_start_failure "$work/network.yaml" "plant network profile without security" \
    "the DDS profile reaches beyond loopback" "dds.security_dir" "dds.security: off"
  # dds.security: off takes the open bus explicitly: the same file with it, on the loopback
  # profile (the shipped network profile's addresses do not exist here), starts unsecured even
  # though a security directory is named.
  plant "$work/off.yaml" "security: off" "security_dir: $work/plant-ca"
  "$build/services/planner/crane-planner" --config "$work/off.yaml" --health-file "$work/planner.health" \
    >"$work/planner.log" 2>&1 &
  pids+=("$!")
  wait_until 20 "crane-planner with dds.security: off" test -f "$work/planner.health"
  grep -q "unsecured (dds.security: off)" "$work/planner.log" || fail "not reported unsecured: $(head -n1 "$work/planner.log")"
  log "dds.security: off runs unsecured and says so: $(head -n1 "$work/planner.log")"
  ;;

capture)
  [ "$(id -u)" -eq 0 ] || fail "the capture needs root"
  command -v tcpdump >/dev/null || fail "tcpdump missing (deploy/install-deps.sh installs it)"
  base=$((7400 + 250 * CRANE_DOMAIN_ID))
  # capture_run NAME PLANT: a tcpdump of the domain's ports on lo while the paper's job runs.
  capture_run() {
    local name=$1 plant_file=$2 job="capture-$1-$$-a5f3c9"
    tcpdump -i lo -U -n -w "$work/$name.pcap" "udp portrange $base-$((base + 249))" 2>"$work/tcpdump-$name.log" &
    local dump=$!
    wait_until 10 "tcpdump to listen" grep -q "listening on lo" "$work/tcpdump-$name.log"
    start_stack "$plant_file"
    paper_job "$plant_file" "$job" "$work/$name.json" || fail "$name run: cranectl submit failed: $(cat "$work/$name.json.log")"
    check_outcome "$work/$name.json"
    stop_all
    kill -INT "$dump"
    wait "$dump" || true
    packets=$(tcpdump -r "$work/$name.pcap" -n 2>/dev/null | wc -l)
    [ "$packets" -gt 1000 ] || fail "$name run: only $packets packets captured"
    clear=$(grep -c -a -F "$job" "$work/$name.pcap" || true)
    log "$name run: $packets packets, job id '$job' in clear in $clear of them"
  }
  capture_run secured "$work/secured.yaml"
  [ "$clear" -eq 0 ] || fail "the secured run sent the job id in clear"
  plant "$work/open.yaml"
  capture_run open "$work/open.yaml"
  [ "$clear" -gt 0 ] || fail "the unsecured run's capture does not show the job id: the capture proves nothing"
  ;;

operator_reset)
  start_stack "$work/secured.yaml"
  plant_file="$work/secured.yaml"
  # The MES stops the crane: allowed, and confirmed by the controller and the dispatcher.
  "$cranectl_bin" cancel --emergency --config "$plant_file" >"$work/estop.json" 2>"$work/estop.log" ||
    fail "the mes identity's emergency stop exited $?: $(cat "$work/estop.log")"
  jq -e '.emergency_stop == "confirmed"' "$work/estop.json" >/dev/null || fail "emergency stop not confirmed: $(cat "$work/estop.json")"
  log "mes: emergency stop confirmed ($(jq -c '{controller_confirmed_after_s, dispatcher_latched_after_s}' "$work/estop.json"))"
  # The MES may not release it: its reset writer cannot be created; cranectl says why.
  rc=0
  "$cranectl_bin" reset --identity mes --config "$plant_file" --person test-mes >"$work/mes-reset.out" 2>&1 || rc=$?
  [ "$rc" -eq 3 ] || fail "cranectl reset --identity mes exited $rc, not 3: $(cat "$work/mes-reset.out")"
  grep -q "resets belong to operators" "$work/mes-reset.out" || fail "the refusal does not say why: $(cat "$work/mes-reset.out")"
  log "mes: $(grep -m1 'reset_command' "$work/mes-reset.out")"
  # Nor can a program holding the mes identity that writes a reset anyway.
  rc=0
  "$peer_bin" --case reset_command --crane lab-crane --security-dir "$work/plant-ca" --identity mes --match-timeout-s 5 \
    >"$work/peer.log" 2>&1 || rc=$?
  [ "$rc" -eq 6 ] || fail "a peer as mes publishing a reset exited $rc, not 6 (refused): $(cat "$work/peer.log")"
  # Still latched: neither service heard a reset, and a new job is rejected "emergency_stopped".
  for s in controller dispatcher; do
    ! grep -q "safety: reset" "$work/$s.log" || fail "crane-$s heard a reset from the mes identity: $(grep 'safety: reset' "$work/$s.log")"
  done
  rc=0
  "$cranectl_bin" submit --config "$plant_file" --job "while-latched-$$" --to 0.3 >"$work/latched.json" 2>"$work/latched.log" || rc=$?
  [ "$rc" -eq 2 ] && jq -e '.reason_code == "emergency_stopped"' "$work/latched.json" >/dev/null ||
    fail "a job on the latched crane was not rejected emergency_stopped (exit $rc): $(cat "$work/latched.json")"
  log "the crane stays latched after the mes identity's attempts"
  # An operator (cranectl reset's default identity) releases it, and both services log who.
  "$cranectl_bin" reset --config "$plant_file" --person test-operator >"$work/reset.json" 2>"$work/reset.log" ||
    fail "the operator's reset exited $?: $(cat "$work/reset.log") $(cat "$work/reset.json")"
  jq -e '.reset == "done" and .identity == "operator"' "$work/reset.json" >/dev/null || fail "reset not done: $(cat "$work/reset.json")"
  for s in controller dispatcher; do
    grep -q "safety: reset.*person 'test-operator' as identity 'operator'" "$work/$s.log" ||
      fail "crane-$s did not log the operator's reset as a safety event"
  done
  paper_job "$plant_file" "after-reset-$$" "$work/result.json" || fail "the job after the operator's reset failed: $(cat "$work/result.json.log")"
  check_outcome "$work/result.json"
  log "operator: reset done, logged as a safety event by both services; the next job succeeded"
  ;;

*) fail "unknown case '$case_name'" ;;
esac
log "passed"
