#pragma once
// Dispatcher node: the DDS adapter of the job manager. The job life cycle itself (validation,
// per-crane queues, planning, execution, stops and the emergency-stop latch, component loss,
// the job store's records and their replay) is crane::dispatch::DispatcherCore; see its header.
//
// This node:
//  - turns samples into core events (job requests, plans, controller status, telemetry, stop
//    commands, planner heartbeats, liveliness losses identified by writer handle), stamped with
//    the time they arrived, and calls the core's tick every 20 ms with the Links only DDS knows
//    (which planner's plan-request reader and which crane's controller execute reader match);
//  - feeds the effects through a dispatch::EffectQueue: store records and lookups go to a
//    store::StoreWriter thread (the SQLite job store), and an effect that must follow a durable
//    record (a plan hand-over after its start record, a `queued` status after its accept record)
//    is applied when the writer posts the completion back to the event loop; other cranes'
//    effects and the 10 Hz heartbeat (crane/dispatcher_status) never wait for the disk;
//  - deletes final jobs older than dispatcher.retention_days from the store, hourly;
//  - writes statuses, plan requests, plans to execute and stop commands, and logs.
// A job request that fails dds::validate() is rejected with the validation's code when its job
// id can be echoed (dds::echoable_id), dropped otherwise.

#include <asio/steady_timer.hpp>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "crane/config/plant_config.h"
#include "crane/dispatch/dispatcher_core.h"
#include "crane/dispatch/effect_queue.h"
#include "crane/store/store_writer.h"
#include "crane_dds/cranePubSubTypes.h"
#include "crane/dds/participant.h"
#include "crane/dds/service.h"

namespace crane::services {

class DispatcherNode : public dds::Node {
 public:
  static Expected<std::unique_ptr<dds::Node>> create(asio::io_context& io, const config::PlantConfig& config);
  DispatcherNode(asio::io_context& io, const config::PlantConfig& config,
                 std::unique_ptr<dds::Participant> participant);
  ~DispatcherNode() override;

 private:
  using WriterHandle = eprosima::fastrtps::rtps::InstanceHandle_t;

  /// Runs `event` (a core call) on the event loop and applies its effects.
  template <typename Event>
  void post(Event event);
  void apply(const dispatch::Effect& effect);
  std::uint64_t submit_store(const dispatch::Effect& effect);
  void store_done(const store::Done& done);
  void open_store();
  /// Deletes final jobs older than dispatcher.retention_days now, then every hour.
  void schedule_purge(std::chrono::seconds after);
  void on_writer_lost(const WriterHandle& writer);
  dispatch::Links links() const;
  void schedule_tick();
  void tick();
  static dispatch::Now now();

  asio::io_context& io_;
  config::PlantConfig config_;
  std::unique_ptr<dds::Participant> participant_;
  std::string store_path_;  ///< the job store ($CRANE_JOB_STORE or dispatcher.job_store); "" none
  std::unique_ptr<dds::Writer<crane_dds::JobStatusPubSubType>> status_;
  std::unique_ptr<dds::Writer<crane_dds::PlanRequestPubSubType>> plan_requests_;
  std::unique_ptr<dds::Writer<crane_dds::PlanPubSubType>> execute_;
  std::unique_ptr<dds::Writer<crane_dds::StopCommandPubSubType>> stop_writer_;
  std::unique_ptr<dds::Writer<crane_dds::LoadHandlingPubSubType>> load_writer_;
  std::unique_ptr<dds::Writer<crane_dds::DispatcherStatusPubSubType>> heartbeat_;
  crane_dds::DispatcherStatus beat_;
  double last_beat_s_ = 0.0;  // monotonic

  dispatch::DispatcherCore core_;
  dispatch::EffectQueue effects_;
  std::unique_ptr<store::StoreWriter> store_;
  std::shared_ptr<int> alive_ = std::make_shared<int>(0);  // completions posted after destruction are dropped

  // Which writer is which component (for liveliness losses and the matched-reader links).
  std::map<std::string, WriterHandle> telemetry_writers_;   // crane id ->
  std::map<std::string, WriterHandle> controller_writers_;  // crane id ->
  struct PlannerWriter {
    WriterHandle writer;  // its heartbeat writer (names its process)
    double seen_s = 0.0;
  };
  std::map<std::string, PlannerWriter> planner_writers_;  // planner id -> (forgotten after 60 s)

  asio::steady_timer timer_;
  asio::steady_timer purge_timer_;
  std::unique_ptr<dds::Reader<crane_dds::JobRequestPubSubType>> requests_;
  std::unique_ptr<dds::Reader<crane_dds::StopCommandPubSubType>> stops_;
  std::unique_ptr<dds::Reader<crane_dds::ResetCommandPubSubType>> resets_;
  std::unique_ptr<dds::Reader<crane_dds::LoadHandlingPubSubType>> loads_;
  std::unique_ptr<dds::Reader<crane_dds::PlanPubSubType>> plans_;
  std::unique_ptr<dds::Reader<crane_dds::ControllerStatusPubSubType>> controller_;
  std::unique_ptr<dds::Reader<crane_dds::TelemetryPubSubType>> telemetry_;
  std::unique_ptr<dds::Reader<crane_dds::PlannerStatusPubSubType>> planner_status_;
};

}  // namespace crane::services
