#include "crane_dds/service.h"

#include <CLI/CLI.hpp>
#include <asio/signal_set.hpp>
#include <asio/steady_timer.hpp>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "crane_dds/participant.h"

namespace crane::dds {

int service_main(int argc, char** argv, const std::string& service_name, const NodeFactory& make_node) {
  CLI::App app{"crane " + service_name + " service"};
  std::string config_path;
  app.add_option("--config", config_path, "plant configuration (YAML)")->required()->check(CLI::ExistingFile);
  std::string health_file;
  app.add_option("--health-file", health_file,
                 "rewrite this file every second while running (container health checks test its age)");
  std::string crane_id;
  app.add_option("--crane", crane_id, "crane of the plant this service serves (default: the first)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  auto config = config::load_plant_config(config_path);
  if (!config) {
    std::cerr << "crane-" << service_name << ": " << config.error().message << "\n";
    return 2;
  }

  if (!crane_id.empty()) {
    config = config::select_crane(std::move(config).value(), crane_id);
    if (!config) {
      std::cerr << "crane-" << service_name << ": --crane: " << config.error().message << "\n";
      return 2;
    }
  }

  // The DDS settings are configuration too ($CRANE_DOMAIN_ID, dds.profile_file): exit 2.
  if (auto dds = resolve_dds_settings(*config); !dds) {
    std::cerr << "crane-" << service_name << ": " << dds.error().message << "\n";
    return 2;
  }

  asio::io_context io;
  std::unique_ptr<Node> node;
  try {
    auto made = make_node(io, *config);
    if (!made) {
      std::cerr << "crane-" << service_name << ": " << made.error().message << "\n";
      return 1;
    }
    node = std::move(made).value();
  } catch (const std::exception& e) {
    std::cerr << "crane-" << service_name << ": start-up failed: " << e.what() << "\n";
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
    std::cerr << "crane-" << service_name << ": --health-file: cannot write '" << health_file << "'\n";
    return 2;
  }

  // Stop: let the node wind down (bounded), then leave the event loop.
  asio::steady_timer stop_timer(io);
  const auto stop_deadline = std::make_shared<std::chrono::steady_clock::time_point>();
  std::function<void()> poll_stop = [&] {
    if (node->shutdown_complete() || std::chrono::steady_clock::now() >= *stop_deadline) {
      if (!node->shutdown_complete()) {
        std::cerr << "crane-" << service_name << ": shutdown not complete after " << kShutdownBoundS
                  << " s, stopping anyway\n";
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
    std::cerr << "crane-" << service_name << ": signal " << signal << ", stopping\n";
    *stop_deadline = std::chrono::steady_clock::now() +
                     std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>(kShutdownBoundS));
    node->shutdown();
    poll_stop();
  });
  std::cerr << "crane-" << service_name << ": running (config " << config_path << ")\n";
  try {
    io.run();
  } catch (const std::exception& e) {
    std::cerr << "crane-" << service_name << ": fatal: " << e.what() << "\n";
    node.reset();
    return 1;
  }
  node.reset();
  if (std::error_code ignored; !health_file.empty()) std::filesystem::remove(health_file, ignored);
  std::cerr << "crane-" << service_name << ": stopped\n";
  return 0;
}

}  // namespace crane::dds
