# Prometheus configuration of the compose stack (deploy/docker-compose.yml, profile metrics): the
# four services' --metrics endpoints on the host's loopback (host network). Each job's name is the
# service; Prometheus adds it as the `job` label, the address as `instance`.
global:
  scrape_interval: 5s
  scrape_timeout: 4s

scrape_configs:
  - job_name: dispatcher
    static_configs:
      - targets: ["127.0.0.1:9641"]
  - job_name: planner
    static_configs:
      - targets: ["127.0.0.1:9642"]
  - job_name: controller
    static_configs:
      - targets: ["127.0.0.1:9643"]
  - job_name: simulator
    static_configs:
      - targets: ["127.0.0.1:9644"]
