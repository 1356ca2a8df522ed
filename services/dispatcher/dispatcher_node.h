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
// Several cranes: one lane per crane of the plant (config.cranes), each with its own queue
// (bounded by dispatcher.queue_limit: beyond it a job is rejected "queue_full") and its own
// components. A lane starts its next job only while its simulator (telemetry), its controller
// (status, not in FAULT, idle) and the planner are up; otherwise queued jobs wait. A component
// lost while a job is planning or executing fails that job ("simulator_lost",
// "controller_lost", "planner_lost"): by silence (telemetry, controller status, planner
// heartbeat) for half of dispatcher.component_timeout_s (they report at 5 Hz or more), by DDS
// liveliness where Fast DDS reports it, or by a
// controller FAULT (its telemetry went stale).
//
// Journal (dispatcher.journal_file, empty: none): an fsync'ed record of every accepted job, of
// the start of every execution (written before the controller is told) and of every final
// state. On start the journal is replayed: final jobs keep their status, queued jobs are queued
// again, and a job whose execution had started but not ended is failed "dispatcher_restarted"
// (it is never run again: the move may have happened). Every known status is re-published.
// A torn or corrupt tail record is skipped with a warning.
//
#include <asio/steady_timer.hpp>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane/journal/journal.h"
#include "crane_dds/cranePubSubTypes.h"
#include "crane_dds/participant.h"
#include "crane_dds/service.h"

namespace crane::services {

class DispatcherNode : public dds::Node {
 public:
  // Timeouts of the job life cycle (the thresholds are in config.dispatcher).
  static constexpr double kRestWaitS = 10.0;       ///< crane not at rest within: reject
  static constexpr double kPlanTimeoutS = 10.0;    ///< per plan request attempt
  static constexpr int kPlanAttempts = 2;
  static constexpr double kStopConfirmS = 15.0;    ///< cancel not confirmed by the controller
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
    // Contact with the crane (its controller and telemetry both) lost during the move: the job
    // waits, executing, until contact is back and the controller tells how the move ended.
    bool out_of_contact = false;
    double out_of_contact_s = 0.0;  // monotonic, when the loss was noticed
    double contact_back_s = 0.0;    // monotonic, when both came back (0: not yet)
  };
  struct Metrics {
    std::uint32_t samples = 0;
    double last_sample_s = 0.0, max_gap_s = 0.0;
    double max_swing = 0.0, residual_swing = 0.0, max_speed = 0.0;
    bool settling = false;
  };
  using WriterHandle = eprosima::fastrtps::rtps::InstanceHandle_t;
  struct Lane {
    std::string crane_id;
    config::CraneConfig crane;
    // component health
    WriterHandle telemetry_writer, controller_writer;
    bool simulator_lost = false, controller_lost = false;  // liveliness lost, until the next sample
    bool controller_seen = false;
    double controller_s = 0.0;  // monotonic, newest controller status of this crane
    crane_dds::ControllerState controller_state = crane_dds::CONTROLLER_IDLE;
    crane_dds::ControllerStatus controller_status;  // the newest one
    std::string waiting_for;    // component the queue waits for (logged on change)
    std::vector<std::string> queue;  // waiting jobs, in run order
    std::string active;              // planning or executing job, "" when free
    std::optional<crane_dds::Telemetry> latest;
    double latest_s = 0.0;
    Metrics metrics;
  };

  void on_request(const crane_dds::JobRequest& request);
  void on_stop(const crane_dds::StopCommand& stop);
  void on_plan(const crane_dds::Plan& plan);
  // `arrived_s`: mono_s() when the sample arrived (not when the event loop got to it).
  void on_controller_status(const crane_dds::ControllerStatus& status, const WriterHandle& writer,
                            double arrived_s);
  void on_telemetry(const crane_dds::Telemetry& telemetry, const WriterHandle& writer, double arrived_s);
  void on_writer_lost(const WriterHandle& writer);
  void on_planner_status(const crane_dds::PlannerStatus& status, const WriterHandle& writer, double arrived_s);
  /// The component of `lane` that is down ("simulator", "controller", "planner"), or "".
  std::string missing_component(const Lane& lane, bool need_planner) const;
  /// Fails the lane's active job when one of its components is lost; when the whole crane is
  /// out of contact during a move, marks the job so and keeps it. False: do not advance the job.
  bool check_components(Lane& lane, Job& job);
  /// Both the controller and the telemetry of `lane` silent: the crane (host) is unreachable.
  bool crane_unreachable(const Lane& lane, double now) const;
  /// Contact is back after out_of_contact: once the backlog is in, the controller's status says
  /// whether the move still runs or how it ended, and the job continues or ends accordingly.
  void reconcile_contact(Lane& lane, Job& job);

  // journal
  void replay_journal();
  void journal_accept(const Job& job);
  void journal_start(const Job& job);
  void journal_final(const Job& job);
  void journal_write(const std::string& record);
  std::string accept_record(const Job& job) const;
  std::string start_record(const Job& job) const;
  std::string final_record(const Job& job) const;
  /// Rewrites the journal with only what a replay needs: per job its final record, or its
  /// accept (and start) record while it is not final. At start-up and every kCompactEvery
  /// appended records, so that the file and the replay time stay proportional to the jobs
  /// known, not to the dispatcher's age.
  void compact_journal();
  static constexpr std::size_t kCompactEvery = 20000;
  std::size_t appended_since_compaction_ = 0;
  void schedule_tick();
  void tick();

  /// Reason a request is rejected before queueing, or nullopt.
  std::optional<Error> validate(const crane_dds::JobRequest& request, Job& job) const;
  void pump(Lane& lane);
  void advance_planning(Lane& lane, Job& job);
  void advance_executing(Lane& lane, Job& job);
  void start_execution(Lane& lane, Job& job);
  /// Gives `job` its final state: status fields, journal, publication, retention.
  void record_final(Job& job, crane_dds::JobState state, const std::string& code, const std::string& text);
  /// record_final() for the lane's job, logged, and the lane moves on to its next job.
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
  std::unique_ptr<dds::Writer<crane_dds::DispatcherStatusPubSubType>> heartbeat_;
  crane_dds::DispatcherStatus beat_;
  double last_beat_s_ = 0.0;  // monotonic
  std::unique_ptr<dds::Reader<crane_dds::JobRequestPubSubType>> requests_;
  std::unique_ptr<dds::Reader<crane_dds::StopCommandPubSubType>> stops_;
  std::unique_ptr<dds::Reader<crane_dds::PlanPubSubType>> plans_;
  std::unique_ptr<dds::Reader<crane_dds::ControllerStatusPubSubType>> controller_;
  std::unique_ptr<dds::Reader<crane_dds::TelemetryPubSubType>> telemetry_;
  std::unique_ptr<dds::Reader<crane_dds::PlannerStatusPubSubType>> planner_status_;
  struct PlannerBeat {
    double beat_s = 0.0;  // monotonic time of its last heartbeat
    WriterHandle writer;  // its heartbeat writer (names its process)
  };
  std::map<std::string, PlannerBeat> planner_beats_;  // planner id ->
  asio::steady_timer timer_;
  std::map<std::string, Job> jobs_;
  std::map<std::string, Lane> lanes_;
  std::uint64_t next_order_ = 0;
  std::deque<std::string> final_order_;  // final jobs, oldest first, still on the status topic
  std::optional<journal::Journal> journal_;
};

}  // namespace crane::services
