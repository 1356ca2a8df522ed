#pragma once
// Simulator node: the cranes in real time, one SimulatedCrane per crane the process hosts
// (`--crane ID`, `--cranes ID,ID,...|all`; PlantConfig::hosted), each on its own timer, clock and
// state. One participant serves them all: one telemetry writer, one monitor writer and one
// command reader, which hands each command to its crane by crane id (a command for a crane not
// hosted here is ignored). What follows holds for each crane.
//
// A SimulatedCrane is the crane in real time: sim::CraneDrive (crane/sim/crane_drive.h, the one
// model of how the crane obeys a command, also run by `cranectl simulate`) advanced under the
// latest accepted ActuatorCommand on an Asio steady timer at simulator.telemetry_rate_hz; it
// publishes a Telemetry sample every tick, and every simulator.monitor_every()-th of them on
// crane/telemetry_monitor. The drive, configured from the plant file (crane.limits,
// crane.end_stop_overtravel_m, simulator.command_timeout_s, simulator.step_s): a command ages on
// the crane's clock and brakes the crane after simulator.command_timeout_s (or when none came);
// a command with brake = true holds trolley and hoist; the hoist set-point is extrapolated to
// second order since the command arrived; rail end stops at rail_min_m - end_stop_overtravel_m
// and rail_max_m + end_stop_overtravel_m (only when both rail ends are finite) and the hoist's
// range; telemetry reports end_stop = +1 / -1 and braked = true at an end stop. What brakes is
// the age of the newest command, checked on every tick on the crane's clock. The command reader
// also requests that deadline from DDS (the controller's writer offers it), which only decides
// matching: no hook acts on a missed deadline.
//
// Commands are checked twice: dds::Reader drops a sample that fails dds::validate() (not finite,
// implausible for any crane), and on_command ignores one outside this crane's drive range
// (sim::CraneDrive::problem), logged rate-limited; an ignored command does not refresh the
// command age.
//
// In:  crane/actuator_command (hosted cranes only).  Out: crane/telemetry, crane/telemetry_monitor.
// State: the simulated crane, the latest accepted command and when it arrived.
// Metrics (with --metrics): crane_telemetry_samples_total{crane} (telemetry samples published).

#include <asio/steady_timer.hpp>
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane/sim/crane_drive.h"
#include "crane_dds/cranePubSubTypes.h"
#include "crane/dds/metrics.h"
#include "crane/dds/participant.h"
#include "crane/dds/service.h"

namespace crane::services {

/// One simulated crane of a simulator process.
class SimulatedCrane {
 public:
  /// Longest simulated interval per tick [s] (see tick()).
  static constexpr double kMaxTickS = 0.01;
  using TelemetryWriter = dds::Writer<crane_dds::TelemetryPubSubType>;

  /// `config.crane` is the crane simulated. The writers outlive the crane.
  SimulatedCrane(asio::io_context& io, const config::PlantConfig& config, TelemetryWriter& telemetry,
                 TelemetryWriter& monitor);
  /// A command for this crane (called on a DDS thread; the sample has passed dds::validate()).
  void on_command(const crane_dds::ActuatorCommand& command);
  /// A load attached to or released from this crane's hook (crane/load_handling; a DDS thread):
  /// from the next tick the simulated hook carries the load (the plant's `simulator:` payload
  /// and pendulum offset) or the hook alone (crane.hook).
  void on_load_handling(const crane_dds::LoadHandling& confirmation);

 private:
  void schedule();
  void tick();

  const config::PlantConfig config_;
  TelemetryWriter& telemetry_;
  TelemetryWriter& monitor_;
  asio::steady_timer timer_;
  std::chrono::steady_clock::time_point next_tick_;
  std::chrono::steady_clock::duration period_;
  sim::CraneDrive drive_;  // advanced on the timer; its settings (read by on_command) are fixed
  asio::io_context& io_;   // the timer's: load changes are posted to it
  std::mutex command_mutex_;
  // The newest accepted command, received_s on dds::mono_s(); guarded by command_mutex_ (written
  // on a DDS thread).
  std::optional<sim::ReceivedCommand> command_;
  double crane_time_s_ = 0.0;  // drive_.time_s() after the last tick, guarded by command_mutex_
  double last_tick_s_ = 0.0;
  std::atomic<std::uint64_t> ignored_commands_{0};  // out of this crane's range (on_command)
  std::uint64_t end_stop_hits_ = 0;  // arrivals at an end stop (for the log)
  std::uint64_t sample_number_ = 0;
  const int monitor_every_;
  dds::Counter telemetry_samples_;
};

class SimulatorNode : public dds::Node {
 public:
  static Expected<std::unique_ptr<dds::Node>> create(asio::io_context& io, const config::PlantConfig& config);
  SimulatorNode(asio::io_context& io, const config::PlantConfig& config,
                std::unique_ptr<dds::Participant> participant);
  ~SimulatorNode() override {  // no callback into a half-destroyed node
    loads_.reset();
    commands_.reset();
  }

 private:
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<SimulatedCrane::TelemetryWriter> telemetry_;
  std::unique_ptr<SimulatedCrane::TelemetryWriter> monitor_;
  std::vector<std::unique_ptr<SimulatedCrane>> cranes_;
  std::map<std::string, SimulatedCrane*, std::less<>> by_id_;  // fixed once constructed
  std::unique_ptr<dds::Reader<crane_dds::ActuatorCommandPubSubType>> commands_;
  std::unique_ptr<dds::Reader<crane_dds::LoadHandlingPubSubType>> loads_;
};

}  // namespace crane::services
