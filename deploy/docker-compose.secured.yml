# The compose stack on a secured bus (DDS Security; README "Securing the bus"). An override of
# docker-compose.yml:
#
#   deploy/security/make-plant-certs.sh --owner 10001:10001 /srv/crane-security   # once, as root
#   export CRANE_SECURITY_HOST_DIR=/srv/crane-security
#   docker-compose -f deploy/docker-compose.yml -f deploy/docker-compose.secured.yml up -d
#   CRANE_SECURITY_DIR=/srv/crane-security setpriv --reuid=10001 --regid=10001 --clear-groups \
#     cranectl submit --config configs/lab-crane.yaml --to 0.6 --wait               # from the host, as mes
#
# (add `--profile metrics` before `up` for the Prometheus server, as in docker-compose.yml).
# Each container gets the CA certificate, the governance and only its own role's certificate,
# key and permissions, read-only at /etc/crane-security, and CRANE_SECURITY_DIR pointing there
# (it stands for the plant file's dds.security_dir). The CA's key (ca.key.pem) is mounted into no
# container. The containers run as the image's user (uid 10001) and the keys are 0600, so the
# keys must belong to that uid: `--owner 10001:10001` does it (an image built with other
# CRANE_UID/CRANE_GID: those). The host's cranectl takes the mes identity from the same
# directory; it runs as uid 10001 here, so mes.key.pem is that uid's too (an MES of another
# account: `--owner mes=UID:GID`).
version: "2.4"

services:
  simulator:
    environment:
      - CRANE_SECURITY_DIR=/etc/crane-security
    volumes:
      - ${CRANE_SECURITY_HOST_DIR:?set CRANE_SECURITY_HOST_DIR to the directory of make-plant-certs.sh}/ca.cert.pem:/etc/crane-security/ca.cert.pem:ro
      - ${CRANE_SECURITY_HOST_DIR}/governance.p7s:/etc/crane-security/governance.p7s:ro
      - ${CRANE_SECURITY_HOST_DIR}/simulator.cert.pem:/etc/crane-security/simulator.cert.pem:ro
      - ${CRANE_SECURITY_HOST_DIR}/simulator.key.pem:/etc/crane-security/simulator.key.pem:ro
      - ${CRANE_SECURITY_HOST_DIR}/simulator.permissions.p7s:/etc/crane-security/simulator.permissions.p7s:ro

  controller:
    environment:
      - CRANE_SECURITY_DIR=/etc/crane-security
    volumes:
      - ${CRANE_SECURITY_HOST_DIR:?set CRANE_SECURITY_HOST_DIR}/ca.cert.pem:/etc/crane-security/ca.cert.pem:ro
      - ${CRANE_SECURITY_HOST_DIR}/governance.p7s:/etc/crane-security/governance.p7s:ro
      - ${CRANE_SECURITY_HOST_DIR}/controller.cert.pem:/etc/crane-security/controller.cert.pem:ro
      - ${CRANE_SECURITY_HOST_DIR}/controller.key.pem:/etc/crane-security/controller.key.pem:ro
      - ${CRANE_SECURITY_HOST_DIR}/controller.permissions.p7s:/etc/crane-security/controller.permissions.p7s:ro

  planner:
    environment:
      - CRANE_SECURITY_DIR=/etc/crane-security
    volumes:
      - ${CRANE_SECURITY_HOST_DIR:?set CRANE_SECURITY_HOST_DIR}/ca.cert.pem:/etc/crane-security/ca.cert.pem:ro
      - ${CRANE_SECURITY_HOST_DIR}/governance.p7s:/etc/crane-security/governance.p7s:ro
      - ${CRANE_SECURITY_HOST_DIR}/planner.cert.pem:/etc/crane-security/planner.cert.pem:ro
      - ${CRANE_SECURITY_HOST_DIR}/planner.key.pem:/etc/crane-security/planner.key.pem:ro
      - ${CRANE_SECURITY_HOST_DIR}/planner.permissions.p7s:/etc/crane-security/planner.permissions.p7s:ro

  dispatcher:
    environment:
      - CRANE_SECURITY_DIR=/etc/crane-security
    volumes:
      - ${CRANE_SECURITY_HOST_DIR:?set CRANE_SECURITY_HOST_DIR}/ca.cert.pem:/etc/crane-security/ca.cert.pem:ro
      - ${CRANE_SECURITY_HOST_DIR}/governance.p7s:/etc/crane-security/governance.p7s:ro
      - ${CRANE_SECURITY_HOST_DIR}/dispatcher.cert.pem:/etc/crane-security/dispatcher.cert.pem:ro
      - ${CRANE_SECURITY_HOST_DIR}/dispatcher.key.pem:/etc/crane-security/dispatcher.key.pem:ro
      - ${CRANE_SECURITY_HOST_DIR}/dispatcher.permissions.p7s:/etc/crane-security/dispatcher.permissions.p7s:ro
