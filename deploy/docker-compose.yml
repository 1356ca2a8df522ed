# The crane system as four containers on one host: dispatcher, planner, controller, simulator.
# Compose file format 2.4 (docker-compose 1.29 and Docker Compose v2 both accept it).
#
#   docker build -f deploy/Dockerfile -t localhost/crane-automation .      # from the repo root
#   docker-compose -f deploy/docker-compose.yml up -d
#   setpriv --reuid=10001 --regid=10001 --clear-groups \
#     cranectl submit --config configs/lab-crane.yaml --to 0.6 --wait         # from the host
#   docker-compose -f deploy/docker-compose.yml down                         # add -v: drop the journal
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
              "--health-file", "/tmp/crane.health"]

  controller:
    <<: *crane-service
    command: ["crane-controller", "--config", "/etc/crane/${CRANE_PLANT:-lab-crane.yaml}",
              "--health-file", "/tmp/crane.health"]

  planner:
    <<: *crane-service
    command: ["crane-planner", "--config", "/etc/crane/${CRANE_PLANT:-lab-crane.yaml}",
              "--health-file", "/tmp/crane.health"]

  dispatcher:
    <<: *crane-service
    command: ["crane-dispatcher", "--config", "/etc/crane/${CRANE_PLANT:-lab-crane.yaml}",
              "--health-file", "/tmp/crane.health"]
    volumes:
      - ${CRANE_CONFIG_DIR:-../configs}:/etc/crane:ro
      - crane-journal:/var/lib/crane     # the dispatcher's job journal (see the README)

volumes:
  crane-journal: {}
