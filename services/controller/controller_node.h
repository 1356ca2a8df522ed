#pragma once
// Controller node: the DDS adapter of one crane's controller core (crane::control::ControllerCore,
// common/include/crane/control/controller_core.h, where the modes, stops and checks live). It
// steps the core at controller.rate_hz on an Asio steady timer from the newest telemetry and
// turns its output into samples.
//
// In:  crane/telemetry (own crane; already validated by dds::Reader), crane/execute (a plan for
//      this crane, accepted only from the writer of its live supervising dispatcher: the
//      participant whose crane/dispatcher_status heartbeat it hears; the trajectory is rebuilt
//      from the plan's parameters and checked by the core), crane/stop_command (cancel, emergency
//      stop of this crane or of all cranes, reset of this crane), crane/dispatcher_status
//      (supervision).
// Out: crane/actuator_command every tick, crane/controller_status on every state change and at
//      20 Hz while busy, 5 Hz otherwise.
// Threads: the DDS callbacks only store the newest sample or post to the event loop; nothing is
//      logged under a lock.
// Metrics (with --metrics), label crane: crane_control_tick_lateness_seconds (histogram: how long
//      after its scheduled time each tick ran), crane_tracking_error_meters (the core's trolley
//      tracking error of the last tick: reference minus position), crane_swing_radians (the
//      newest measured swing angle).

#include <asio/steady_timer.hpp>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "crane/config/plant_config.h"
#include "crane/control/controller_core.h"
#include "crane_dds/cranePubSubTypes.h"
#include "crane_dds/metrics.h"
#include "crane_dds/participant.h"
#include "crane_dds/service.h"

namespace crane::services {

class ControllerNode : public dds::Node {
 public:
  static Expected<std::unique_ptr<dds::Node>> create(asio::io_context& io, const config::PlantConfig& config);
  ControllerNode(asio::io_context& io, const config::PlantConfig& config,
                 std::unique_ptr<dds::Participant> participant);
  ~ControllerNode() override;

  /// SIGTERM / SIGINT: a running move is stopped swing-free, and the service exits once nothing
  /// moves under its command (bounded by dds::kShutdownBoundS).
  void shutdown() override { core_.shutdown(); }
  bool shutdown_complete() const override { return core_.quiescent(); }

 private:
  using Handle = eprosima::fastrtps::rtps::InstanceHandle_t;
  void on_execute(const crane_dds::Plan& plan, const Handle& writer);
  void on_stop(const crane_dds::StopCommand& stop);
  /// Hands the waiting plan to the core once its writer is the live supervisor, or drops it.
  void check_waiting_plan();
  void schedule();
  void tick();
  void publish(const control::Status& status);
  void log(const std::string& line) const;

  asio::io_context& io_;
  config::PlantConfig config_;
  control::ControllerCore core_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<crane_dds::ActuatorCommandPubSubType>> commands_;
  std::unique_ptr<dds::Writer<crane_dds::ControllerStatusPubSubType>> status_;
  std::unique_ptr<dds::Reader<crane_dds::TelemetryPubSubType>> telemetry_;
  std::unique_ptr<dds::Reader<crane_dds::PlanPubSubType>> execute_;
  std::unique_ptr<dds::Reader<crane_dds::StopCommandPubSubType>> stops_;
  std::unique_ptr<dds::Reader<crane_dds::DispatcherStatusPubSubType>> dispatcher_;
  asio::steady_timer timer_;
  std::chrono::steady_clock::time_point next_tick_;
  std::chrono::steady_clock::duration period_;

  mutable std::mutex mutex_;                   // guards the three below (written on DDS threads)
  std::optional<control::Measurement> latest_;  // newest telemetry of this crane
  double supervisor_heard_s_ = -1.0;           // mono_s() of the newest dispatcher heartbeat
  eprosima::fastrtps::rtps::GuidPrefix_t supervisor_;  // participant of that heartbeat's writer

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

}  // namespace crane::services
