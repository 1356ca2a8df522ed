#pragma once
// Prometheus metrics of a service (prometheus-cpp). One registry and one HTTP exposer per
// process: service_main starts them for `--metrics ADDR:PORT` (MetricsServer), which serves the
// Prometheus text format at http://ADDR:PORT/metrics. Nodes take their metrics from
// dds::metrics(); without --metrics every handle it gives is a no-op, so a node never asks
// whether metrics are on.
//
// Cost: a node gets its handles once, at construction (finding a family and hashing its labels
// take a lock and a map search). On its hot path it only calls inc() / set() / observe(): one
// atomic update; a histogram adds a search of its few buckets and an uncontended lock.
//
// Every exposer also serves process_resident_memory_bytes, read from /proc/self/statm when
// scraped. Handles may be used from any thread; scrapes run on the exposer's own threads.
//
// Names follow Prometheus's conventions: base units (seconds, meters, radians, bytes), counters
// end in _total. A metric name and its help are fixed by the code that registers it; a label's
// value set must stay small (a crane id, a job state, never a job id).

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "crane/util/expected.h"

namespace prometheus {
class Counter;
class Gauge;
class Histogram;
class Registry;
}  // namespace prometheus

namespace crane::dds {

using MetricLabels = std::map<std::string, std::string>;

/// A monotonically increasing count. Default-constructed: a no-op.
class Counter {
 public:
  Counter() = default;
  void inc(double amount = 1.0) const;  ///< amount >= 0

 private:
  friend class Metrics;
  explicit Counter(prometheus::Counter* metric) : metric_(metric) {}
  prometheus::Counter* metric_ = nullptr;  // owned by the registry; null: metrics off
};

/// A value that goes up and down. Default-constructed: a no-op.
class Gauge {
 public:
  Gauge() = default;
  void set(double value) const;
  void add(double amount) const;  ///< negative to decrease

 private:
  friend class Metrics;
  explicit Gauge(prometheus::Gauge* metric) : metric_(metric) {}
  prometheus::Gauge* metric_ = nullptr;
};

/// Counts of observations per bucket, with their sum. Default-constructed: a no-op.
class Histogram {
 public:
  Histogram() = default;
  void observe(double value) const;

 private:
  friend class Metrics;
  explicit Histogram(prometheus::Histogram* metric) : metric_(metric) {}
  prometheus::Histogram* metric_ = nullptr;
};

/// Where metrics are registered: the process's registry while a MetricsServer runs, nothing
/// otherwise. A name registered twice with the same labels gives the same metric.
class Metrics {
 public:
  bool enabled() const { return registry_ != nullptr; }
  Counter counter(const std::string& name, const std::string& help, const MetricLabels& labels = {}) const;
  Gauge gauge(const std::string& name, const std::string& help, const MetricLabels& labels = {}) const;
  /// `upper_bounds`: increasing bucket bounds (+Inf is implied).
  Histogram histogram(const std::string& name, const std::string& help,
                      const std::vector<double>& upper_bounds, const MetricLabels& labels = {}) const;

 private:
  friend class MetricsServer;
  std::shared_ptr<prometheus::Registry> registry_;  // null: metrics off
};

/// The process's metrics (see above). Valid for the whole process; take handles after
/// service_main has started the server, i.e. in the node factory.
Metrics& metrics();

/// What `--metrics` names: an IPv4 address and a TCP port.
struct MetricsEndpoint {
  std::string address;     ///< dotted IPv4, e.g. "127.0.0.1"
  std::uint16_t port = 0;  ///< 0: any free port (MetricsServer::port() tells which)
  std::string to_string() const { return address + ":" + std::to_string(port); }
};

/// Parses "ADDR:PORT" (ADDR a dotted IPv4 address) or ":PORT" (127.0.0.1). Error code
/// "bad_metrics_endpoint", the message saying what is wrong.
Expected<MetricsEndpoint> parse_metrics_endpoint(std::string_view text);

/// The process's one exposer: listens on its endpoint and serves the registry and the process
/// collector at /metrics. While it exists dds::metrics() is live; destroy it after every node
/// that holds handles.
class MetricsServer {
 public:
  /// Error "metrics_listen" when it cannot listen there (the reason, e.g. the port is in use,
  /// in the message), or when another MetricsServer runs.
  static Expected<std::unique_ptr<MetricsServer>> start(const MetricsEndpoint& endpoint);
  ~MetricsServer();
  MetricsServer(const MetricsServer&) = delete;
  MetricsServer& operator=(const MetricsServer&) = delete;

  std::uint16_t port() const { return port_; }  ///< the port it listens on
  const std::string& address() const { return address_; }

 private:
  struct State;
  explicit MetricsServer(std::unique_ptr<State> state, std::string address, std::uint16_t port);
  std::unique_ptr<State> state_;
  std::string address_;
  std::uint16_t port_ = 0;
};

}  // namespace crane::dds
