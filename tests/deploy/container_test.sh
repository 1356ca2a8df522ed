#!/usr/bin/env bash
# Container deployment test: builds the images with Podman from deploy/Dockerfile and
# deploy/Dockerfile.prometheus, runs deploy/docker-compose.yml through docker-compose against
# `podman system service`, waits until the four services are healthy, submits the paper's
# experiment from the host with the built cranectl and checks the outcome and the restart policy.
# Then, as the README's "Compose stack" section says, the secured stack with the metrics profile:
# certificates from deploy/security/make-plant-certs.sh --owner, deploy/docker-compose.secured.yml
# and --profile metrics; the paper's experiment from a cranectl with the mes identity, an
# unsecured cranectl that finds no dispatcher, and the job's counter read from Prometheus's query
# API. Everything is torn down at the end (also on failure).
#
#   tests/deploy/container_test.sh CRANECTL [SOURCE_DIR]
#
# Needs root, podman, runc, docker-compose (1.29), debootstrap, jq, curl and ss
# (deploy/install-deps.sh installs them). No registry is used: the base image is built locally
# with debootstrap from the Debian mirror of this machine's apt sources (/etc/apt/sources.list*;
# skipped when localhost/bookworm-base exists); the image builds apt-get from the same mirror.
# DDS traffic, the metrics endpoints and Prometheus stay on 127.0.0.1 (host network and IPC, the
# shipped loopback profile); the ports 9641-9644 and 9090 must be free.
#
# Environment: CRANE_DOMAIN_ID (DDS domain of the stack and cranectl; default 61),
# CRANE_TEST_IMAGE (default localhost/crane-automation:ctest), CRANE_TEST_PROMETHEUS_IMAGE
# (default localhost/crane-prometheus:ctest), CRANE_BASE_IMAGE (default localhost/bookworm-base),
# CRANE_TEST_IMAGE_CCACHE (the image build's compiler cache; default /var/cache/crane-image-ccache),
# CRANE_DEBIAN_MIRROR (default: the bookworm mirror of the apt sources), CRANE_TEST_KEEP=1 keeps
# the work folder (logs).
set -euo pipefail
CRANE_TEST_NAME=container-test CRANE_WAIT_POLL_S=0.5
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

cranectl="$(realpath "${1:?usage: container_test.sh CRANECTL [SOURCE_DIR]}")"
src="$(cd "${2:-$(dirname "${BASH_SOURCE[0]}")/../..}" && pwd)"
domain="${CRANE_DOMAIN_ID:-61}"
image="${CRANE_TEST_IMAGE:-localhost/crane-automation:ctest}"
prometheus_image="${CRANE_TEST_PROMETHEUS_IMAGE:-localhost/crane-prometheus:ctest}"
base_image="${CRANE_BASE_IMAGE:-localhost/bookworm-base}"
image_ccache="${CRANE_TEST_IMAGE_CCACHE:-/var/cache/crane-image-ccache}"

# ---- prerequisites: fail clearly ----
missing=()
for tool in podman runc docker-compose debootstrap jq setpriv curl ss; do
  command -v "$tool" >/dev/null 2>&1 || missing+=("$tool")
