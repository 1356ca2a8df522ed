#pragma once
// Controller node: tracks the plan of the job being executed with crane::control::PdController
// (PD + optional feedforward) at controller.rate_hz on an Asio steady timer, from the latest
// telemetry, and sends the trolley force and the hoist set-point to the crane.
//
// In:  crane/execute (a feasible Plan for this crane: the move to run now; the trajectory is
//      rebuilt exactly from its parameters with crane::plan::make_trajectory),
//      crane/telemetry (own crane), crane/stop_command (cancel of the running job, or emergency
//      stop of this crane).
// Out: crane/actuator_command every tick (zero trolley force while telemetry is stale: FAULT), crane/controller_status on every state change, at 20 Hz
//      while busy and at 2 Hz while idle.
// States: IDLE (hold the trolley where the last move ended) -> TRACKING (t < planned end) ->
//      SETTLING (hold the target for controller.settle_s) -> DONE -> IDLE; on a stop:
//      STOPPING (a swing-free deceleration on cancel, an immediate one on emergency stop; see
//      Stop) -> STOPPED -> IDLE; telemetry stale for controller.telemetry_timeout_s (DDS
//      requested deadline on crane/telemetry, and the age of the newest sample): FAULT (zero
//      force, move abandoned) -> IDLE when telemetry returns.
// Supervision: the dispatcher's heartbeat (crane/dispatcher_status, 10 Hz). When none has come
//      for controller.supervision_timeout_s during a move (dispatcher gone, or the link to the
//      control host cut), controller.on_supervision_loss decides: "finish" runs the
//      planned move to its end (it is swing-free and was validated), "stop" stops it swing-free
//      as for a cancel. Either way the status's last_job_* fields tell the dispatcher, once in
//      contact again, what became of the move.

#include <asio/steady_timer.hpp>
#include <atomic>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>

#include "crane/config/plant_config.h"
#include "crane/control/pd_controller.h"
#include "crane/plan/trajectory.h"
#include "crane_dds/cranePubSubTypes.h"
#include "crane_dds/participant.h"
#include "crane_dds/service.h"

namespace crane::services {

class ControllerNode : public dds::Node {
 public:
  static Expected<std::unique_ptr<dds::Node>> create(asio::io_context& io, const config::PlantConfig& config);
  ControllerNode(asio::io_context& io, const config::PlantConfig& config,
                 std::unique_ptr<dds::Participant> participant);
  ~ControllerNode() override;

  /// SIGTERM / SIGINT: a running move is stopped swing-free (as for a cancel, without the hold),
  /// and the service exits once the trolley is at rest (bounded by dds::kShutdownBoundS).
  void shutdown() override;
  bool shutdown_complete() const override;

  /// Peak trolley deceleration of an emergency stop [m/s²].
  static constexpr double kStopDecelMps2 = 0.5;
  /// Time held after a stop ramp before the stop is reported complete [s].
  static constexpr double kStopHoldS = 0.5;
  /// Idle hold with sway damping: the reference trolley acceleration is
  /// c·θ̇ − ω²·(x_ref − x_hold) − 2ω·ẋ_ref, with c = 2ζ·√(g·L). From L·θ̈ + ẍ + g·θ = 0 (small
  /// swing, fixed cable) that is θ̈ + (c/L)·θ̇ + (g/L)·θ = 0: a swing left by an emergency stop,
  /// a brake or a fault dies out with damping ratio ζ, while the reference drifts back to the
  /// hold point at the much slower ω, within the rail. Without it nothing but the air would damp
  /// a payload swinging under a trolley held still, and the next job would wait for a crane that
  /// never comes to rest.
  static constexpr double kHoldDampingRatio = 0.5;
  static constexpr double kHoldReturnRadps = 0.7;
  /// Largest reference acceleration of the idle hold [m/s²].
  static constexpr double kHoldAccelMaxMps2 = 0.5;

 private:
  struct Move {
    std::string job_id;
    plan::Trajectory trajectory;
    double start_s = 0.0;  // crane clock
  };
  /// The reference after a stop. A cancel stops swing-free: the plan runs on to the end of its
  /// acceleration (if still accelerating) and then goes straight into its own deceleration, its
  /// cruise cut short, so the payload arrives at rest without swing. An emergency stop
  /// decelerates at once from the current reference speed, the speed falling as a half cosine
  /// (peak deceleration kStopDecelMps2); the payload may swing.
  struct Stop {
    double start_s = 0.0;  // crane-clock time of the stop command
    double end_s = 0.0;    // crane-clock time the reference is at rest
    // swing-free cancel
    std::optional<plan::Trajectory> trajectory;
    double move_start_s = 0.0;  // crane-clock time of the move's t = 0
    double cut_s = 0.0;         // move time where the deceleration starts
    double shift_m = 0.0;       // cruise distance skipped
    // emergency ramp
    double x0_m = 0.0, v0_mps = 0.0, ramp_s = 0.0, cable_m = 0.0;
    plan::TrajectorySample at(double now) const;
  };

