#include "crane/dds/service.h"
#include "crane/dds/log_line.h"

#include <CLI/CLI.hpp>
#include <asio/signal_set.hpp>
#include <asio/steady_timer.hpp>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

#include "crane/dds/metrics.h"
#include "crane/dds/participant.h"

namespace crane::dds {

int service_main(int argc, char** argv, const std::string& service_name, const NodeFactory& make_node,
                 bool hosts_cranes) {
  CLI::App app{"crane " + service_name + " service"};
  std::string config_path;
  app.add_option("--config", config_path, "plant configuration (YAML)")->required()->check(CLI::ExistingFile);
  std::string health_file;
  app.add_option("--health-file", health_file,
                 "rewrite this file every second while running (container health checks test its age)");
  std::string crane_id;
  CLI::Option* crane_option =
      app.add_option("--crane", crane_id, "crane of the plant this service serves (default: the first)");
  std::string crane_ids;
  if (hosts_cranes) {
    app.add_option("--cranes", crane_ids,
                   "cranes of the plant this process serves, one loop each: ID,ID,... or all")
        ->excludes(crane_option);
  }
  std::string metrics_address;
  const CLI::Option* metrics_option = app.add_option(
      "--metrics", metrics_address,
      "serve Prometheus metrics at http://ADDR:PORT/metrics (ADDR an IPv4 address; :PORT is 127.0.0.1)");
  std::string log_level = "info";
  app.add_option("--log-level", log_level,
                 "lowest level logged: trace, debug, info (default), warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  bool log_json = false;
  app.add_flag("--log-json", log_json,
               "log one JSON object per line (keys ts, level, service, crane, job, msg)");
  configure_logging({service_name});  // a bad argument is reported in this service's name
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help: the usage, on stdout
    dds::LogLine(Level::kError) << e.what() << " (--help lists the options)";
    return 2;
  }
  configure_logging({service_name, level_from_name(log_level).value_or(Level::kInfo), log_json});
  std::optional<MetricsEndpoint> metrics_endpoint;
  if (metrics_option->count() > 0) {
    auto endpoint = parse_metrics_endpoint(metrics_address);
    if (!endpoint) {
      dds::LogLine(Level::kError) << "--metrics " << endpoint.error().message;
      return 2;
    }
    metrics_endpoint = *endpoint;
  }

  auto config = config::load_plant_config(config_path);
  if (!config) {
    dds::LogLine(Level::kError) << config.error().message;
    return 2;
  }

  if (!crane_id.empty()) {
    config = config::select_crane(std::move(config).value(), crane_id);
    if (!config) {
      dds::LogLine(Level::kError) << "--crane: " << config.error().message;
      return 2;
    }
  }
  if (!crane_ids.empty()) {
    config = config::select_cranes(std::move(config).value(), crane_ids);
    if (!config) {
      dds::LogLine(Level::kError) << "--cranes: " << config.error().message;
      return 2;
    }
  }

  // The DDS settings are configuration too ($CRANE_DOMAIN_ID, dds.profile_file): exit 2.
  if (auto dds = resolve_dds_settings(*config); !dds) {
    dds::LogLine(Level::kError) << dds.error().message;
    return 2;
  }

  // Before the node, which takes its metrics at construction; destroyed after it.
  std::unique_ptr<MetricsServer> metrics_server;
  if (metrics_endpoint) {
    auto started = MetricsServer::start(*metrics_endpoint);
    if (!started) {
      dds::LogLine(Level::kError) << "--metrics: " << started.error().message;
      return 2;
    }
    metrics_server = std::move(started).value();
    dds::LogLine() << "metrics at http://" << metrics_server->address() << ":" << metrics_server->port()
                   << "/metrics";
  }

  asio::io_context io;
  std::unique_ptr<Node> node;
  try {
    auto made = make_node(io, *config);
    if (!made) {
      dds::LogLine(Level::kError) << made.error().message;
      return 1;
    }
    node = std::move(made).value();
  } catch (const std::runtime_error& e) {
    // A DDS entity that could not be created (dds::Writer / dds::Reader / Participant::topic
    // throw at this process boundary), or a job store that cannot be opened.
    dds::LogLine(Level::kError) << "start-up failed: " << e.what();
    return 1;
  }

  // Liveness for health checks: rewritten once a second from the io_context thread once the node
  // is up, so the file goes stale when the service stops or its event loop hangs; removed on stop.
  asio::steady_timer health_timer(io);
  std::function<bool()> touch_health = [&] {
    const bool written = static_cast<bool>(std::ofstream(health_file, std::ios::trunc) << "ok\n");
    health_timer.expires_after(std::chrono::seconds(1));
    health_timer.async_wait([&](const std::error_code& ec) {
      if (!ec) touch_health();
    });
    return written;
  };
  if (!health_file.empty() && !touch_health()) {
    dds::LogLine(Level::kError) << "--health-file: cannot write '" << health_file << "'";
    return 2;
  }

  // Stop: let the node wind down (bounded), then leave the event loop.
  asio::steady_timer stop_timer(io);
  const auto stop_deadline = std::make_shared<std::chrono::steady_clock::time_point>();
  std::function<void()> poll_stop = [&] {
    if (node->shutdown_complete() || std::chrono::steady_clock::now() >= *stop_deadline) {
      if (!node->shutdown_complete()) {
        dds::LogLine(Level::kWarn) << "shutdown not complete after " << kShutdownBoundS
                                   << " s, stopping anyway";
      }
      health_timer.cancel();
      io.stop();
      return;
    }
    stop_timer.expires_after(std::chrono::milliseconds(10));
    stop_timer.async_wait([&](const std::error_code& ec) {
      if (!ec) poll_stop();
    });
  };
  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](const std::error_code& ec, int signal) {
    if (ec) return;
    dds::LogLine() << "signal " << signal << ", stopping";
    *stop_deadline = std::chrono::steady_clock::now() +
                     std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>(kShutdownBoundS));
    node->shutdown();
    poll_stop();
  });
  dds::LogLine() << "running (config " << config_path << ")";
  try {
    io.run();
  } catch (const std::exception& e) {
    // Nothing is meant to throw out of an event handler (samples are validated, writes return
    // errors): one that does is a defect. The process boundary reports it and exits 1 so that a
    // supervisor restarts the service, instead of dying without a word.
    dds::LogLine(Level::kError) << "fatal: " << e.what();
    node.reset();
    return 1;
  }
  node.reset();
  if (std::error_code ignored; !health_file.empty()) std::filesystem::remove(health_file, ignored);
  dds::LogLine() << "stopped";
  return 0;
}

}  // namespace crane::dds
