# Deployment tests: the container stack (label deploy) and discovery through a Fast DDS
# Discovery Server (label dds). Both start real processes and talk real DDS on loopback only.

# Container stack: podman builds deploy/Dockerfile and deploy/Dockerfile.prometheus, docker-compose
# runs deploy/docker-compose.yml against `podman system service`, the host's cranectl submits the
# paper's experiment; then the secured stack (deploy/docker-compose.secured.yml, certificates from
# deploy/security/make-plant-certs.sh) with the metrics profile: the job as mes, an unsecured
# client that finds nothing, the job in Prometheus. Needs root and the container tools
# (deploy/install-deps.sh installs them, as CI does); registered only where they are installed.
# Several minutes (image build): runs alone, with its own timeout; the ports 9641-9644 and 9090.
find_program(CRANE_PODMAN_EXECUTABLE podman)
find_program(CRANE_DOCKER_COMPOSE_EXECUTABLE docker-compose)
if(CRANE_PODMAN_EXECUTABLE AND CRANE_DOCKER_COMPOSE_EXECUTABLE)
  add_test(NAME deploy.ContainerStackRunsThePaperExperiment
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/container_test.sh $<TARGET_FILE:cranectl> ${PROJECT_SOURCE_DIR})
  set_tests_properties(deploy.ContainerStackRunsThePaperExperiment PROPERTIES
    ENVIRONMENT "CRANE_DOMAIN_ID=61;SKIP_DEFAULT_XML_FILE=1"
    TIMEOUT 1500
    RUN_SERIAL TRUE
    LABELS "deploy")
else()
  message(STATUS "deploy.ContainerStackRunsThePaperExperiment not registered: podman or docker-compose "
                 "missing (deploy/install-deps.sh installs them)")
endif()

# Discovery Server: `fastdds discovery` plus the four services and cranectl as its clients
# (configs/discovery-server-profile.xml), the paper's experiment end to end.
find_program(CRANE_FASTDDS_EXECUTABLE fastdds)
if(CRANE_FASTDDS_EXECUTABLE)
  add_test(NAME dds.DiscoveryServerRunsThePaperExperiment
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/discovery_server_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(dds.DiscoveryServerRunsThePaperExperiment PROPERTIES
    ENVIRONMENT "CRANE_DOMAIN_ID=62;SKIP_DEFAULT_XML_FILE=1;CRANE_DS_PORT=11862"
    TIMEOUT 120
    LABELS "dds")
else()
  message(STATUS "dds.DiscoveryServerRunsThePaperExperiment not registered: fastdds (fastdds-tools) missing")
endif()

# Three hosts for real: network namespaces on a bridge, DDS over UDPv4 unicast between them
# (configs/plant-network-profile.xml), the paper's experiment across the hosts, then the link
# between the control and the crane host cut mid-move (controller.on_supervision_loss: finish,
# and a second run with stop). Needs root, iproute2 and iptables (deploy/install-deps.sh).
find_program(CRANE_IP_EXECUTABLE ip PATHS /usr/sbin /sbin)
find_program(CRANE_IPTABLES_EXECUTABLE iptables PATHS /usr/sbin /sbin)
if(CRANE_IP_EXECUTABLE AND CRANE_IPTABLES_EXECUTABLE)
  foreach(policy finish stop)
    add_test(NAME deploy.MultiHostLinkCut.${policy}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/multihost_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${policy})
    # Own namespaces, so no domain clash with other tests; still distinct for readable logs.
    set_tests_properties(deploy.MultiHostLinkCut.${policy} PROPERTIES
      ENVIRONMENT "SKIP_DEFAULT_XML_FILE=1"
      TIMEOUT 240
      LABELS "deploy;multihost")
  endforeach()
else()
  message(STATUS "deploy.MultiHostLinkCut not registered: ip or iptables missing (deploy/install-deps.sh)")
endif()
