#include "crane/dds/metrics.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <prometheus/counter.h>
#include <prometheus/exposer.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/metric_family.h>
#include <prometheus/registry.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace crane::dds {

// ------------------------------------------------------------------------------ handles

void Counter::inc(double amount) const {
  if (metric_ != nullptr) metric_->Increment(amount);
}

void Gauge::set(double value) const {
  if (metric_ != nullptr) metric_->Set(value);
}

void Gauge::add(double amount) const {
  if (metric_ != nullptr) metric_->Increment(amount);
}

void Histogram::observe(double value) const {
  if (metric_ != nullptr) metric_->Observe(value);
}

Counter Metrics::counter(const std::string& name, const std::string& help, const MetricLabels& labels) const {
  if (!registry_) return Counter();
  return Counter(&prometheus::BuildCounter().Name(name).Help(help).Register(*registry_).Add(labels));
}

Gauge Metrics::gauge(const std::string& name, const std::string& help, const MetricLabels& labels) const {
  if (!registry_) return Gauge();
  return Gauge(&prometheus::BuildGauge().Name(name).Help(help).Register(*registry_).Add(labels));
}

Histogram Metrics::histogram(const std::string& name, const std::string& help,
                             const std::vector<double>& upper_bounds, const MetricLabels& labels) const {
  if (!registry_) return Histogram();
  return Histogram(
      &prometheus::BuildHistogram().Name(name).Help(help).Register(*registry_).Add(labels, upper_bounds));
}

Metrics& metrics() {
  static Metrics process_metrics;
  return process_metrics;
}

// ------------------------------------------------------------------------------ endpoint

Expected<MetricsEndpoint> parse_metrics_endpoint(std::string_view text) {
  const auto bad = [&](const std::string& why) {
    return Error{"bad_metrics_endpoint",
                 "'" + std::string(text) + "': " + why +
                     " (expected ADDR:PORT, e.g. 127.0.0.1:9464; :PORT means 127.0.0.1)"};
  };
  const std::size_t colon = text.rfind(':');
  if (colon == std::string_view::npos) return bad("no port");
  const std::string_view host = text.substr(0, colon);
  const std::string_view port_text = text.substr(colon + 1);
  unsigned port = 0;
  const auto [end, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (port_text.empty() || ec != std::errc() || end != port_text.data() + port_text.size() || port > 65535) {
    return bad("the port '" + std::string(port_text) + "' is not a number from 0 to 65535");
  }
  MetricsEndpoint endpoint;
  endpoint.port = static_cast<std::uint16_t>(port);
  endpoint.address = host.empty() || host == "localhost" ? "127.0.0.1" : std::string(host);
  in_addr parsed{};
  if (inet_pton(AF_INET, endpoint.address.c_str(), &parsed) != 1) {
    return bad("the address '" + std::string(host) + "' is not an IPv4 address");
  }
  return endpoint;
}

// ------------------------------------------------------------------------------ server

namespace {

/// process_resident_memory_bytes, computed from /proc/self/statm on every scrape.
class ProcessCollector : public prometheus::Collectable {
 public:
  std::vector<prometheus::MetricFamily> Collect() const override {
    std::ifstream statm("/proc/self/statm");
    long pages_total = 0, pages_resident = 0;
    if (!(statm >> pages_total >> pages_resident)) return {};
    prometheus::ClientMetric sample;
    sample.gauge.value = static_cast<double>(pages_resident) * static_cast<double>(page_bytes_);
    return {prometheus::MetricFamily{"process_resident_memory_bytes",
                                     "Resident memory size in bytes.",
                                     prometheus::MetricType::Gauge,
                                     {sample}}};
  }

 private:
  long page_bytes_ = sysconf(_SC_PAGESIZE);
};

/// Why nobody could listen on `endpoint`: the errno of a bind as civetweb makes it.
std::string bind_problem(const MetricsEndpoint& endpoint) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return std::strerror(errno);
  const int on = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(endpoint.port);
  inet_pton(AF_INET, endpoint.address.c_str(), &address.sin_addr);
  std::string problem = "the HTTP server did not start";
  if (bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    problem = errno == EADDRINUSE      ? "the port is in use"
              : errno == EADDRNOTAVAIL ? "the address is not one of this host's"
                                       : std::strerror(errno);
  }
  close(fd);
  return problem;
}

}  // namespace

struct MetricsServer::State {
  std::shared_ptr<prometheus::Registry> registry = std::make_shared<prometheus::Registry>();
  std::shared_ptr<ProcessCollector> process = std::make_shared<ProcessCollector>();
  std::unique_ptr<prometheus::Exposer> exposer;  // last: stops serving before the rest goes
};

Expected<std::unique_ptr<MetricsServer>> MetricsServer::start(const MetricsEndpoint& endpoint) {
  if (metrics().enabled()) return Error{"metrics_listen", "a metrics server already runs in this process"};
  auto state = std::make_unique<State>();
  try {
    state->exposer = std::make_unique<prometheus::Exposer>(endpoint.to_string(), 2);
  } catch (const std::exception&) {
    // civetweb says only "possible problem binding to port"; find out which.
    return Error{"metrics_listen",
                 "cannot listen on " + endpoint.to_string() + ": " + bind_problem(endpoint)};
  }
  const std::vector<int> ports = state->exposer->GetListeningPorts();
  const auto port = static_cast<std::uint16_t>(ports.empty() ? endpoint.port : ports.front());
  state->exposer->RegisterCollectable(state->registry);
  state->exposer->RegisterCollectable(state->process);
  metrics().registry_ = state->registry;
  return std::unique_ptr<MetricsServer>(new MetricsServer(std::move(state), endpoint.address, port));
}

MetricsServer::MetricsServer(std::unique_ptr<State> state, std::string address, std::uint16_t port)
    : state_(std::move(state)), address_(std::move(address)), port_(port) {}

MetricsServer::~MetricsServer() { metrics().registry_.reset(); }

}  // namespace crane::dds
