#include "dispatcher_node.h"
#include "crane/dds/log_line.h"

#include <asio/post.hpp>
#include <stdexcept>

#include "crane/dds/convert.h"
#include "dispatcher_convert.h"
#include "dispatcher_metrics.h"

namespace crane::services {

Expected<std::unique_ptr<dds::Node>> DispatcherNode::create(asio::io_context& io,
                                                            const config::PlantConfig& config) {
  auto participant = dds::Participant::create(config, "crane-dispatcher", "dispatcher");
  if (!participant) return participant.error();
  dds::LogLine() << "cranes " << config::quoted_ids(config.cranes) << ", " << (*participant)->describe();
  return std::unique_ptr<dds::Node>(new DispatcherNode(io, config, std::move(participant).value()));
}

DispatcherNode::DispatcherNode(asio::io_context& io, const config::PlantConfig& config,
                               std::unique_ptr<dds::Participant> participant)
    : io_(io),
      config_(config),
      participant_(std::move(participant)),
      store_path_(store::resolve_job_store(config_.dispatcher.job_store)),
      core_(config_, !store_path_.empty()),
      effects_({[this](const dispatch::Effect& e) { apply(e); },
                [this](const dispatch::Effect& e) { return submit_store(e); }}),
      timer_(io),
      purge_timer_(io) {
  status_ = std::make_unique<dds::Writer<crane_dds::JobStatusPubSubType>>(*participant_, dds::kJobStatusTopic);
  plan_requests_ =
      std::make_unique<dds::Writer<crane_dds::PlanRequestPubSubType>>(*participant_, dds::kPlanRequestTopic);
  execute_ = std::make_unique<dds::Writer<crane_dds::PlanPubSubType>>(*participant_, dds::kExecuteTopic);
  // The controllers' supervision (controller.supervision_timeout_s, on_supervision_loss). Not
  // DDS liveliness: in Fast DDS 2.9 any live AUTOMATIC writer of any participant (the crane's own
  // simulator, say) keeps asserting a lost writer's liveliness at a reader (Fast DDS #4373).
  heartbeat_ = std::make_unique<dds::Writer<crane_dds::DispatcherStatusPubSubType>>(
      *participant_, dds::kDispatcherStatusTopic, dds::EndpointTiming{config_.controller.supervision_timeout_s, 0.0});
  beat_.dispatcher_id(dds::process_id());
  stop_writer_ =
      std::make_unique<dds::Writer<crane_dds::StopCommandPubSubType>>(*participant_, dds::kStopCommandTopic);
  load_writer_ =
      std::make_unique<dds::Writer<crane_dds::LoadHandlingPubSubType>>(*participant_, dds::kLoadHandlingTopic);
  open_store();

  using Handle = WriterHandle;
  requests_ = std::make_unique<dds::Reader<crane_dds::JobRequestPubSubType>>(
      *participant_, dds::kJobRequestTopic,
      dds::ReaderHooks<crane_dds::JobRequest>{
          [this](const crane_dds::JobRequest& r, const Handle&) {
            post([this, req = from_idl(r), at = now()] { return core_.on_request(req, at); });
          },
          [this](const crane_dds::JobRequest& r, const Error& error) {
            // Already counted and logged by the Reader; answered only when the id can be echoed.
            if (!dds::echoable_id(r.job_id().to_string())) return;
            post([this, req = from_idl(r), error, at = now()] { return core_.on_invalid_request(req, error, at); });
          },
          {},
          {}});
  stops_ = std::make_unique<dds::Reader<crane_dds::StopCommandPubSubType>>(
      *participant_, dds::kStopCommandTopic, [this](const crane_dds::StopCommand& s) {
        if (auto stop = from_idl(s)) post([this, stop = *stop, at = now()] { return core_.on_stop(stop, at); });
      });
  // Resets on their own topic (granted to operators only on a secured bus); the core logs who
  // asked as a safety event.
  resets_ = std::make_unique<dds::Reader<crane_dds::ResetCommandPubSubType>>(
      *participant_, dds::kResetCommandTopic, [this](const crane_dds::ResetCommand& r) {
        post([this, reset = from_idl(r), at = now()] { return core_.on_stop(reset, at); });
      });
  // A transport order's confirmations: a load attached or released (the MES, an operator, or
  // this dispatcher's own after a simulated plant's dwell).
  loads_ = std::make_unique<dds::Reader<crane_dds::LoadHandlingPubSubType>>(
      *participant_, dds::kLoadHandlingTopic, [this](const crane_dds::LoadHandling& c) {
        if (auto load = from_idl(c)) {
          post([this, load = *load, at = now()] { return core_.on_load_handling(load, at); });
        }
      });
  // The component topics: liveliness tells within dds::kComponentLivelinessS that a writer's
  // process is gone (the writers offer that lease). Samples are stamped on arrival: a backlog on
  // the event loop must not look like a silent peer.
  auto lost = [this](const Handle& w) { asio::post(io_, [this, w] { on_writer_lost(w); }); };
  const dds::EndpointTiming live{0.0, std::max(config_.dispatcher.component_timeout_s, dds::kComponentLivelinessS)};
  plans_ = std::make_unique<dds::Reader<crane_dds::PlanPubSubType>>(
      *participant_, dds::kPlanTopic,
      dds::ReaderHooks<crane_dds::Plan>{[this](const crane_dds::Plan& p, const Handle&) {
                                          post([this, plan = from_idl(p), at = now()] {
                                            return core_.on_plan(plan, at);
                                          });
                                        },
                                        {}, {}, {}},
      live);
  controller_ = std::make_unique<dds::Reader<crane_dds::ControllerStatusPubSubType>>(
      *participant_, dds::kControllerStatusTopic,
      dds::ReaderHooks<crane_dds::ControllerStatus>{[this](const crane_dds::ControllerStatus& s, const Handle& w) {
                                                      auto report = from_idl(s);
                                                      if (!report) return;
                                                      post([this, r = *report, w, at = now()] {
                                                        controller_writers_[r.crane_id] = w;
                                                        return core_.on_controller_report(r, at);
                                                      });
                                                    },
                                                    {}, {}, lost},
      live);
  // The down-sampled stream (simulator.monitor_rate_hz), not every sample of every crane.
  telemetry_ = std::make_unique<dds::Reader<crane_dds::TelemetryPubSubType>>(
      *participant_, dds::kTelemetryMonitorTopic,
      dds::ReaderHooks<crane_dds::Telemetry>{[this](const crane_dds::Telemetry& t, const Handle& w) {
                                               post([this, t = from_idl(t), w, at = now()] {
                                                 telemetry_writers_[t.crane_id] = w;
                                                 return core_.on_telemetry(t, at);
                                               });
                                             },
                                             {}, {}, lost},
      live);
  planner_status_ = std::make_unique<dds::Reader<crane_dds::PlannerStatusPubSubType>>(
      *participant_, dds::kPlannerStatusTopic,
      dds::Reader<crane_dds::PlannerStatusPubSubType>::SourcedCallback(
          [this](const crane_dds::PlannerStatus& p, const Handle& w) {
            post([this, id = p.planner_id().to_string(), w, at = now()] {
              planner_writers_[id] = PlannerWriter{w, at.mono_s};
              return core_.on_planner_heartbeat(id, at);
            });
          }));
  schedule_tick();
}

DispatcherNode::~DispatcherNode() {
  planner_status_.reset();
  telemetry_.reset();
  controller_.reset();
  plans_.reset();
  loads_.reset();
  resets_.reset();
  stops_.reset();
  requests_.reset();
  alive_.reset();
  store_.reset();  // performs what was submitted, then joins the writer thread
}

template <typename Event>
void DispatcherNode::post(Event event) {
  asio::post(io_, [this, event = std::move(event)]() mutable { effects_.push(event()); });
}

dispatch::Now DispatcherNode::now() { return {dds::mono_s(), dds::wall_ns()}; }

// ------------------------------------------------------------------------------ effects

void DispatcherNode::apply(const dispatch::Effect& effect) {
  DispatcherMetrics::instance(config_).observe(effect);
  std::visit(
      [&](const auto& a) {
        using A = std::decay_t<decltype(a)>;
        if constexpr (std::is_same_v<A, dispatch::PublishStatus>) {
          status_->write(to_idl(a.status));
        } else if constexpr (std::is_same_v<A, dispatch::RetireStatus>) {
          crane_dds::JobStatus key;
          key.job_id(a.job_id);
          status_->raw()->unregister_instance(&key, eprosima::fastdds::dds::HANDLE_NIL);
        } else if constexpr (std::is_same_v<A, dispatch::SendPlanRequest>) {
          plan_requests_->write_once(to_idl(a.request));  // one job id: freed once delivered
        } else if constexpr (std::is_same_v<A, dispatch::HandOverPlan>) {
          const auto* plan = std::any_cast<std::shared_ptr<const crane_dds::Plan>>(&a.payload);
          if (plan == nullptr || !*plan) return;
          if (!core_.on_hand_over(a.job_id, now())) {
            dds::LogLine().crane(effect.lane).job(a.job_id)
                << "job '" << a.job_id << "': plan not handed over (the job moved on)";
            return;
          }
          execute_->write_once(**plan);
        } else if constexpr (std::is_same_v<A, dispatch::SendStop>) {
          stop_writer_->write(to_idl(a.command));
        } else if constexpr (std::is_same_v<A, dispatch::SendLoadHandling>) {
          load_writer_->write(to_idl(a.confirmation));
        } else if constexpr (std::is_same_v<A, dispatch::Log>) {
          dds::LogLine(dds::level_of(a.severity)).crane(effect.lane) << a.line;
        }
        // StoreAppend / LookupJob go to submit_store (EffectQueue).
      },
      effect.action);
}

void DispatcherNode::open_store() {
  if (store_path_.empty()) {
    dds::LogLine(dds::Level::kWarn)
        << "WARNING: no job store (dispatcher.job_store: none): after a restart this "
           "dispatcher cannot tell old jobs from new ones, so a finished job that an MES still offers "
           "runs again; give dispatcher.job_store a file";
    return;
  }
  store::Restored restored;
  auto opened = store::JobStore::open(store_path_, dispatch::DispatcherCore::kRetainedFinalStatuses, &restored);
  // Start-up (a process boundary): a store that cannot be opened, or is corrupt, stops the service.
  if (!opened) throw std::runtime_error(opened.error().message);
  dds::LogLine() << "job store '" << store_path_ << "' opened: " << restored.stored_jobs << " jobs stored, "
                 << restored.live_jobs << " live, " << restored.final_jobs
                 << " recent final ones restored; retention " << config_.dispatcher.retention_days << " days";
  if (restored.unreadable > 0) {
    dds::LogLine(dds::Level::kWarn) << "job store '" << store_path_ << "': " << restored.unreadable
                                    << " stored job(s) unreadable, skipped (first: " << restored.unreadable_first
                                    << ")";
  }
  store_ = std::make_unique<store::StoreWriter>(
      std::move(opened).value(), [this, alive = std::weak_ptr<int>(alive_)](const store::Done& done) {
        asio::post(io_, [this, alive, done] {
          if (alive.lock()) store_done(done);
        });
      });
  effects_.push(core_.restore(restored.state, now()));
  schedule_purge(std::chrono::seconds(0));
}

void DispatcherNode::schedule_purge(std::chrono::seconds after) {
  purge_timer_.expires_after(after);
  purge_timer_.async_wait([this](const std::error_code& ec) {
    if (ec || !store_) return;
    const double keep_ns = config_.dispatcher.retention_days * 86400.0 * 1e9;
    store_->submit(store::Op{store::Op::Kind::kPurge, "", now().wall_ns - static_cast<std::int64_t>(keep_ns)});
    schedule_purge(std::chrono::hours(1));
  });
}

std::uint64_t DispatcherNode::submit_store(const dispatch::Effect& effect) {
  if (!store_) return 0;
  store::Op op;
  if (const auto* append = std::get_if<dispatch::StoreAppend>(&effect.action)) {
    op.text = append->record;
  } else if (const auto* lookup = std::get_if<dispatch::LookupJob>(&effect.action)) {
    op.kind = store::Op::Kind::kLookup;
    op.text = lookup->job_id;
  }
  return store_->submit(std::move(op));
}

void DispatcherNode::store_done(const store::Done& done) {
  using Kind = store::Op::Kind;
  if (done.kind == Kind::kLookup) {
    if (done.error) {
      // Whether the id ran before is unknown: refuse it now (not remembered, so a retry once the
      // store answers again is looked up again); never run it blind.
      dds::LogLine(dds::Level::kError).job(done.job_id)
          << "job store: lookup of job '" << done.job_id << "' failed: " << done.error->message;
      effects_.push(core_.on_lookup_failed(done.job_id, *done.error, now()));
    } else {
      effects_.push(core_.on_lookup(done.job_id, done.found, now()));
    }
  } else if (done.error) {
    // Without the store a restart could lose this job or run it again: say so loudly, keep serving.
    dds::LogLine(dds::Level::kError) << "job store: " << (done.kind == Kind::kPurge ? "purge failed: " : "")
                                     << done.error->code << ": " << done.error->message;
  } else if (done.kind == Kind::kPurge && done.purged > 0) {
    dds::LogLine() << "job store: " << done.purged << " final jobs older than "
                   << config_.dispatcher.retention_days << " days deleted (store " << done.size_bytes
                   << " bytes)";
  }
  effects_.store_done(done.seq);
}

// ------------------------------------------------------------------------------ components

void DispatcherNode::on_writer_lost(const WriterHandle& writer) {
  // Identified by its handle only; an unknown one is ignored (silence detection covers it).
  for (const auto& [crane, w] : telemetry_writers_) {
    if (w == writer) effects_.push(core_.on_component_lost(crane, dispatch::Component::kSimulator, now()));
  }
  for (const auto& [crane, w] : controller_writers_) {
    if (w == writer) effects_.push(core_.on_component_lost(crane, dispatch::Component::kController, now()));
  }
}

dispatch::Links DispatcherNode::links() const {
  dispatch::Links links;
  for (const auto& [id, p] : planner_writers_) {
    links.planner_reader_matched[id] = plan_requests_->matched_with_participant_of(p.writer);
  }
  for (const auto& [crane, w] : controller_writers_) {
    if (execute_->matched_with_participant_of(w)) links.controller_reader_matched.insert(crane);
  }
  return links;
}

// ------------------------------------------------------------------------------ ticks

void DispatcherNode::schedule_tick() {
  timer_.expires_after(std::chrono::milliseconds(20));
  timer_.async_wait([this](const std::error_code& ec) {
    if (!ec) tick();
  });
}

void DispatcherNode::tick() {
  const dispatch::Now t = now();
  if (t.mono_s - last_beat_s_ >= 0.1) {  // heartbeat, 10 Hz, whatever the job store does
    last_beat_s_ = t.mono_s;
    const dispatch::HeartbeatInfo info = core_.heartbeat();
    DispatcherMetrics::instance(config_).heartbeat(info);
    beat_.stamp_ns(t.wall_ns);
    beat_.beat(beat_.beat() + 1);
    beat_.jobs_active(info.jobs_active);
    beat_.jobs_queued(info.jobs_queued);
    beat_.emergency_stopped_cranes(
        std::vector<eprosima::fastrtps::fixed_string<64>>(info.emergency_stopped_cranes.begin(),
                                                          info.emergency_stopped_cranes.end()));
    heartbeat_->write(beat_);
  }
  for (auto it = planner_writers_.begin(); it != planner_writers_.end();) {
    it = t.mono_s - it->second.seen_s > dispatch::DispatcherCore::kForgetPlannerS ? planner_writers_.erase(it)
                                                                                  : std::next(it);
  }
  effects_.push(core_.tick(t, links()));
  // The plan requests and plans handed over, unregistered once delivered (dds::Writer::write_once).
  plan_requests_->retire_acknowledged();
  execute_->retire_acknowledged();
  schedule_tick();
}

}  // namespace crane::services
