#pragma once
// Simulator node: the crane in real time. Integrates crane::sim::CraneSimulator from the latest
// ActuatorCommand (trolley force held, hoist set-point extrapolated to second order since it
// arrived) on an Asio steady timer at simulator.telemetry_rate_hz, and publishes a Telemetry
// sample every tick. When commands stop for simulator.command_timeout_s (or never came), the
// drive brake holds the trolley and the hoist; a fresh command releases it. The command reader
// requests that deadline from DDS (the controller's writer offers it), so a missed deadline
// brakes at once; the age of the newest command is checked on every tick as well. A command with
// brake = true holds the trolley and the hoist at its current length (its force and set-point
// are ignored).
//
// Commands are checked twice: dds::Reader drops a sample that fails dds::validate() (not finite,
// implausible for any crane), and on_command ignores one outside this crane's drive range
// (sim::drive_limits: |force| above 50 (M + m) g, a hoist set-point more than
// sim::kCableSlackM outside [crane.cable_min_m, crane.cable_max_m], a hoist speed above twice
// crane.hoist_speed_max_mps, a hoist acceleration above 10 g), logged rate-limited. An ignored
// command does not refresh the command age: the crane brakes after command_timeout_s exactly as
// when commands are lost.
//
// Limit switches, as on a real crane: rail end stops at rail_min_m - end_stop_overtravel_m and
// rail_max_m + end_stop_overtravel_m (only when both rail ends are finite) and the hoist's range
// (the cable range widened by sim::kCableSlackM). At an end stop the trolley is stopped, the drive
// towards that end cut and the brake on until a force inward drives it back (see
// sim::CraneSimulator); telemetry then reports end_stop = +1 / -1 and braked = true.
//
// In:  crane/actuator_command (own crane id only).  Out: crane/telemetry.
// State: the simulated crane, the latest accepted command and when it arrived.
// Metrics (with --metrics): crane_telemetry_samples_total{crane} (telemetry samples published).

#include <asio/steady_timer.hpp>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>

#include "crane/config/plant_config.h"
#include "crane/sim/crane_dynamics.h"
#include "crane_dds/cranePubSubTypes.h"
#include "crane_dds/metrics.h"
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
  const sim::DriveLimits drive_limits_;
  std::atomic<std::uint64_t> ignored_commands_{0};  // out of this crane's range (on_command)
  double applied_force_n_ = 0.0;
  int end_stop_ = 0;                 // sim_.end_stop() at the last tick
  std::uint64_t end_stop_hits_ = 0;  // arrivals at an end stop (for the log)
  std::uint64_t sample_number_ = 0;
  dds::Counter telemetry_samples_;
};

}  // namespace crane::services
