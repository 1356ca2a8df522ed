# The compose stack on a secured bus (DDS Security; README "Securing the bus"). An override of
# docker-compose.yml:
#
#   deploy/security/make-plant-certs.sh /srv/crane-security      # once
#   CRANE_SECURITY_HOST_DIR=/srv/crane-security \
#     docker-compose -f deploy/docker-compose.yml -f deploy/docker-compose.secured.yml up -d
#
# Each container gets the CA, the governance and only its own role's certificate, key and
# permissions, read-only at /etc/crane-security, and CRANE_SECURITY_DIR pointing there (it stands
# for the plant file's dds.security_dir). The host's cranectl takes the mes identity from the
# same directory: CRANE_SECURITY_DIR=/srv/crane-security cranectl submit ...
# The files must be readable by the containers' user (uid 10001): make-plant-certs.sh writes the
# keys 0600, so chown them to 10001 (or use a group) on the host.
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
