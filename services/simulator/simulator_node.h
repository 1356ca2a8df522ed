#pragma once
// Simulator node: the crane in real time. Integrates crane::sim::CraneSimulator from the latest
// ActuatorCommand (trolley force held, hoist set-point extrapolated to second order since it
// arrived) on an Asio steady timer at simulator.telemetry_rate_hz, and publishes a Telemetry
// sample every tick. When commands stop for simulator.command_timeout_s (or never came), the
// drive brake holds the trolley and the hoist; a fresh command releases it. The command reader
// requests that deadline from DDS (the controller's writer offers it), so a missed deadline
// brakes at once; the age of the newest command is checked on every tick as well.
//
// In:  crane/actuator_command (own crane id only).  Out: crane/telemetry.
// State: the simulated crane, the latest command and when it arrived.

#include <asio/steady_timer.hpp>
#include <memory>
#include <mutex>
#include <optional>

#include "crane/config/plant_config.h"
#include "crane/sim/crane_dynamics.h"
#include "crane_dds/cranePubSubTypes.h"
#include "crane_dds/participant.h"
#include "crane_dds/service.h"

namespace crane::services {

class SimulatorNode : public dds::Node {
 public:
  /// Longest simulated interval per tick [s] (see tick()).
  static constexpr double kMaxTickS = 0.01;

  static Expected<std::unique_ptr<dds::Node>> create(asio::io_context& io, const config::PlantConfig& config);
  SimulatorNode(asio::io_context& io, const config::PlantConfig& config,
                std::unique_ptr<dds::Participant> participant);
  ~SimulatorNode() override { commands_.reset(); }  // no callback into a half-destroyed node

 private:
  struct Command {
    crane_dds::ActuatorCommand sample;
    double received_s = 0.0;        // monotonic
    double received_crane_s = 0.0;  // the simulated crane's clock at arrival
  };
  void on_command(const crane_dds::ActuatorCommand& command);
  void schedule();
  void tick();

  [[maybe_unused]] asio::io_context& io_;  // the loop this node runs on (timer_ is bound to it)
  config::PlantConfig config_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<crane_dds::TelemetryPubSubType>> telemetry_;
  std::unique_ptr<dds::Reader<crane_dds::ActuatorCommandPubSubType>> commands_;
  asio::steady_timer timer_;
  std::chrono::steady_clock::time_point next_tick_;
  std::chrono::steady_clock::duration period_;
  sim::CraneSimulator sim_;
  std::mutex command_mutex_;
  std::optional<Command> command_;  // guarded by command_mutex_ (written on a DDS thread)
  double crane_time_s_ = 0.0;       // sim_.time_s() after the last tick, guarded by command_mutex_
  double last_tick_s_ = 0.0;
  double applied_force_n_ = 0.0;
  bool braked_ = false;
  std::uint64_t sample_number_ = 0;
};

}  // namespace crane::services