done
[ ${#missing[@]} -eq 0 ] || fail "missing tools: ${missing[*]} (run deploy/install-deps.sh)"
[ "$(id -u)" -eq 0 ] || fail "needs root (rootful podman, debootstrap)"
[ -x "$cranectl" ] || fail "cranectl not executable: $cranectl"

work="$(mktemp -d -t crane-container-test.XXXXXX)"
chmod 0711 "$work"  # the certificates in $work/security are read by the containers' uid
sock="$work/podman.sock"
project="cranetest$$"
service_pid=""
certs="$work/security"
prometheus_address=127.0.0.1:9090  # docker-compose.yml's default CRANE_PROMETHEUS_ADDRESS
# The compose files and profiles of the stack in use: the plain stack first, then the secured
# one with metrics (teardown takes down whichever is up).
stack=(-f "$src/deploy/docker-compose.yml")
compose() {
  DOCKER_HOST="unix://$sock" CRANE_IMAGE="$image" CRANE_PROMETHEUS_IMAGE="$prometheus_image" \
    CRANE_DOMAIN_ID="$domain" CRANE_SECURITY_HOST_DIR="$certs" \
    COMPOSE_HTTP_TIMEOUT=120 docker-compose -p "$project" "${stack[@]}" "$@"
}

# Podman settings for this machine kind: runc (crun fails on hybrid cgroups), no default
# ulimits (refused here). Image storage is the system's, so images persist between runs.
cat >"$work/containers.conf" <<'CONF'
[containers]
default_ulimits = []
[engine]
runtime = "runc"
CONF
export CONTAINERS_CONF="$work/containers.conf"

teardown() {
  local status=$?
  trap - EXIT INT TERM
  set +e
  if [ -n "$service_pid" ]; then
    if [ "$status" -ne 0 ]; then
      for c in $(compose ps -q 2>/dev/null); do
        log "--- $(podman inspect --format '{{.Name}}' "$c" 2>/dev/null)"
        podman logs --tail 20 "$c" >&2 2>&1
      done
    fi
    log "tearing down: compose down -v"
    compose down -v --timeout 10 >"$work/down.log" 2>&1 || { log "compose down failed:"; cat "$work/down.log" >&2; }
    kill -TERM "$service_pid" 2>/dev/null
    wait "$service_pid" 2>/dev/null
  fi
  # Anything compose could not remove (e.g. the API service died): by label, this project only.
  podman ps -aq --filter "label=com.docker.compose.project=$project" | xargs -r podman rm -f >/dev/null 2>&1
  podman volume ls -q --filter "label=com.docker.compose.project=$project" | xargs -r podman volume rm -f >/dev/null 2>&1
  command -v fastdds >/dev/null 2>&1 && fastdds shm clean >/dev/null 2>&1
  # A debootstrap that failed half-way can leave proc/sys mounted in the root file system.
  grep -oE " $work/rootfs/[^ ]*" /proc/mounts | sort -r | xargs -r umount -l 2>/dev/null
  if [ "${CRANE_TEST_KEEP:-0}" = 1 ] || [ "$status" -ne 0 ]; then
    log "logs kept in $work"
    rm -rf "$work/rootfs"
  else
    rm -rf "$work"
  fi
  log "done (exit $status, ${SECONDS}s)"
  exit "$status"
}
trap teardown EXIT
trap 'exit 130' INT TERM

# The first URI of this machine's apt sources that serves suite $1 (one-line `deb [opts] URI
# SUITE...` entries and deb822 stanzas with URIs:/Suites:), without a trailing slash; empty if none.
apt_source_for() {
  local files=() f
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] && files+=("$f")
  done
  [ ${#files[@]} -gt 0 ] || return 0
  awk -v want="$1" '
    function flush() {
      if (uris != "" && (" " suites " ") ~ (" " want " ")) { split(uris, u, " "); print u[1]; done = 1; exit }
      uris = ""; suites = ""
    }
    FNR == 1 { flush() }
    /^[ \t]*#/ { next }
    /^[ \t]*$/ { flush(); next }
    $1 == "deb" {
      i = 2
      if ($i ~ /^\[/) { while ($i !~ /\]$/) i++; i++ }
      if ($(i + 1) == want) { print $i; done = 1; exit }
      next
    }
    tolower($1) == "uris:" { $1 = ""; uris = $0 }
    tolower($1) == "suites:" { $1 = ""; suites = $0 }
    END { if (!done) flush() }' "${files[@]}" | sed 's#/*$##'
}

# ---- 1. base image (debootstrap, once per machine) ----
if podman image exists "$base_image"; then
  log "base image $base_image present"
else
  mirror="${CRANE_DEBIAN_MIRROR:-$(apt_source_for bookworm)}"
  [ -n "$mirror" ] || fail "no Debian bookworm mirror in this machine's apt sources (/etc/apt/sources.list, /etc/apt/sources.list.d); set CRANE_DEBIAN_MIRROR"
  log "building $base_image with debootstrap from $mirror (1-2 min)"
  debootstrap --variant=minbase bookworm "$work/rootfs" "$mirror" >"$work/debootstrap.log" 2>&1 ||
    { tail -n 20 "$work/debootstrap.log" >&2; fail "debootstrap failed"; }
  # The apt sources of debian:bookworm-slim (updates, and security from wherever this machine
  # gets it), no caches.
  printf 'deb %s bookworm main\ndeb %s bookworm-updates main\n' "$mirror" "$mirror" >"$work/rootfs/etc/apt/sources.list"
  security="$(apt_source_for bookworm-security)"
  if [ -n "$security" ]; then
    printf 'deb %s bookworm-security main\n' "$security" >>"$work/rootfs/etc/apt/sources.list"
  else
    log "no bookworm-security source in this machine's apt sources: the base image has none either"
  fi
  rm -rf "$work/rootfs/var/cache/apt/archives/"*.deb "$work/rootfs/var/lib/apt/lists/"*
  tar -C "$work/rootfs" -c . | podman import - "$base_image" >"$work/import.log" 2>&1 ||
    { cat "$work/import.log" >&2; fail "podman import failed"; }
  rm -rf "$work/rootfs"
fi

# ---- 2. the project image ----
# The image's build stage compiles through a ccache directory of this machine (deploy/Dockerfile
# uses one mounted at /ccache): a changed source tree recompiles only what changed.
mkdir -p "$image_ccache"
log "building $image (podman build; cached layers are reused, compiler cache $image_ccache)"
podman build --network host --build-arg BASE_IMAGE="$base_image" --build-arg BUILD_JOBS=2 \
  -v "$image_ccache:/ccache" \
  -f "$src/deploy/Dockerfile" -t "$image" "$src" >"$work/build.log" 2>&1 ||
  { tail -n 40 "$work/build.log" >&2; fail "podman build failed (log: $work/build.log)"; }
log "image built: $(podman image inspect --format '{{.Size}}' "$image" | awk '{printf "%.0f MB", $1/1e6}')"
podman run --rm --network none "$image" sh -c 'id -un; command -v crane-dispatcher crane-planner crane-controller crane-simulator cranectl' \
  >"$work/image-check.log" 2>&1 || { cat "$work/image-check.log" >&2; fail "image lacks the binaries"; }
[ "$(head -n1 "$work/image-check.log")" = crane ] || fail "image does not run as the crane user"
# The containers' uid: host clients run as it (see 4.), and it owns the keys (see 6.).
uid="$(podman run --rm --network none "$image" id -u)"
gid="$(podman run --rm --network none "$image" id -g)"
# The metrics profile's Prometheus image (deploy/Dockerfile.prometheus), the same way.
podman build --network host --build-arg BASE_IMAGE="$base_image" \
  -f "$src/deploy/Dockerfile.prometheus" -t "$prometheus_image" "$src" >"$work/build-prometheus.log" 2>&1 ||
  { tail -n 40 "$work/build-prometheus.log" >&2; fail "podman build of Dockerfile.prometheus failed (log: $work/build-prometheus.log)"; }
log "Prometheus image built"

# ---- 3. Docker-compatible API, compose stack ----
# The compose files' fixed loopback ports: taken, a service would fail and restart in a loop
# (another container test running?).
taken="$(ss -Hltn | awk '{print $4}' | grep -E '^127\.0\.0\.1:(964[1-4]|9090)$|^(\*|0\.0\.0\.0|\[::\]):(964[1-4]|9090)$' || true)"
[ -z "$taken" ] || fail "ports the compose stack needs are in use: $(echo $taken) (another container test or Prometheus?)"
# Unused shared-memory segments of earlier runs (possibly of another uid) out of the way.
if command -v fastdds >/dev/null 2>&1; then fastdds shm clean >/dev/null 2>&1 || true; fi
podman system service --time=0 "unix://$sock" >"$work/podman-service.log" 2>&1 &
service_pid=$!
wait_until 30 "the podman API socket" podman --remote --url "unix://$sock" version
log "podman API up on $sock; compose up (domain $domain)"
compose up -d --no-build >"$work/up.log" 2>&1 || { cat "$work/up.log" >&2; fail "compose up failed"; }

# Health: Podman without systemd runs no health-check timers, so run each service's own
# compose health check (`podman healthcheck run`) until it passes. Fills container[SERVICE].
services=(simulator controller planner dispatcher)
declare -A container
wait_for_services() {
  local s
  for s in "${services[@]}"; do
    container[$s]="$(compose ps -q "$s")"
    [ -n "${container[$s]}" ] || fail "no container for $s"
  done
  for s in "${services[@]}"; do
    wait_until 60 "$s to become healthy" podman healthcheck run "${container[$s]}"
    [ "$(podman inspect --format '{{.State.Health.Status}}' "${container[$s]}")" = healthy ] ||
      fail "$s not reported healthy"
  done
  log "all four services healthy"
}

# The paper's experiment from the host's cranectl, as the containers' uid: Fast DDS's
# shared-memory segments are writable by their owner only, so a host client of another uid
# (root included) and the containers cannot reach each other. `paper_job NAME [VAR=VALUE...]`:
# job container-test-PID-NAME, with the extra environment; checks the paper's tolerances.
paper_job() {
  local name=$1 rc
  shift
  log "submitting the paper's experiment ($name) with $cranectl (as uid $uid)"
  set +e
  env "$@" CRANE_DOMAIN_ID="$domain" SKIP_DEFAULT_XML_FILE=1 setpriv --reuid="$uid" --regid="$gid" --clear-groups \
    "$cranectl" submit --config "$src/configs/lab-crane.yaml" \
    --job "container-test-$$-$name" --to 0.6 --cable-travel 0.4 --cable-end 0.4 --vmax 0.3 --alpha 5 \
    --wait --timeout 90 >"$work/result-$name.json" 2>"$work/cranectl-$name.log"
  rc=$?
  set -e
  cat "$work/result-$name.json" >&2
  [ "$rc" -eq 0 ] || { cat "$work/cranectl-$name.log" >&2; fail "cranectl submit ($name) exited $rc"; }
  jq -e '
    .state == "succeeded"
    and .outcome.final_position_error_mm < 2
    and .outcome.residual_swing_deg < 0.5
    and .outcome.max_swing_rad <= 1.1 * .plan.peak_swing_rad
    and .outcome.telemetry_samples > 0' "$work/result-$name.json" >/dev/null ||
    fail "outcome ($name) out of tolerance: $(jq -c '{state, reason_code, plan: .plan.peak_swing_deg, outcome}' "$work/result-$name.json")"
  log "job ($name) succeeded: $(jq -c '{error_mm: .outcome.final_position_error_mm, residual_deg: .outcome.residual_swing_deg, max_deg: .outcome.max_swing_deg, planned_deg: .plan.peak_swing_deg}' "$work/result-$name.json")"
}

wait_for_services

# The job store's volume is mounted and writable by the unprivileged service user, and the
# dispatcher opened its store there (the plant folder itself is read-only).
podman exec "${container[dispatcher]}" sh -c 'touch /var/lib/crane/.probe && rm /var/lib/crane/.probe' ||
  fail "/var/lib/crane (job store volume) not writable in the dispatcher container"
podman exec "${container[dispatcher]}" test -s /var/lib/crane/jobs.sqlite ||
  fail "no job store /var/lib/crane/jobs.sqlite in the dispatcher container"

# ---- 4. the paper's experiment from the host ----
paper_job plain

# ---- 5. restart policy: a service that exits comes back and is healthy again ----
restarts_before="$(podman inspect --format '{{.RestartCount}}' "${container[planner]}")"
podman exec "${container[planner]}" sh -c 'kill -TERM 1'
restarted() { [ "$(podman inspect --format '{{.RestartCount}}' "${container[planner]}")" -gt "$restarts_before" ]; }
wait_until 60 "the planner container to restart" restarted
wait_until 60 "the restarted planner to become healthy" podman healthcheck run "${container[planner]}"
log "planner restarted by its restart policy and healthy again"

# ---- 6. the secured stack with the metrics profile (README "Compose stack") ----
log "plain stack down; the secured stack with --profile metrics next"
compose down -v --timeout 10 >"$work/down-plain.log" 2>&1 || { cat "$work/down-plain.log" >&2; fail "compose down failed"; }
# The keys belong to the containers' uid: the services read theirs, and the host's cranectl,
# which runs as that uid too, reads mes.key.pem.
bash "$src/deploy/security/make-plant-certs.sh" --owner "$uid:$gid" "$certs" >"$work/certs.log" 2>&1 ||
  { cat "$work/certs.log" >&2; fail "make-plant-certs.sh failed"; }
stack+=(-f "$src/deploy/docker-compose.secured.yml" --profile metrics)
compose up -d --no-build >"$work/up-secured.log" 2>&1 || { cat "$work/up-secured.log" >&2; fail "compose up (secured, metrics) failed"; }
wait_for_services
# Each service secured as its own role (its start-up line, written before its health file),
# holding its own role's files only (no CA key, no other role's key).
for s in "${services[@]}"; do
  podman logs "${container[$s]}" >"$work/secured-$s.log" 2>&1
  grep -qF "secured as $s (/etc/crane-security)" "$work/secured-$s.log" ||
    fail "$s does not log 'secured as $s (/etc/crane-security)': $(head -c 2000 "$work/secured-$s.log")"
  held="$(podman exec "${container[$s]}" ls -1 /etc/crane-security | LC_ALL=C sort | tr '\n' ' ')"
  want="$(printf '%s\n' ca.cert.pem governance.p7s "$s.cert.pem" "$s.key.pem" "$s.permissions.p7s" | LC_ALL=C sort | tr '\n' ' ')"
  [ "$held" = "$want" ] || fail "$s holds /etc/crane-security: $held (want: $want)"
done
log "all four services secured, each with its own role's files only"

paper_job secured CRANE_SECURITY_DIR="$certs"

# An unsecured client (same uid, same domain, no identity) finds no dispatcher; meanwhile,
# Prometheus has the job.
log "an unsecured cranectl submit (expected: no dispatcher answered, exit 5)"
env -u CRANE_SECURITY_DIR CRANE_DOMAIN_ID="$domain" SKIP_DEFAULT_XML_FILE=1 \
  setpriv --reuid="$uid" --regid="$gid" --clear-groups \
  "$cranectl" submit --config "$src/configs/lab-crane.yaml" --job "container-test-$$-unsecured" --to 0.6 \
  >"$work/result-unsecured.json" 2>"$work/cranectl-unsecured.log" &
unsecured_pid=$!

prometheus="http://$prometheus_address"
wait_until 60 "Prometheus to be ready on $prometheus_address" curl -sf --max-time 2 "$prometheus/-/ready"
scraping_all() {
  curl -sf --max-time 5 "$prometheus/api/v1/targets" |
    jq -e '[.data.activeTargets[] | select(.health == "up") | .labels.job] | sort == ["controller", "dispatcher", "planner", "simulator"]'
}
wait_until 60 "Prometheus to scrape all four services" scraping_all
# The README's query; the secured job is the dispatcher's only succeeded one (fresh job store).
job_in_prometheus() {
  curl -sf --max-time 5 "$prometheus/api/v1/query?query=crane_jobs_total" >"$work/prometheus-query.json" &&
    jq -e '[.data.result[] | select(.metric.state == "succeeded") | .value[1] | tonumber] | add == 1' "$work/prometheus-query.json"
}
wait_until 60 "crane_jobs_total{state=\"succeeded\"} = 1 in Prometheus" job_in_prometheus
log "Prometheus: $(jq -c '[.data.result[] | {(.metric.state): .value[1]}] | add' "$work/prometheus-query.json")"

set +e
wait "$unsecured_pid"
rc=$?
set -e
[ "$rc" -eq 5 ] && grep -q "no dispatcher answered" "$work/cranectl-unsecured.log" ||
  { cat "$work/result-unsecured.json" "$work/cranectl-unsecured.log" >&2; fail "unsecured cranectl submit exited $rc, want 5 (no dispatcher answered)"; }
log "the unsecured client found no dispatcher: $(head -n1 "$work/cranectl-unsecured.log")"

log "PASS"
