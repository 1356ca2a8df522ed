# The crane system as four containers on one host: dispatcher, planner, controller, simulator.
# Compose file format 2.4 (docker-compose 1.29 and Docker Compose v2 both accept it).
#
#   docker build -f deploy/Dockerfile -t localhost/crane-automation .      # from the repo root
#   docker-compose -f deploy/docker-compose.yml up -d
#   setpriv --reuid=10001 --regid=10001 --clear-groups \
#     cranectl submit --config configs/lab-crane.yaml --to 0.6 --wait         # from the host
#   docker-compose -f deploy/docker-compose.yml down                         # add -v: drop the job store
#
# On a secured bus (DDS Security): add the override deploy/docker-compose.secured.yml, after
# issuing the certificates as its header says.
#
# Host network and host IPC: the services talk DDS over the host's interfaces (which ones is the
# Fast DDS profile's choice: the default loopback profile keeps everything on 127.0.0.1). Host IPC
# is for a plant profile that adds Fast DDS's shared-memory transport (/dev/shm is then the
# host's); the shipped profiles use UDPv4 only (see configs/loopback-profile.xml for why). With
# shared memory, Fast DDS's segments are writable by their owner only: a client on this host must
# then run as the containers' uid (10001, the image's `crane` user).
#
# Settings (environment of docker-compose, all optional):
#   CRANE_IMAGE        image to run (default localhost/crane-automation:latest)
#   CRANE_CONFIG_DIR   the plant's configuration folder, mounted read-only at /etc/crane
#                      (default ../configs, i.e. this repository's configs/)
#   CRANE_PLANT        plant file inside it (default lab-crane.yaml); its dds.profile_file is
#                      resolved relative to it, so keep the profile in the same folder
#   CRANE_DOMAIN_ID    DDS domain; when unset the plant file's dds.domain_id applies
#
# Metrics: each service serves Prometheus metrics (--metrics) on the host's loopback, dispatcher
# 127.0.0.1:9641, planner :9642, controller :9643, simulator :9644 (host network: 127.0.0.1 is
# the host's, so nothing is reachable from other machines). The Prometheus server of the
# `metrics` profile scrapes them and serves its UI and query API on CRANE_PROMETHEUS_ADDRESS
# (default 127.0.0.1:9090):
#
#   docker build -f deploy/Dockerfile.prometheus -t localhost/crane-prometheus .   # once (no registry: its header)
#   docker-compose -f deploy/docker-compose.yml --profile metrics up -d
#   curl -s 'http://127.0.0.1:9090/api/v1/query?query=crane_jobs_total'
#
# (with the secured override: -f deploy/docker-compose.yml -f deploy/docker-compose.secured.yml
# --profile metrics up -d).
#
# Health: each service rewrites /tmp/crane.health once a second from its event loop
# (--health-file) once its DDS endpoints are up; the check fails when the file is missing or
# older than 5 s. (Podman without systemd does not run health checks on a timer; run them with
# `podman healthcheck run CONTAINER`.)

version: "2.4"

x-crane-service: &crane-service
  image: ${CRANE_IMAGE:-localhost/crane-automation:latest}
  network_mode: host
  ipc: host
  restart: unless-stopped
  stop_grace_period: 10s
  environment:
    - CRANE_DOMAIN_ID
  volumes:
    - ${CRANE_CONFIG_DIR:-../configs}:/etc/crane:ro
  healthcheck:
    test: ["CMD", "crane-healthcheck", "/tmp/crane.health", "5"]
    interval: 10s
    timeout: 5s
    retries: 3
    start_period: 15s

services:
  simulator:
    <<: *crane-service
    command: ["crane-simulator", "--config", "/etc/crane/${CRANE_PLANT:-lab-crane.yaml}",
              "--health-file", "/tmp/crane.health", "--metrics", "127.0.0.1:9644"]

  controller:
    <<: *crane-service
    command: ["crane-controller", "--config", "/etc/crane/${CRANE_PLANT:-lab-crane.yaml}",
              "--health-file", "/tmp/crane.health", "--metrics", "127.0.0.1:9643"]

  planner:
    <<: *crane-service
    command: ["crane-planner", "--config", "/etc/crane/${CRANE_PLANT:-lab-crane.yaml}",
              "--health-file", "/tmp/crane.health", "--metrics", "127.0.0.1:9642"]

  dispatcher:
    <<: *crane-service
    command: ["crane-dispatcher", "--config", "/etc/crane/${CRANE_PLANT:-lab-crane.yaml}",
              "--health-file", "/tmp/crane.health", "--metrics", "127.0.0.1:9641"]
    environment:
      - CRANE_DOMAIN_ID
      # The job store lives on the volume (the plant folder is mounted read-only).
      - CRANE_JOB_STORE=/var/lib/crane/jobs.sqlite
    volumes:
      - ${CRANE_CONFIG_DIR:-../configs}:/etc/crane:ro
      - crane-jobs:/var/lib/crane        # the dispatcher's SQLite job store (see the README, "Operating it")

  # Prometheus (profile metrics: `docker-compose --profile metrics ... up -d`), Debian's server
  # built from deploy/Dockerfile.prometheus, scraping the four services (deploy/prometheus.yml).
  prometheus:
    profiles: ["metrics"]
    image: ${CRANE_PROMETHEUS_IMAGE:-localhost/crane-prometheus:latest}
    build:
      context: ..
      dockerfile: deploy/Dockerfile.prometheus
    network_mode: host
    restart: unless-stopped
    command: ["--config.file=/etc/prometheus/prometheus.yml", "--storage.tsdb.path=/prometheus",
              "--web.listen-address=${CRANE_PROMETHEUS_ADDRESS:-127.0.0.1:9090}"]
    volumes:
      - ./prometheus.yml:/etc/prometheus/prometheus.yml:ro
      - crane-prometheus:/prometheus

volumes:
  crane-jobs: {}
  crane-prometheus: {}
