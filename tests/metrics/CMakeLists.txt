# Prometheus metrics (label metrics): the four real services with --metrics on loopback, scraped
# by a real Prometheus server (Debian prometheus) while the paper's job runs; the test asks
# Prometheus's query API for each service's metrics (tests/metrics/metrics_test.sh). DDS domain
# 47. It runs alone (RUN_SERIAL): the 1 kHz control loop shares 2 cores with Prometheus.
add_test(NAME metrics.prometheus
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/metrics_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(metrics.prometheus PROPERTIES
  ENVIRONMENT "CRANE_DOMAIN_ID=47;SKIP_DEFAULT_XML_FILE=1;PATH=/usr/sbin:/sbin:$ENV{PATH}"
  TIMEOUT 180
  RUN_SERIAL TRUE
  LABELS "metrics;dds")
