#pragma once
// One crane of the plant as the dispatcher sees it (a lane): its queue of waiting jobs, the
// health of its components (the simulator's telemetry, the controller's reports, their
// liveliness), the measurements of the running move, its emergency-stop latch and a reset
// waiting for fresh telemetry. Free of DDS and of clocks: every call that depends on time gets
// it (monotonic seconds). DispatcherCore owns one Lane per crane and runs the job life cycle.

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane/dispatch/types.h"

namespace crane::dispatch {

/// A crane's emergency-stop latch at the dispatcher.
struct Latch {
  std::int64_t since_ns = 0;
  std::string by;                    ///< who (or what) set it
  double at_s = 0.0;                 ///< monotonic, when it was set (or restored)
  bool disagreement_logged = false;  ///< the controller's missing confirmation was logged
  bool controller_latched = false;   ///< the controller reported its emergency stop since
};

/// What the telemetry measured during the running move.
struct MoveMetrics {
  std::uint32_t samples = 0;
  double last_sample_s = 0.0, max_gap_s = 0.0;
  double max_swing = 0.0, residual_swing = 0.0, max_speed = 0.0;  ///< total swing; trolley speed
  double max_bridge_speed = 0.0;
  bool settling = false;  ///< the controller reported the settling phase
};

class Lane {
 public:
  /// `silent_after_s`: a component silent this long is missing (half of
  /// dispatcher.component_timeout_s: the simulator, controller and planner report several times
  /// in it, and the detection stays within the timeout).
  Lane(config::CraneConfig crane, double silent_after_s);

  const config::CraneConfig& crane() const { return crane_; }
  const std::string& id() const { return crane_.id; }

  // ---- queue: waiting jobs, by priority (higher first), then arrival order
  void enqueue(const std::string& job_id, std::int32_t priority, std::uint64_t order);
  /// Takes the first waiting job out ("" when none).
  std::string dequeue();
  void remove(const std::string& job_id);
  /// The waiting jobs in run order.
  std::vector<std::string> queued() const;
  std::size_t queue_size() const { return queue_.size(); }
  /// The job past Queued and not final, "" when the crane is free.
  std::string active;
  /// What the queue waits for (logged when it changes).
  std::string waiting_for;

  // ---- health
  /// After a loss (liveliness lost, or silent for silent_after_s) the telemetry is fresh again
  /// once samples have kept arriving this long: samples are stamped on arrival, and a sample the
  /// dead simulator wrote before it died, delivered late, must not bring it back. (Three periods
  /// of the 50 Hz monitor stream; the first sample ever counts at once.)
  static constexpr double kResumeS = 0.06;

  /// A telemetry sample (finite) arrived; true when the stream comes back (first sample, or
  /// after a loss or a silence of `timeout_s`).
  bool note_telemetry(const TelemetrySummary& t, double now_s, double timeout_s);
  /// A controller report (finite) arrived; true when the controller comes back.
  bool note_controller(const ControllerReport& r, double now_s);
  /// Liveliness lost; true when this is news.
  bool lose(Component component);
  /// "simulator" or "controller" when that component is missing (never heard, liveliness lost,
  /// silent for silent_after_s, resumed less than kResumeS ago, or the controller in fault),
  /// "" when both are up.
  std::string missing_component(double now_s) const;
  /// A lost host or link: telemetry and controller both quiet at once (a dead simulator leaves
  /// the controller reporting, a dead controller leaves the telemetry flowing).
  bool unreachable(double now_s) const;
  bool telemetry_fresh(double now_s) const;
  bool controller_fresh(double now_s) const;
  double silent_after_s() const { return silent_after_s_; }

  const std::optional<TelemetrySummary>& latest() const { return latest_; }
  double latest_s() const { return latest_s_; }
  const ControllerReport& controller() const { return controller_; }
  double controller_s() const { return controller_s_; }
  bool controller_seen() const { return controller_seen_; }
  bool simulator_lost() const { return simulator_lost_; }
  bool controller_lost() const { return controller_lost_; }
  /// Counts a sample with a non-finite figure; true for the first of every 1000 (log it).
  bool count_non_finite() { return non_finite_samples_++ % 1000 == 0; }

  // ---- the running move's measurements
  MoveMetrics metrics;
  void measure(const TelemetrySummary& t, double now_s);

  // ---- emergency stop
  std::optional<Latch> latch;
  double reset_s = -1e300;  ///< monotonic, the last accepted reset
  /// A reset waiting for a telemetry sample newer than itself, and when it arrived (monotonic).
  std::optional<std::pair<StopCommand, double>> pending_reset;

 private:
  struct Waiting {
    std::string job_id;
    std::int32_t priority = 0;
    std::uint64_t order = 0;
  };
  config::CraneConfig crane_;
  double silent_after_s_ = 0.0;
  std::vector<Waiting> queue_;
  bool simulator_lost_ = false, controller_lost_ = false;  ///< liveliness, until the next sample
  bool controller_seen_ = false;
  double controller_s_ = 0.0;  ///< monotonic, newest controller report
  ControllerReport controller_;
  std::optional<TelemetrySummary> latest_;
  double latest_s_ = 0.0;
  double resumed_s_ = -1e300;  ///< monotonic, the first sample after the last loss
  std::uint64_t non_finite_samples_ = 0;
};

}  // namespace crane::dispatch
