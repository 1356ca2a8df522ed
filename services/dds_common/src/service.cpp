#include "crane_dds/service.h"

#include <CLI/CLI.hpp>
#include <asio/signal_set.hpp>
#include <csignal>
#include <iostream>

#include "crane_dds/participant.h"

namespace crane::dds {

int service_main(int argc, char** argv, const std::string& service_name, const NodeFactory& make_node) {
  CLI::App app{"crane " + service_name + " service"};
  std::string config_path;
  app.add_option("--config", config_path, "plant configuration (YAML)")->required()->check(CLI::ExistingFile);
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

  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](const std::error_code& ec, int signal) {
    if (ec) return;
    std::cerr << "crane-" << service_name << ": signal " << signal << ", stopping\n";
    node->shutdown();
    io.stop();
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
  std::cerr << "crane-" << service_name << ": stopped\n";
  return 0;
}

}  // namespace crane::dds
