# DDS Security against the real services (label security): the secured paper job, strangers
# without security or of another CA, the mes identity's limits, bad security files, the network
# profile's refusal without security, and a loopback capture. tests/security/security_test.sh;
# one CTest test per case, each on its own DDS domain (40-46). They run alone (RUN_SERIAL): the
# secured 1 kHz control loop of the lab crane costs CPU (every message authenticated and
# encrypted), and on a 2-core machine shared with other stacks' loops it can miss its period
# (README "Securing the bus", Cost).
set(crane_security_cases paper_job strangers mes_limits operator_reset bad_files network_profile)
find_program(CRANE_TCPDUMP_EXECUTABLE tcpdump PATHS /usr/sbin /sbin)
execute_process(COMMAND id -u OUTPUT_VARIABLE crane_uid OUTPUT_STRIP_TRAILING_WHITESPACE)
if(CRANE_TCPDUMP_EXECUTABLE AND crane_uid STREQUAL "0")
  list(APPEND crane_security_cases capture)
else()
  message(STATUS "security.capture not registered: needs root and tcpdump (deploy/install-deps.sh installs it)")
endif()
# The cases that run the secured stack through a move (operator_reset: the job after the reset) or
# a foreign CA's handshakes also carry the label secured_stack, which the sanitizer run leaves out
# (deploy/run-sanitizers.sh says why).
set(crane_secured_stack_cases paper_job strangers operator_reset capture)
set(domain 40)
foreach(case IN LISTS crane_security_cases)
  set(labels "security;dds")
  if(case IN_LIST crane_secured_stack_cases)
    list(APPEND labels secured_stack)
  endif()
  add_test(NAME security.${case}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/security_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${case})
  set_tests_properties(security.${case} PROPERTIES
    ENVIRONMENT "CRANE_DOMAIN_ID=${domain};SKIP_DEFAULT_XML_FILE=1;PATH=/usr/sbin:/sbin:$ENV{PATH}"
    TIMEOUT 180
    RUN_SERIAL TRUE
    LABELS "${labels}")
  math(EXPR domain "${domain} + 1")
endforeach()
