#pragma once
// Controller node: the DDS adapter of the controller cores (crane::control::ControllerCore,
// common/include/crane/control/controller_core.h, where the modes, stops and checks live) of the
// cranes the process hosts (`--crane ID`, `--cranes ID,ID,...|all`; PlantConfig::hosted), one
// ControlledCrane each. Each steps its own core at controller.rate_hz on its own Asio steady
// timer from its crane's newest telemetry and turns the core's output into samples. One
// participant serves them all: one writer and one reader per topic; a sample is handed to its
// crane by crane id, so a fault, an e-stop or stale telemetry on one crane touches only that one.
//
// In:  crane/telemetry (hosted cranes; already validated by dds::Reader), crane/execute (a plan
//      for a hosted crane, accepted only from the writer of its live supervising dispatcher: the
//      participant whose crane/dispatcher_status heartbeat it hears; the trajectory is rebuilt
//      from the plan's parameters and checked by the core), crane/stop_command (cancel, emergency
//      stop of one crane or of all cranes), crane/reset_command (reset of one crane; who asked
//      is logged as a safety event), crane/dispatcher_status (supervision, shared by the cranes
//      of the process, and its list of emergency-stopped cranes: a listed crane brakes and
//      latches even if its controller never read the stop command).
// Out: crane/actuator_command every tick, crane/controller_status on every state change and at
//      20 Hz while busy, 5 Hz otherwise.
// Threads: the DDS callbacks only store the newest sample or post to the event loop; nothing is
//      logged under a lock.
// Metrics (with --metrics), label crane: crane_control_tick_lateness_seconds (histogram: how long
//      after its scheduled time each tick ran), crane_tracking_error_meters (the core's trolley
//      tracking error of the last tick: reference minus position), crane_swing_radians (the
//      newest measured swing angle).

#include <algorithm>
#include <asio/steady_timer.hpp>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane/control/controller_core.h"
#include "crane_dds/cranePubSubTypes.h"
#include "crane/dds/metrics.h"
#include "crane/dds/participant.h"
#include "crane/dds/service.h"

namespace crane::services {

/// Who supervises the cranes of a controller process: the newest dispatcher heartbeat, and the
/// cranes it lists as emergency-stopped.
class Supervision {
 public:
  using Prefix = eprosima::fastrtps::rtps::GuidPrefix_t;
  void heard(const Prefix& writer, double now_s, std::vector<std::string> latched) {
    std::lock_guard lock(mutex_);
    heard_s_ = now_s;
    supervisor_ = writer;
    latched_ = std::move(latched);
  }
  /// mono_s() of the newest heartbeat (-1 before any) and the participant that sent it.
  std::pair<double, Prefix> latest() const {
    std::lock_guard lock(mutex_);
    return {heard_s_, supervisor_};
  }
  /// mono_s() of the newest heartbeat and whether it lists `crane_id` as emergency-stopped.
  std::pair<double, bool> listing(std::string_view crane_id) const {
    std::lock_guard lock(mutex_);
    return {heard_s_, std::find(latched_.begin(), latched_.end(), crane_id) != latched_.end()};
  }

 private:
  mutable std::mutex mutex_;
  double heard_s_ = -1.0;
  Prefix supervisor_;
  std::vector<std::string> latched_;  ///< at most 64 ids (validated)
};

/// One crane's control loop in a controller process.
class ControlledCrane {
 public:
  using Handle = eprosima::fastrtps::rtps::InstanceHandle_t;
  using CommandWriter = dds::Writer<crane_dds::ActuatorCommandPubSubType>;
  using StatusWriter = dds::Writer<crane_dds::ControllerStatusPubSubType>;

  /// `config.crane` is the crane controlled. The writers and `supervision` outlive the crane.
  ControlledCrane(asio::io_context& io, const config::PlantConfig& config, CommandWriter& commands,
                  StatusWriter& status, const Supervision& supervision);

