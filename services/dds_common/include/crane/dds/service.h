#pragma once
// What every service's main() does: parse `--config FILE`, load and validate the plant YAML
// (a bad file stops here with `file:line: key: reason`), build the node on an Asio io_context,
// run it until SIGINT or SIGTERM, then tear the node down (DDS entities in reverse order) and
// return 0. Exit codes: 0 clean stop, 1 start-up failure, 2 bad arguments or configuration.
// With `--crane ID` a simulator or controller serves that crane of a multi-crane plant (the
// plant's `cranes:` list; config::select_crane), otherwise the first one; a simulator or
// controller serves several with `--cranes ID,ID,...` or `--cranes all` (config::select_cranes).
// On SIGINT/SIGTERM the node's shutdown() runs first and the service keeps its event loop going
// until shutdown_complete() (a controller brings the trolley to rest), at most kShutdownBoundS.
// With `--health-file PATH` the service rewrites PATH once a second from its event loop once the
// node is up (and removes it on a clean stop): a health check tests that the file is fresh.
// The log (stderr; crane/dds/logging.h): `--log-level trace|debug|info|warn|error|off` (default
// info) drops the lines below it, `--log-json` writes one JSON object per line. A bad argument is
// logged as an error line naming the option, exit 2.
// With `--metrics ADDR:PORT` it serves Prometheus metrics at http://ADDR:PORT/metrics (see
// crane/dds/metrics.h; the node factory takes its metrics from dds::metrics()); a value that is
// not ADDR:PORT, or an address it cannot listen on, is a configuration error (exit 2).

#include <asio/io_context.hpp>
#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "crane/config/plant_config.h"
#include "crane/util/expected.h"

namespace crane::dds {

/// A running service node; destroyed on shutdown.
class Node {
 public:
  virtual ~Node() = default;
  /// Called once, on the io_context thread, when a stop signal arrives (before the io_context
  /// stops): a chance to publish a last sample.
  virtual void shutdown() {}
  /// After shutdown(): true once the node may be torn down (polled every 10 ms).
  virtual bool shutdown_complete() const { return true; }
};

/// The first tick at or after `now` of a loop of `period`, on a grid shared by every loop of that
/// period (whole periods since the steady clock's epoch): the loops of a process's cranes wake
/// together, once per period, instead of each on its own wake-up a few microseconds apart.
inline std::chrono::steady_clock::time_point grid_tick(std::chrono::steady_clock::time_point now,
                                                       std::chrono::steady_clock::duration period) {
  const auto since = now.time_since_epoch();
  return std::chrono::steady_clock::time_point(((since + period - std::chrono::steady_clock::duration(1)) / period) *
                                               period);
}

/// The tick after `tick`: one period on; after a stall of more than `max_behind` periods, the
/// next grid tick after `now` (no burst of catch-up ticks, and the loop stays on the grid).
inline std::chrono::steady_clock::time_point next_tick(std::chrono::steady_clock::time_point tick,
                                                       std::chrono::steady_clock::duration period,
                                                       std::chrono::steady_clock::time_point now,
                                                       int max_behind = 10) {
  tick += period;
  return tick < now - max_behind * period ? grid_tick(now, period) : tick;
}

/// Longest a node's shutdown() may keep the service running after a stop signal [s].
inline constexpr double kShutdownBoundS = 1.5;

using NodeFactory =
    std::function<Expected<std::unique_ptr<Node>>(asio::io_context&, const config::PlantConfig&)>;

/// `hosts_cranes`: the service (simulator, controller) also takes `--cranes ID,ID,...|all`, the
/// cranes one process serves (config::select_cranes; the node runs one loop per crane of
/// PlantConfig::hosted).
int service_main(int argc, char** argv, const std::string& service_name, const NodeFactory& make_node,
                 bool hosts_cranes = false);

}  // namespace crane::dds
