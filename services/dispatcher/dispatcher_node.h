#pragma once
// Dispatcher node: the job manager. Accepts JobRequests, validates them against the plant
// (known crane, finite numbers, speed limit and α, rail, cable range), rejects a bad one with a
// reason, queues good ones per crane (priority, then submission order), and runs them one at a
// time per crane:
//
//   QUEUED -> PLANNING (waits until the crane is at rest, then asks the planner to plan from the
//   crane's measured position and cable length) -> EXECUTING (hands the plan to the controller,
//   follows the controller's progress, measures the move from telemetry) -> SUCCEEDED / FAILED,
//   or REJECTED (infeasible) or CANCELLED (cancel / emergency stop).
//
// Every state change is published on crane/job_status (transient-local: a late MES sees it),
// with the plan summary and the measured outcome. A repeated job id gets its current status
// back and is never run twice.
//
// In:  crane/job_request, crane/stop_command, crane/plan, crane/controller_status,
//      crane/telemetry.
// Out: crane/job_status, crane/plan_request, crane/execute, crane/stop_command (a cancel is
//      repeated to the controller if it starts the move after the cancel arrived).
// All handling runs on the io_context thread (DDS callbacks post to it).

#include <asio/steady_timer.hpp>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane_dds/cranePubSubTypes.h"
#include "crane_dds/participant.h"
#include "crane_dds/service.h"

namespace crane::services {

class DispatcherNode : public dds::Node {
 public:
  // Timeouts and thresholds of the job life cycle.
  static constexpr double kTelemetryWaitS = 5.0;   ///< no telemetry from the crane: reject
  static constexpr double kRestWaitS = 10.0;       ///< crane not at rest within: reject
  static constexpr double kRestSpeedMps = 0.01;    ///< |trolley speed| and |cable speed| at rest
  static constexpr double kRestSwingRad = 0.0175;  ///< swing amplitude at rest (1°)
  static constexpr double kPeerWaitS = 10.0;       ///< planner / controller not matched: fail
  static constexpr double kPlanTimeoutS = 10.0;    ///< per plan request attempt
  static constexpr int kPlanAttempts = 2;
  static constexpr double kControllerSilenceS = 3.0;    ///< no controller status for the job: fail
  static constexpr double kStopConfirmS = 15.0;         ///< cancel not confirmed by the controller
  static constexpr double kPositionToleranceM = 0.005;  ///< final position error for success
  static constexpr double kLimitSlackM = 0.005;         ///< a start this close beyond a limit is on it
  /// Final statuses kept on the (transient-local) status topic for late readers; older ones are
  /// unregistered there (the dispatcher still remembers them, so a repeated id stays idempotent).
  static constexpr std::size_t kRetainedFinalStatuses = 5000;

  static Expected<std::unique_ptr<dds::Node>> create(asio::io_context& io, const config::PlantConfig& config);
  DispatcherNode(asio::io_context& io, const config::PlantConfig& config,
                 std::unique_ptr<dds::Participant> participant);
  ~DispatcherNode() override;

 private:
  struct Job {
    crane_dds::JobRequest request;
    crane_dds::JobStatus status;
    std::uint64_t order = 0;
    double max_speed_mps = 0.0;  // resolved
    double alpha = 0.0;          // resolved
    double phase_start_s = 0.0;  // monotonic, when the current step began
    bool plan_sent = false;
    int plan_attempts = 0;
    bool execute_sent = false;
    bool controller_seen = false;
    double last_controller_s = 0.0;
    bool cancel_requested = false;
    double cancel_s = 0.0, stop_resent_s = 0.0;
    double last_progress_s = 0.0;  // last progress publication
    std::string cancel_code, cancel_text;
    std::optional<crane_dds::Plan> plan;
  };
  struct Metrics {
    std::uint32_t samples = 0;
    double last_sample_s = 0.0, max_gap_s = 0.0;
    double max_swing = 0.0, residual_swing = 0.0, max_speed = 0.0;
    bool settling = false;
  };
  struct Lane {
    std::string crane_id;
    std::vector<std::string> queue;  // waiting jobs, in run order
    std::string active;              // planning or executing job, "" when free
    std::optional<crane_dds::Telemetry> latest;
    double latest_s = 0.0;
    Metrics metrics;
  };

  void on_request(const crane_dds::JobRequest& request);
  void on_stop(const crane_dds::StopCommand& stop);
  void on_plan(const crane_dds::Plan& plan);
  void on_controller_status(const crane_dds::ControllerStatus& status);
  void on_telemetry(const crane_dds::Telemetry& telemetry);
  void schedule_tick();
  void tick();

  /// Reason a request is rejected before queueing, or nullopt.
  std::optional<Error> validate(const crane_dds::JobRequest& request, Job& job) const;
  void pump(Lane& lane);
  void advance_planning(Lane& lane, Job& job);
  void advance_executing(Lane& lane, Job& job);
  void start_execution(Lane& lane, Job& job);
  void finish(Lane& lane, Job& job, crane_dds::JobState state, const std::string& code,
              const std::string& text);
  void fill_outcome(Lane& lane, Job& job);
  void sort_queue(Lane& lane);
  void publish_queue_positions(Lane& lane);
  void publish(Job& job);
  /// Keeps a final status on the topic, unregistering the oldest beyond kRetainedFinalStatuses.
  void retain_final(Job& job);
  Lane* lane_of(const std::string& crane_id);

  asio::io_context& io_;
  config::PlantConfig config_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<crane_dds::JobStatusPubSubType>> status_;
  std::unique_ptr<dds::Writer<crane_dds::PlanRequestPubSubType>> plan_requests_;
  std::unique_ptr<dds::Writer<crane_dds::PlanPubSubType>> execute_;
  std::unique_ptr<dds::Writer<crane_dds::StopCommandPubSubType>> stop_writer_;
  std::unique_ptr<dds::Reader<crane_dds::JobRequestPubSubType>> requests_;
  std::unique_ptr<dds::Reader<crane_dds::StopCommandPubSubType>> stops_;
  std::unique_ptr<dds::Reader<crane_dds::PlanPubSubType>> plans_;
  std::unique_ptr<dds::Reader<crane_dds::ControllerStatusPubSubType>> controller_;
  std::unique_ptr<dds::Reader<crane_dds::TelemetryPubSubType>> telemetry_;
  asio::steady_timer timer_;
  std::map<std::string, Job> jobs_;
  std::map<std::string, Lane> lanes_;
  std::uint64_t next_order_ = 0;
  std::deque<std::string> final_order_;  // final jobs, oldest first, still on the status topic
};

}  // namespace crane::services