  /// Newest telemetry of this crane (DDS thread).
  void on_telemetry(const crane_dds::Telemetry& t);
  /// A plan for this crane and the handle of its writer (DDS thread; posted to the loop).
  void on_execute(const crane_dds::Plan& plan, const Handle& writer);
  /// A stop command that names this crane or every crane (DDS thread; posted to the loop).
  void on_stop(const crane_dds::StopCommand& stop);
  /// A reset of this crane's emergency-stop latch (DDS thread; posted to the loop).
  void on_reset(const crane_dds::ResetCommand& reset);

  void shutdown() { core_.shutdown(); }
  bool quiescent() const { return core_.quiescent(); }

 private:
  void execute(const crane_dds::Plan& plan, const Handle& writer);
  void stop(const crane_dds::StopCommand& stop);
  /// Hands the waiting plan to the core once its writer is the live supervisor, or drops it.
  void check_waiting_plan();
  void schedule();
  void tick();
  void publish(const control::Status& status);
  /// A line of this crane's log at the level of `severity` (dds::level_of).
  void log(Severity severity, const std::string& line) const;

  asio::io_context& io_;
  const config::PlantConfig config_;
  control::ControllerCore core_;
  CommandWriter& commands_;
  StatusWriter& status_;
  const Supervision& supervision_;
  asio::steady_timer timer_;
  std::chrono::steady_clock::time_point next_tick_;
  std::chrono::steady_clock::duration period_;

  mutable std::mutex mutex_;                    // guards latest_ (written on a DDS thread)
  std::optional<control::Measurement> latest_;  // newest telemetry of this crane

  std::uint64_t command_number_ = 0;
  std::uint32_t late_ticks_ = 0;
  double last_status_s_ = 0.0;
  std::uint64_t foreign_plans_ = 0;
  /// A plan waits this long for its writer's heartbeat [s].
  static constexpr double kSupervisorWaitS = 1.0;
  struct WaitingPlan {
    crane_dds::Plan plan;
    eprosima::fastrtps::rtps::GuidPrefix_t writer;
    double deadline_s = 0.0;
  };
  std::optional<WaitingPlan> waiting_plan_;  // the newest plan not yet from a heard supervisor

  dds::Histogram tick_lateness_;
  dds::Gauge tracking_error_, swing_;
};

class ControllerNode : public dds::Node {
 public:
  static Expected<std::unique_ptr<dds::Node>> create(asio::io_context& io, const config::PlantConfig& config);
  ControllerNode(asio::io_context& io, const config::PlantConfig& config,
                 std::unique_ptr<dds::Participant> participant);
  ~ControllerNode() override;

  /// SIGTERM / SIGINT: every running move is stopped swing-free, and the service exits once
  /// nothing moves under its command (bounded by dds::kShutdownBoundS).
  void shutdown() override;
  bool shutdown_complete() const override;

 private:
  using Handle = ControlledCrane::Handle;
  /// The hosted crane with this id, or nullptr.
  ControlledCrane* crane(std::string_view id) const;

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<ControlledCrane::CommandWriter> commands_;
  std::unique_ptr<ControlledCrane::StatusWriter> status_;
  Supervision supervision_;
  std::vector<std::unique_ptr<ControlledCrane>> cranes_;
  std::map<std::string, ControlledCrane*, std::less<>> by_id_;  // fixed once constructed
  std::unique_ptr<dds::Reader<crane_dds::TelemetryPubSubType>> telemetry_;
  std::unique_ptr<dds::Reader<crane_dds::PlanPubSubType>> execute_;
  std::unique_ptr<dds::Reader<crane_dds::StopCommandPubSubType>> stops_;
  std::unique_ptr<dds::Reader<crane_dds::ResetCommandPubSubType>> resets_;
  std::unique_ptr<dds::Reader<crane_dds::DispatcherStatusPubSubType>> dispatcher_;
};

}  // namespace crane::services