  void on_execute(const crane_dds::Plan& plan);
  void on_stop(const crane_dds::StopCommand& stop);
  void schedule();
  void tick();
  void begin_stop(double now, bool emergency);
  /// Telemetry went stale (deadline missed or no sample for controller.telemetry_timeout_s).
  void enter_fault(double now);
  void set_state(crane_dds::ControllerState state, double now);
  /// The move of job_id_ ended (DONE, STOPPED or abandoned in FAULT) at trolley position x_m.
  void end_move(crane_dds::MoveEnd end, double x_m);
  /// Follows the dispatcher's heartbeat (called every tick; `on_time`: this tick was not late).
  void check_supervision(double now, bool on_time);
  void publish_status(double now);

  asio::io_context& io_;
  config::PlantConfig config_;
  control::PdController pd_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<crane_dds::ActuatorCommandPubSubType>> commands_;
  std::unique_ptr<dds::Writer<crane_dds::ControllerStatusPubSubType>> status_;
  std::unique_ptr<dds::Reader<crane_dds::TelemetryPubSubType>> telemetry_;
  std::unique_ptr<dds::Reader<crane_dds::PlanPubSubType>> execute_;
  std::unique_ptr<dds::Reader<crane_dds::StopCommandPubSubType>> stops_;
  std::unique_ptr<dds::Reader<crane_dds::DispatcherStatusPubSubType>> dispatcher_;
  std::atomic<double> last_dispatcher_s_{0.0};  // mono_s() of the newest dispatcher heartbeat
  asio::steady_timer timer_;
  std::chrono::steady_clock::time_point next_tick_;
  std::chrono::steady_clock::duration period_;

  std::mutex telemetry_mutex_;
  std::optional<crane_dds::Telemetry> latest_;  // guarded
  double latest_received_s_ = 0.0;              // guarded

  crane_dds::ControllerState state_ = crane_dds::CONTROLLER_IDLE;
  std::string job_id_;  // job of the current or last move
  std::optional<Move> move_;
  std::optional<Stop> stop_;
  std::optional<crane_dds::Plan> deferred_;  // plan received before the first telemetry
  std::set<std::string> finished_jobs_;  // never run a job twice
  /// Crane time [s]: the newest telemetry time_s extrapolated by the sample's age (now is
  /// mono_s()), never going backwards. Move and stop times are on this clock.
  double crane_clock(double now);
  double crane_now_s_ = 0.0;
  double last_sample_time_s_ = 0.0;  // guarded by telemetry_mutex_
  /// The idle hold's reference for this tick (sway damping, see kHoldDampingRatio).
  plan::TrajectorySample hold_reference(const crane_dds::Telemetry& t, double clock);
  void reset_hold_reference();
  bool holding_ = false;                 // hold point known (first telemetry seen)
  double hold_ref_x_m_ = 0.0, hold_ref_v_mps_ = 0.0, hold_ref_clock_s_ = -1.0;  // idle hold reference
  double hold_x_m_ = 0.0, hold_cable_m_ = 0.0;
  double move_time_s_ = 0.0, tracking_error_m_ = 0.0, max_tracking_error_m_ = 0.0;
  double last_status_s_ = 0.0;
  std::uint64_t command_number_ = 0;
  bool shutting_down_ = false;
  double fault_cable_m_ = 0.0;  // hoist set-point held while in FAULT
  std::uint32_t late_ticks_ = 0;
  /// Start of the last control tick (mono_s()). A gap longer than late_gap_s() means this
  /// process was not scheduled: stale telemetry then says nothing about the link.
  double last_tick_s_ = 0.0;
  double late_gap_s() const { return config_.controller.telemetry_timeout_s / 4.0; }

  bool supervised_ = false;  // a dispatcher's crane/execute writer is alive
  double max_swing_rad_ = 0.0, residual_swing_rad_ = 0.0;  // of the current / last move
  std::string last_job_id_;
  crane_dds::MoveEnd last_job_end_ = crane_dds::MOVE_END_NONE;
  double last_job_end_position_m_ = 0.0;
};

}  // namespace crane::services
