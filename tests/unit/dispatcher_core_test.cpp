// The dispatcher's job life cycle, driven through every transition with a fake clock and no DDS:
// crane::dispatch::DispatcherCore, its store records and lookups, and the EffectQueue that keeps a
// slow job store off the event loop.

#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <chrono>
#include <condition_variable>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>

#include "crane/dispatch/dispatcher_core.h"
#include "crane/dispatch/effect_queue.h"
#include "crane/dispatch/store_records.h"
#include "crane/store/job_store.h"
#include "crane/store/store_writer.h"
#include "crane/util/text.h"

namespace crane::dispatch {
namespace {

config::PlantConfig plant() {
  config::PlantConfig c = config::default_config();
  config::CraneConfig a = c.cranes.front();
  a.id = "a";
  a.limits.rail_min_m = -0.1;
  a.limits.rail_max_m = 1.0;
  a.limits.cable_min_m = 0.1;
  a.limits.cable_max_m = 1.5;
  a.park_position_m = 0.0;
  a.park_cable_m = 0.4;
  a.payload_max_kg = 2.0;  // rated load
  config::CraneConfig b = a;
  b.id = "b";
  c.cranes = {a, b};
  c.crane = a;
  c.planner.alpha_max = 100.0;
  c.dispatcher.queue_limit = 3;
  c.dispatcher.max_move_s = 60.0;
  return c;
}

JobRequest request(const std::string& id, double target = 0.5, const std::string& crane = "a") {
  JobRequest r;
  r.job_id = id;
  r.crane_id = crane;
  r.target_position_m = target;
  r.cable_travel_m = 0.4;
  r.cable_drop_m = 0.4;
  r.submitter = "test";
  return r;
}

template <typename A>
std::vector<A> all_of(const Effects& effects) {
  std::vector<A> out;
  for (const auto& e : effects) {
    if (const auto* a = std::get_if<A>(&e.action)) out.push_back(*a);
  }
  return out;
}

/// The core with a fake clock, two healthy cranes "a" and "b" and a planner "p".
class Harness {
 public:
  ~Harness() { EXPECT_EQ(core_.illegal_transitions(), 0u) << "a phase change the phase graph does not allow"; }
  explicit Harness(bool store = false) : Harness(plant(), store) {}
  Harness(config::PlantConfig config, bool store) : config_(std::move(config)), core_(config_, store) {
    links_.planner_reader_matched["p"] = true;
    links_.controller_reader_matched = {"a", "b"};
    for (const char* crane : {"a", "b"}) {
      positions_[crane] = 0.0;
      controller(crane, ControllerState::kIdle);
      telemetry(crane);
    }
    run(core_.on_planner_heartbeat("p", now_));
    run(core_.tick(now_, links_));
  }

  DispatcherCore& core() { return core_; }
  const config::PlantConfig& config() const { return config_; }
  Links& links() { return links_; }
  Now now() const { return now_; }

  /// Advances the fake clock by dt, keeping the components alive (telemetry, controller
  /// status, planner heartbeat every 20 ms) unless `silent` names one, and ticks.
  void advance(double dt, const std::string& silent = "") {
    const double step = 0.02;
    for (double done = 0.0; done < dt - 1e-9; done += step) {
      now_.mono_s += step;
      now_.wall_ns += static_cast<std::int64_t>(step * 1e9);
      for (const char* crane : {"a", "b"}) {
        if (silent != std::string("telemetry:") + crane && silent != "all") telemetry(crane);
        if (silent != std::string("controller:") + crane && silent != "all") {
          run(core_.on_controller_report(last_report_[crane], now_));
        }
      }
      if (silent != "planner") run(core_.on_planner_heartbeat("p", now_));
      run(core_.tick(now_, links_));
    }
  }

  /// A telemetry sample of `crane`: the trolley at its position moving at `speed`, the bridge (a
  /// crane with one) at `bridge_speed`.
  void telemetry(const std::string& crane, double speed = 0.0, double bridge_speed = 0.0) {
    TelemetrySummary t;
    t.crane_id = crane;
    t.trolley_position_m = positions_[crane];
    t.trolley_speed_mps = speed;
    t.bridge_speed_mps = bridge_speed;
    t.cable_length_m = 0.4;
    speeds_[crane] = speed;
    run(core_.on_telemetry(t, now_));
  }
  void set_position(const std::string& crane, double x) { positions_[crane] = x; }

  void controller(const std::string& crane, ControllerState state, const std::string& job = "",
                  bool at_rest = true) {
    ControllerReport r = last_report_[crane];
    r.crane_id = crane;
    r.state = state;
    r.job_id = job;
    r.trolley_at_rest = at_rest;
    r.supervised = supervised_;
    if (state == ControllerState::kTracking) {
      r.move_duration_s = 4.0;
      r.move_time_s = 1.0;
    }
    report(r);
  }
  void report(const ControllerReport& r) {
    last_report_[r.crane_id] = r;
    run(core_.on_controller_report(r, now_));
  }
  ControllerReport& last_report(const std::string& crane) { return last_report_[crane]; }
  void set_supervised(bool supervised) { supervised_ = supervised; }

  Effects run(Effects effects) {
    for (const auto& e : effects) {
      if (const auto* s = std::get_if<PublishStatus>(&e.action)) {
        // Every status must pass a reader's validation: finite numbers, bounded clean texts.
        const JobStatus& st = s->status;
        for (double v : {st.progress, st.start_position_m, st.target_position_m, st.outcome.final_position_m,
                         st.outcome.final_position_error_m, st.outcome.max_swing_rad, st.plan.duration_s}) {
          EXPECT_TRUE(std::isfinite(v)) << st.job_id;
        }
        EXPECT_TRUE(text::is_clean_text(st.reason_text, 255)) << st.job_id;
        EXPECT_TRUE(text::is_clean_text(st.reason_code, 63)) << st.job_id;
        published_.push_back(st);
      }
      if (const auto* r = std::get_if<SendPlanRequest>(&e.action)) plan_requests_.push_back(r->request);
      if (const auto* h = std::get_if<HandOverPlan>(&e.action)) handed_over_.push_back(h->job_id);
      if (const auto* s = std::get_if<SendStop>(&e.action)) stops_.push_back(s->command);
      if (const auto* j = std::get_if<StoreAppend>(&e.action)) {
        records_.push_back(j->record);
        if (auto r = decode_record(j->record); r && r->kind == StoreRecord::Kind::kFinal) {
          StoredJob job;
          job.request = r->request;
          job.submitted_ns = r->status.submitted_ns;
          job.final = r->status;
          stored_finals_[r->request.job_id] = job;
        }
      }
      if (const auto* l = std::get_if<LookupJob>(&e.action)) lookups_.push_back(l->job_id);
      if (const auto* c = std::get_if<SendLoadHandling>(&e.action)) confirmations_.push_back(c->confirmation);
    }
    effects_.insert(effects_.end(), effects.begin(), effects.end());
    // The fake store answers lookups at once (unless a test holds them).
    while (answer_lookups_ && !lookups_.empty()) {
      const std::string id = lookups_.front();
      lookups_.erase(lookups_.begin());
      answer_lookup(id);
    }
    return effects;
  }
  /// The fake store's answer to a lookup of `id`: its stored final record, or unknown.
  Effects answer_lookup(const std::string& id) {
    auto it = stored_finals_.find(id);
    return run(core_.on_lookup(id, it == stored_finals_.end() ? std::nullopt : std::optional<StoredJob>(it->second),
                               now_));
  }
  void hold_lookups() { answer_lookups_ = false; }
  const std::vector<std::string>& pending_lookups() const { return lookups_; }

  /// (The core learns the links at its ticks: a tick at the same instant first.)
  Effects submit(const JobRequest& r) {
    run(core_.tick(now_, links_));
    return run(core_.on_request(r, now_));
  }
  Effects stop(StopKind kind, const std::string& crane, const std::string& job = "") {
    StopCommand s;
    s.kind = kind;
    s.crane_id = crane;
    s.job_id = job;
    s.submitter = "operator";
    return run(core_.on_stop(s, now_));
  }
  Effects plan(const std::string& job, const std::string& crane = "a", double duration_s = 4.0,
               bool feasible = true) {
    Plan p;
    p.job_id = job;
    p.crane_id = crane;
    p.feasible = feasible;
    if (!feasible) {
      p.reason_code = "infeasible";
      p.reason_text = "the swing limit cannot be met";
    }
    p.summary = {true, duration_s, 0.05, 0.2, duration_s + 0.25, 1.0, 3.0};
    p.payload = std::string("plan of " + job);
    run(core_.tick(now_, links_));
    return run(core_.on_plan(p, now_));
  }

  /// Brings `job` (the next on its crane) to Executing.
  void execute(const std::string& job, const std::string& crane = "a") {
    advance(0.04);
    ASSERT_EQ(core_.phase(job), Phase::kPlanning) << job;
    plan(job, crane);
    ASSERT_EQ(core_.phase(job), Phase::kExecuting) << job;
    controller(crane, ControllerState::kTracking, job, false);
  }

  JobStatus status(const std::string& job) const { return *core_.status(job); }
  const std::vector<JobStatus>& published() const { return published_; }
  std::vector<JobStatus> published_of(const std::string& job) const {
    std::vector<JobStatus> out;
    for (const auto& s : published_) {
      if (s.job_id == job) out.push_back(s);
    }
    return out;
  }
  const std::vector<PlanRequest>& plan_requests() const { return plan_requests_; }
  const std::vector<std::string>& handed_over() const { return handed_over_; }
  const std::vector<StopCommand>& stops() const { return stops_; }
  const std::vector<LoadHandling>& confirmations() const { return confirmations_; }
  const std::vector<std::string>& records() const { return records_; }
  /// What the job store returns to a restarted dispatcher after the records so far: they are
  /// applied to a real store (an SQLite file in the temporary directory) that is then reopened.
  StoredState stored() const {
    const auto path = std::filesystem::temp_directory_path() /
                      ("crane-core-test-" + std::to_string(::getpid()) + "-" + std::to_string(++reopened_) + ".sqlite");
    std::filesystem::remove(path);
    {
      auto store = store::JobStore::open(path.string(), DispatcherCore::kRetainedFinalStatuses, nullptr);
      EXPECT_TRUE(store.ok()) << store.error().message;
      std::vector<std::string_view> views(records_.begin(), records_.end());
      const auto error = store.value()->append_all(views);
      EXPECT_FALSE(error.has_value()) << error->message;
    }
    store::Restored restored;
    EXPECT_TRUE(store::JobStore::open(path.string(), DispatcherCore::kRetainedFinalStatuses, &restored).ok());
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + suffix);
    return restored.state;
  }
  const Effects& effects() const { return effects_; }

 private:
  config::PlantConfig config_;
  DispatcherCore core_;
  Now now_{1000.0, 1'700'000'000'000'000'000};
  Links links_;
  std::map<std::string, double> positions_, speeds_;
  std::map<std::string, ControllerReport> last_report_;
  bool supervised_ = true;
  std::vector<JobStatus> published_;
  std::vector<PlanRequest> plan_requests_;
  std::vector<std::string> handed_over_;
  std::vector<StopCommand> stops_;
  std::vector<LoadHandling> confirmations_;
  std::vector<std::string> records_;
  std::map<std::string, StoredJob> stored_finals_;  ///< the fake store: job id -> its final state
  std::vector<std::string> lookups_;                  ///< lookups not answered yet
  bool answer_lookups_ = true;
  Effects effects_;
  mutable int reopened_ = 0;
};

// ---------------------------------------------------------------------------- the happy path

TEST(DispatcherCore, JobRunsQueuedPlanningExecutingSucceeded) {
  Harness h(true);
  h.submit(request("j1", 0.5));
  // The crane is free and healthy: the job leaves the queue at once and asks for its plan.
  EXPECT_EQ(h.core().phase("j1"), Phase::kPlanning);
  ASSERT_EQ(h.plan_requests().size(), 1u);
  EXPECT_EQ(h.plan_requests()[0].start_position_m, 0.0);
  EXPECT_EQ(h.plan_requests()[0].max_speed_mps, h.config().cranes[0].limits.trolley_speed_max_mps);
  EXPECT_EQ(h.plan_requests()[0].alpha_s_per_rad, h.config().planner.alpha);
  EXPECT_EQ(h.plan_requests()[0].attempt, 1);
  EXPECT_EQ(h.plan_requests()[0].payload_mass_kg, h.config().model.payload_mass_kg) << "0: the model's payload";
  // The accept record comes before the queued status of the same lane.
  const Effects& e = h.effects();
  std::size_t accept = e.size(), queued = e.size();
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (std::holds_alternative<StoreAppend>(e[i].action) && accept == e.size()) accept = i;
    if (const auto* s = std::get_if<PublishStatus>(&e[i].action); s && s->status.state == JobState::kQueued) {
      queued = std::min(queued, i);
    }
  }
  ASSERT_LT(accept, queued);
  EXPECT_EQ(e[accept].lane, "a");

  const Effects handed = h.plan("j1");
  EXPECT_EQ(h.core().phase("j1"), Phase::kExecuting);
  // Start record, then the hand-over, then the EXECUTING status, all in lane a.
  std::vector<int> kinds;
  for (const auto& x : handed) {
    if (std::holds_alternative<StoreAppend>(x.action)) kinds.push_back(1);
    if (std::holds_alternative<HandOverPlan>(x.action)) kinds.push_back(2);
    if (const auto* s = std::get_if<PublishStatus>(&x.action); s && s->status.state == JobState::kExecuting) {
      kinds.push_back(3);
    }
  }
  EXPECT_EQ(kinds, (std::vector<int>{1, 2, 3}));
  EXPECT_TRUE(h.core().on_hand_over("j1", h.now()));
  EXPECT_TRUE(h.status("j1").plan.valid);

  h.controller("a", ControllerState::kTracking, "j1", false);
  h.set_position("a", 0.3);
  h.telemetry("a", 0.2);
  h.advance(0.3);
  EXPECT_NEAR(h.status("j1").progress, 0.25, 1e-9);
  h.set_position("a", 0.5);
  h.telemetry("a", 0.0);
  h.controller("a", ControllerState::kDone, "j1", true);
  const JobStatus s = h.status("j1");
  EXPECT_EQ(s.state, JobState::kSucceeded);
  EXPECT_EQ(s.reason_code, "");
  ASSERT_TRUE(s.outcome.valid);
  EXPECT_NEAR(s.outcome.final_position_m, 0.5, 1e-12);
  EXPECT_GT(s.outcome.telemetry_samples, 0u);
  EXPECT_EQ(h.core().phase("j1"), Phase::kSucceeded);
  EXPECT_EQ(h.core().heartbeat().jobs_active, 0u);
  // accept, start, final
  EXPECT_EQ(h.records().size(), 3u);
  // A repeat is answered with the final status and never runs again.
  const auto before = h.plan_requests().size();
  const Effects again = h.submit(request("j1", 0.9));
  ASSERT_EQ(all_of<PublishStatus>(again).size(), 1u);
  EXPECT_EQ(all_of<PublishStatus>(again)[0].status.state, JobState::kSucceeded);
  EXPECT_EQ(h.plan_requests().size(), before);
}

TEST(DispatcherCore, OutOfToleranceAndNoTelemetryFail) {
  Harness h;
  h.submit(request("far", 0.5));
  h.execute("far");
  h.set_position("a", 0.45);
  h.telemetry("a");
  h.controller("a", ControllerState::kDone, "far");
  EXPECT_EQ(h.status("far").state, JobState::kFailed);
  EXPECT_EQ(h.status("far").reason_code, "tolerance");
}

TEST(DispatcherCore, QueueOrderIsPriorityThenArrival) {
  Harness h;
  h.submit(request("run", 0.5));
  h.submit(request("low", 0.1));
  auto urgent = request("urgent", 0.2);
  urgent.priority = 5;
  h.submit(urgent);
  EXPECT_EQ(h.status("urgent").queue_position, 1);
  EXPECT_EQ(h.status("low").queue_position, 2);
  EXPECT_EQ(h.core().heartbeat().jobs_queued, 2u);
}

// ---------------------------------------------------------------------------- intake

TEST(DispatcherCore, InvalidRequestsAreRejectedWithTheirReason) {
  Harness h;
  struct Case {
    JobRequest r;
    std::string code;
  };
  std::vector<Case> cases;
  cases.push_back({request("unknown", 0.5, "zz"), "unknown_crane"});
  cases.push_back({request("nan", std::numeric_limits<double>::quiet_NaN()), "not_finite"});
  cases.push_back({request("beyond", 1.5), "beyond_rail"});
  auto fast = request("fast");
  fast.max_speed_mps = 10.0;
  cases.push_back({fast, "bad_speed_limit"});
  auto alpha = request("alpha");
  alpha.alpha_s_per_rad = 1e6;  // above planner.alpha_max
  cases.push_back({alpha, "bad_alpha"});
  auto heavy = request("heavy");
  heavy.payload_mass_kg = h.config().cranes[0].payload_max_kg * 1.5;  // beyond the rated load
  cases.push_back({heavy, "overload"});
  auto cable = request("cable");
  cable.cable_travel_m = 3.0;
  cases.push_back({cable, "cable_out_of_range"});
  auto crane = request("bad-crane", 0.5, std::string("a\xff", 2));
  cases.push_back({crane, "bad_crane_id"});
  auto submitter = request("bad-submitter");
  submitter.submitter = std::string("x\x01y");
  cases.push_back({submitter, "bad_field"});
  for (const auto& c : cases) {
    h.submit(c.r);
    const JobStatus s = h.status(c.r.job_id);
    EXPECT_EQ(s.state, JobState::kRejected) << c.r.job_id;
    EXPECT_EQ(s.reason_code, c.code) << c.r.job_id << ": " << s.reason_text;
    EXPECT_FALSE(s.reason_text.empty());
    EXPECT_TRUE(text::is_clean_text(s.reason_text, 255)) << s.reason_text;
    EXPECT_TRUE(text::is_clean_text(s.crane_id, 63));
  }
  EXPECT_EQ(h.status("bad-crane").crane_id, "");  // not echoed
}

TEST(DispatcherCore, UnusableJobIdsAreDroppedNotAnswered) {
  Harness h;
  for (const std::string& id : {std::string(), std::string("\xc3\x28", 2), std::string(100000, 'x'),
                               std::string("a\nb")}) {
    const Effects e = h.submit(request(id));
    EXPECT_TRUE(all_of<PublishStatus>(e).empty());
    EXPECT_EQ(h.core().jobs(), 0u);
    for (const auto& log : all_of<Log>(e)) EXPECT_TRUE(text::is_valid_utf8(log.line));
  }
}

TEST(DispatcherCore, RequestRefusedByValidationIsRejectedWithItsCodeWithinTheTextBound) {
  Harness h;
  auto r = request("hostile");
  r.submitter = std::string("\xff\xfe", 2);
  std::string message = "submitter: invalid UTF-8: ";
  for (int i = 0; i < 200; ++i) message += "\xc3\xa9";  // é, two bytes each: a cut would split one
  h.run(h.core().on_invalid_request(r, Error{"bad_field", message}, h.now()));
  const JobStatus s = h.status("hostile");
  EXPECT_EQ(s.state, JobState::kRejected);
  EXPECT_EQ(s.reason_code, "bad_field");
  EXPECT_LE(s.reason_text.size(), 255u);
  EXPECT_TRUE(text::is_valid_utf8(s.reason_text));
  // The same hostile request again (a restarted dispatcher reads it from the transient-local
  // topic again): the stored answer.
  const Effects again = h.run(h.core().on_invalid_request(r, Error{"bad_field", message}, h.now()));
  ASSERT_EQ(all_of<PublishStatus>(again).size(), 1u);
  EXPECT_EQ(all_of<PublishStatus>(again)[0].status.reason_code, "bad_field");
}

TEST(DispatcherCore, QueueFullIsRejected) {
  Harness h;
  h.submit(request("run"));
  for (int i = 0; i < 3; ++i) h.submit(request("q" + std::to_string(i), 0.1 * (i + 1)));
  h.submit(request("over", 0.2));
  EXPECT_EQ(h.status("over").reason_code, "queue_full");
}

// ---------------------------------------------------------------------------- planning

TEST(DispatcherCore, InfeasibleAndTooLongPlansAreRejected) {
  Harness h;
  h.submit(request("infeasible"));
  h.plan("infeasible", "a", 4.0, false);
  EXPECT_EQ(h.status("infeasible").state, JobState::kRejected);
  EXPECT_EQ(h.status("infeasible").reason_code, "infeasible");
  h.submit(request("long"));
  h.advance(0.04);
  h.plan("long", "a", 61.0);  // dispatcher.max_move_s = 60
  EXPECT_EQ(h.status("long").state, JobState::kRejected);
  EXPECT_EQ(h.status("long").reason_code, "move_too_long");
  EXPECT_TRUE(h.handed_over().empty());
}

TEST(DispatcherCore, PlannerSilentAfterTwoAttemptsTimesOut) {
  Harness h;
  h.submit(request("slow"));
  h.advance(DispatcherCore::kPlanTimeoutS + 0.1);
  EXPECT_EQ(h.core().phase("slow"), Phase::kPlanning);
  ASSERT_EQ(h.plan_requests().size(), 2u);
  EXPECT_EQ(h.plan_requests()[1].attempt, 2);
  h.advance(DispatcherCore::kPlanTimeoutS + 0.1);
  EXPECT_EQ(h.status("slow").state, JobState::kFailed);
  EXPECT_EQ(h.status("slow").reason_code, "planner_timeout");
}

TEST(DispatcherCore, CraneNotAtRestIsRejectedAfterTheRestWait) {
  Harness h;
  h.telemetry("a", 0.05);  // moving
  h.submit(request("wait"));
  EXPECT_EQ(h.core().phase("wait"), Phase::kAwaitingRest);
  for (int i = 0; i < 520; ++i) {
    h.advance(0.02, "telemetry:a");
    h.telemetry("a", 0.05);
  }
  EXPECT_EQ(h.status("wait").reason_code, "crane_not_at_rest");
}

// Telemetry at rest is not enough: the controller's idle hold may still be bringing the trolley
// back after damping a swing, and a plan made now would start where the trolley no longer is.
TEST(DispatcherCore, PlanningWaitsUntilTheControllerAlsoReportsRest) {
  Harness h;
  h.controller("a", ControllerState::kIdle, "", false);
  h.submit(request("wait"));
  EXPECT_EQ(h.core().phase("wait"), Phase::kAwaitingRest);
  h.advance(1.0);
  EXPECT_EQ(h.core().phase("wait"), Phase::kAwaitingRest);
  EXPECT_TRUE(h.plan_requests().empty());
  h.controller("a", ControllerState::kIdle, "", true);
  h.advance(0.02);
  EXPECT_EQ(h.core().phase("wait"), Phase::kPlanning);
}

TEST(DispatcherCore, PlannerAliveButNeverMatchedDoesNotBlockTheQueue) {
  Harness h;
  h.links().planner_reader_matched["p"] = false;
  h.submit(request("first"));
  h.submit(request("second", 0.2));
  EXPECT_EQ(h.core().phase("first"), Phase::kAwaitingRest);
  h.advance(DispatcherCore::kLinkWaitS + 0.1);
  EXPECT_EQ(h.status("first").state, JobState::kFailed);
  EXPECT_EQ(h.status("first").reason_code, "planner_unreachable");
  EXPECT_EQ(h.core().phase("second"), Phase::kAwaitingRest);  // its turn now
  h.links().planner_reader_matched["p"] = true;
  h.advance(0.04);
  EXPECT_EQ(h.core().phase("second"), Phase::kPlanning);
}

TEST(DispatcherCore, ControllerReaderNeverMatchedFailsTheJob) {
  Harness h;
  h.links().controller_reader_matched.erase("a");
  h.submit(request("j"));
  h.plan("j");
  EXPECT_EQ(h.core().phase("j"), Phase::kHandingOver);
  EXPECT_EQ(h.status("j").state, JobState::kPlanning);
  h.advance(DispatcherCore::kLinkWaitS + 0.1);
  EXPECT_EQ(h.status("j").reason_code, "controller_unreachable");
  EXPECT_TRUE(h.handed_over().empty());
}

TEST(DispatcherCore, HandOverWaitsUntilTheControllerHearsTheDispatcher) {
  Harness h;
  h.set_supervised(false);
  h.controller("a", ControllerState::kIdle);
  h.submit(request("j"));
  h.plan("j");
  h.advance(1.0);
  EXPECT_EQ(h.core().phase("j"), Phase::kHandingOver);
  h.set_supervised(true);
  h.controller("a", ControllerState::kIdle);
  h.advance(0.02);
  EXPECT_EQ(h.core().phase("j"), Phase::kExecuting);

  Harness g;
  g.set_supervised(false);
  g.controller("a", ControllerState::kIdle);
  g.submit(request("k", 0.2));
  g.plan("k");
  g.advance(DispatcherCore::kLinkWaitS + 0.1);
  EXPECT_EQ(g.status("k").reason_code, "controller_unreachable");
  EXPECT_NE(g.status("k").reason_text.find("heartbeat"), std::string::npos);
}

TEST(DispatcherCore, HandOverWaitsForTheMatchThenGoes) {
  Harness h;
  h.links().controller_reader_matched.erase("a");
  h.submit(request("j"));
  h.plan("j");
  h.advance(1.0);
  EXPECT_EQ(h.core().phase("j"), Phase::kHandingOver);
  h.links().controller_reader_matched.insert("a");
  h.advance(0.02);
  EXPECT_EQ(h.core().phase("j"), Phase::kExecuting);
  EXPECT_EQ(h.handed_over(), std::vector<std::string>{"j"});
}

// ---------------------------------------------------------------------------- execution

TEST(DispatcherCore, PlanRefusedByTheControllerFailsTheJob) {
  Harness h;
  h.submit(request("j"));
  h.advance(0.04);
  h.plan("j");
  ControllerReport r = h.last_report("a");
  r.refusals += 1;
  r.refused_job_id = "j";
  r.refusal_code = "plan_rejected_by_controller";
  r.refusal_text = "the plan starts 0.3 m from the trolley";
  h.report(r);
  EXPECT_EQ(h.status("j").state, JobState::kFailed);
  EXPECT_EQ(h.status("j").reason_code, "plan_rejected_by_controller");
  EXPECT_NE(h.status("j").reason_text.find("0.3 m from the trolley"), std::string::npos);
}

TEST(DispatcherCore, ControllerSilentOnTheJobTimesOut) {
  Harness h;
  h.submit(request("j"));
  h.advance(0.04);
  h.plan("j");  // the controller keeps reporting IDLE, never the job
  h.advance(2.0 * h.config().dispatcher.component_timeout_s + 1.1);
  EXPECT_EQ(h.status("j").reason_code, "controller_timeout");
}

TEST(DispatcherCore, LostComponentsFailTheRunningJobAndQueuedJobsWait) {
  Harness h;
  h.submit(request("run"));
  h.submit(request("next", 0.2));
  h.execute("run");
  h.advance(h.config().dispatcher.component_timeout_s * 0.5 + 0.1, "telemetry:a");
  EXPECT_EQ(h.status("run").state, JobState::kFailed);
  EXPECT_EQ(h.status("run").reason_code, "simulator_lost");
  EXPECT_EQ(h.core().phase("next"), Phase::kQueued);  // waits for the simulator
  h.controller("a", ControllerState::kIdle);
  h.advance(0.1);
  EXPECT_EQ(h.core().phase("next"), Phase::kPlanning);

  // Liveliness names the controller; a controller FAULT is the crane's telemetry lost.
  h.plan("next");
  h.controller("a", ControllerState::kTracking, "next", false);
  h.run(h.core().on_component_lost("a", Component::kController, h.now()));
  EXPECT_EQ(h.status("next").reason_code, "controller_lost");
  h.controller("a", ControllerState::kIdle);  // a restarted controller
  h.submit(request("third", 0.3));
  h.advance(0.1);
  h.plan("third");
  h.controller("a", ControllerState::kFault, "third", false);
  EXPECT_EQ(h.status("third").reason_code, "simulator_lost");
  // Crane b was never touched.
  EXPECT_FALSE(h.core().emergency_stopped("b"));
}

/// The reliability test's bay-2 in the core: the simulator of the crane dies at the start of
/// "run" (its controller, alive, reports FAULT once the telemetry is 0.25 s stale and abandons
/// the move), then DDS liveliness says the simulator is lost. Returns with "next" queued.
void lose_simulator_at_the_start_of_a_move(Harness& h) {
  h.submit(request("run", 0.8));
  h.submit(request("next", 0.2));
  h.execute("run");
  h.advance(0.24, "telemetry:a");  // the controller still reports tracking
  ControllerReport fault = h.last_report("a");
  fault.state = ControllerState::kFault;
  fault.job_id = "";
  fault.last_job_id = "run";
  fault.last_job_end = MoveEnd::kAbandoned;
  fault.trolley_at_rest = false;
  h.report(fault);
  h.advance(0.02, "telemetry:a");  // (the next tick ends the job: the report names no job)
  ASSERT_EQ(h.status("run").state, JobState::kFailed);
  ASSERT_EQ(h.status("run").reason_code, "simulator_lost");
  ASSERT_EQ(h.core().phase("next"), Phase::kQueued);
  h.advance(0.8, "telemetry:a");
  h.run(h.core().on_component_lost("a", Component::kSimulator, h.now()));
  ASSERT_EQ(h.core().phase("next"), Phase::kQueued);
}

TEST(DispatcherCore, AQueuedJobWaitsForALostSimulatorWhateverItsControllerReports) {
  Harness h;
  lose_simulator_at_the_start_of_a_move(h);
  const auto requests = h.plan_requests().size();
  // Whatever the controller of the crane says, even a report that names the queued job done,
  // the telemetry is what is missing: the job waits, it is never planned, run or judged.
  for (ControllerState state : {ControllerState::kIdle, ControllerState::kDone, ControllerState::kStopped}) {
    for (const std::string job : {"", "next"}) {
      ControllerReport r = h.last_report("a");
      r.state = state;
      r.job_id = job;
      r.last_job_id = job.empty() ? "run" : job;
      r.last_job_end = MoveEnd::kCompleted;
      r.trolley_at_rest = true;
      h.report(r);
      h.advance(0.5, "telemetry:a");
      EXPECT_EQ(h.core().phase("next"), Phase::kQueued) << to_string(state) << " '" << job << "'";
    }
  }
  h.advance(5.0, "telemetry:a");
  EXPECT_EQ(h.core().phase("next"), Phase::kQueued);
  EXPECT_EQ(h.status("next").state, JobState::kQueued);
  EXPECT_EQ(h.plan_requests().size(), requests);
  for (const JobStatus& s : h.published_of("next")) EXPECT_EQ(s.state, JobState::kQueued);
}

TEST(DispatcherCore, ALateSampleOfADeadSimulatorDoesNotStartTheQueuedJob) {
  // A sample the dead simulator wrote before it died, delivered after its loss, is stamped on
  // arrival. Taken as the simulator back, it let the next job be planned and handed over to the
  // crane whose simulator is dead, and end FAILED ("tolerance", "no_telemetry" or
  // "simulator_lost") instead of waiting QUEUED. After a loss the stream is back once its
  // samples keep arriving (Lane::kResumeS), as those of a restarted simulator do.
  for (const double done_after_s : {0.0, 0.05, 0.2, 0.6}) {
    Harness h;
    lose_simulator_at_the_start_of_a_move(h);
    const auto requests = h.plan_requests().size();
    h.controller("a", ControllerState::kIdle);
    h.telemetry("a");  // the late sample: at rest at 0 m
    h.advance(0.04, "telemetry:a");
    if (h.core().phase("next") == Phase::kPlanning) {
      h.plan("next");
      h.controller("a", ControllerState::kTracking, "next", false);
    }
    h.advance(done_after_s, "telemetry:a");
    if (!is_final(*h.core().phase("next"))) h.controller("a", ControllerState::kDone, "next");
    h.advance(1.0, "telemetry:a");
    const JobStatus s = h.status("next");
    EXPECT_EQ(s.state, JobState::kQueued) << done_after_s << ": " << s.reason_code << ": "
                                          << s.reason_text;
    EXPECT_EQ(h.plan_requests().size(), requests) << done_after_s;
    for (const JobStatus& p : h.published_of("next")) {
      EXPECT_NE(p.state, JobState::kSucceeded) << done_after_s;
    }
    // The restarted simulator: its stream starts the job, which runs as any other.
    h.controller("a", ControllerState::kIdle);
    h.advance(0.1);
    EXPECT_EQ(h.core().phase("next"), Phase::kPlanning) << done_after_s;
  }
}

TEST(DispatcherCore, PlannerLostWhilePlanningFails) {
  Harness h;
  h.submit(request("j"));
  h.advance(h.config().dispatcher.component_timeout_s * 0.5 + 0.1, "planner");
  EXPECT_EQ(h.status("j").reason_code, "planner_lost");
}

TEST(DispatcherCore, LinkLostKeepsTheJobExecutingUntilContactTellsTheEnd) {
  Harness h;
  h.submit(request("j", 0.5));
  h.execute("j");
  h.advance(0.6, "all");  // the crane's controller and telemetry silent together
  EXPECT_EQ(h.core().phase("j"), Phase::kOutOfContact);
  EXPECT_EQ(h.status("j").state, JobState::kExecuting);
  EXPECT_EQ(h.status("j").reason_code, "link_lost");
  // Contact back: the controller completed the move meanwhile (policy finish).
  h.set_position("a", 0.5);
  ControllerReport r = h.last_report("a");
  r.state = ControllerState::kIdle;
  r.job_id = "";
  r.last_job_id = "j";
  r.last_job_end = MoveEnd::kCompleted;
  r.trolley_at_rest = true;
  h.report(r);
  h.advance(0.5);
  EXPECT_EQ(h.status("j").state, JobState::kSucceeded);
  EXPECT_NE(h.status("j").reason_text.find("contact"), std::string::npos);
}

TEST(DispatcherCore, NonFiniteTelemetryIsNeverTheCranesState) {
  Harness h;
  h.set_position("a", 0.25);
  h.telemetry("a");
  TelemetrySummary bad;
  bad.crane_id = "a";
  bad.trolley_position_m = std::numeric_limits<double>::quiet_NaN();
  h.run(h.core().on_telemetry(bad, h.now()));
  bad.trolley_position_m = 0.1;
  bad.swing_rad = std::numeric_limits<double>::infinity();
  h.run(h.core().on_telemetry(bad, h.now()));
  h.submit(request("j", 0.5));
  ASSERT_EQ(h.plan_requests().size(), 1u);
  EXPECT_EQ(h.plan_requests()[0].start_position_m, 0.25);
}

// ---------------------------------------------------------------------------- stopping

TEST(DispatcherCore, CancelOfQueuedAndPlanningJobsEndsAtOnce) {
  Harness h;
  h.submit(request("planning"));
  h.submit(request("queued", 0.2));
  h.stop(StopKind::kCancelJob, "", "queued");
  EXPECT_EQ(h.status("queued").state, JobState::kCancelled);
  EXPECT_EQ(h.status("queued").reason_code, "cancelled");
  h.stop(StopKind::kCancelJob, "", "planning");
  EXPECT_EQ(h.status("planning").state, JobState::kCancelled);
  // A late plan for it is ignored, nothing is handed over.
  h.plan("planning");
  EXPECT_TRUE(h.handed_over().empty());
}

TEST(DispatcherCore, CancelOfARunningMoveEndsOnlyWhenTheTrolleyIsAtRest) {
  Harness h;
  h.submit(request("j", 0.8));
  h.execute("j");
  h.set_position("a", 0.3);
  h.telemetry("a", 0.2);
  h.stop(StopKind::kCancelJob, "a", "j");
  EXPECT_EQ(h.core().phase("j"), Phase::kStopping);
  EXPECT_EQ(h.status("j").state, JobState::kExecuting);
  EXPECT_EQ(h.status("j").reason_code, "stopping");
  h.controller("a", ControllerState::kStopping, "j", false);
  h.advance(1.0);
  EXPECT_EQ(h.status("j").state, JobState::kExecuting) << "no status says the job ended while the crane moves";
  for (const auto& s : h.published_of("j")) EXPECT_FALSE(is_final(s.state));
  h.set_position("a", 0.42);
  h.telemetry("a", 0.0);
  ControllerReport r = h.last_report("a");
  r.state = ControllerState::kStopped;
  r.last_job_id = "j";
  r.last_job_end = MoveEnd::kStopped;
  r.last_job_end_position_m = 0.42;
  r.trolley_at_rest = true;
  h.report(r);
  const JobStatus s = h.status("j");
  EXPECT_EQ(s.state, JobState::kCancelled);
  EXPECT_EQ(s.reason_code, "cancelled");
  ASSERT_TRUE(s.outcome.valid);
  EXPECT_DOUBLE_EQ(s.outcome.final_position_m, 0.42);
}

TEST(DispatcherCore, CancelIsRepeatedToAControllerThatGoesOnTracking) {
  Harness h;
  h.submit(request("j"));
  h.execute("j");
  h.stop(StopKind::kCancelJob, "", "j");
  h.advance(DispatcherCore::kStopRepeatS + 0.1);  // the controller still reports TRACKING
  ASSERT_FALSE(h.stops().empty());
  EXPECT_EQ(h.stops()[0].kind, StopKind::kCancelJob);
  EXPECT_EQ(h.stops()[0].job_id, "j");
}

TEST(DispatcherCore, StopNeverConfirmedFailsWithTheMeasuredSpeed) {
  Harness h;
  h.submit(request("j"));
  h.execute("j");
  h.stop(StopKind::kCancelJob, "", "j");
  h.controller("a", ControllerState::kStopping, "j", false);
  for (int i = 0; i < 800; ++i) {
    h.advance(0.02, "telemetry:a");
    h.telemetry("a", 0.123);
  }
  const JobStatus s = h.status("j");
  EXPECT_EQ(s.state, JobState::kFailed) << "never CANCELLED as if it had stopped";
  EXPECT_EQ(s.reason_code, "stop_not_confirmed");
  EXPECT_NE(s.reason_text.find("0.123"), std::string::npos) << s.reason_text;
}

TEST(DispatcherCore, StopBeforeTheHandOverMeansThePlanIsNeverHandedOver) {
  Harness h;
  h.submit(request("j"));
  h.advance(0.04);
  h.plan("j");  // hand-over emitted; the adapter still waits for the start record
  h.stop(StopKind::kCancelJob, "", "j");
  EXPECT_FALSE(h.core().on_hand_over("j", h.now())) << "the adapter must drop the held hand-over";
  h.advance(3.0);  // the controller stays idle at rest: the move never started
  EXPECT_EQ(h.status("j").state, JobState::kCancelled);
  EXPECT_NE(h.status("j").reason_text.find("before the move started"), std::string::npos);
}

// An emergency stop during a cancel's stop ramp that the controller never read: the dispatcher
// tells it again while it reports anything but its emergency stop, and when the ramp ends at rest
// without one, the job does not claim "emergency_stop": it ends "emergency_stop_unconfirmed",
// the crane stays latched, and the log says the two latches disagree.
TEST(DispatcherCore, AnEmergencyStopTheControllerNeverConfirmsIsReportedAsSuch) {
  Harness h;
  h.submit(request("j"));
  h.execute("j");
  h.stop(StopKind::kCancelJob, "", "j");
  h.controller("a", ControllerState::kStopping, "j", false);  // the cancel's stop ramp
  h.stop(StopKind::kEmergency, "a");
  h.advance(DispatcherCore::kStopRepeatS + 0.1);
  ASSERT_FALSE(h.stops().empty()) << "an emergency stop the controller ignores is sent again";
  EXPECT_EQ(h.stops().back().kind, StopKind::kEmergency);
  // The ramp ends at rest, the controller still not e-stopped.
  ControllerReport r = h.last_report("a");
  r.state = ControllerState::kStopped;
  r.job_id = "j";
  r.trolley_at_rest = true;
  h.report(r);
  r.state = ControllerState::kIdle;
  r.job_id = "";
  r.last_job_id = "j";
  r.last_job_end = MoveEnd::kStopped;
  h.report(r);
  EXPECT_EQ(h.status("j").state, JobState::kExecuting) << "not ended on the controller's own stop";
  h.advance(DispatcherCore::kEstopConfirmS + 0.1);
  const JobStatus s = h.status("j");
  EXPECT_EQ(s.state, JobState::kCancelled);
  EXPECT_EQ(s.reason_code, "emergency_stop_unconfirmed");
  EXPECT_NE(s.reason_text.find("did not confirm"), std::string::npos) << s.reason_text;
  EXPECT_TRUE(h.core().emergency_stopped("a")) << "the dispatcher's latch stays";
  bool logged = false;
  for (const auto& e : h.effects()) {
    if (const auto* l = std::get_if<Log>(&e.action)) {
      logged = logged || l->line.find("has not confirmed the emergency stop") != std::string::npos;
    }
  }
  EXPECT_TRUE(logged) << "the log says that the controller's latch and the dispatcher's disagree";
}

// The same stop confirmed by the controller (its emergency stop, at rest): emergency_stop.
TEST(DispatcherCore, AnEmergencyStopDuringACancelsRampEndsEmergencyStopOnceConfirmed) {
  Harness h;
  h.submit(request("j"));
  h.execute("j");
  h.stop(StopKind::kCancelJob, "", "j");
  h.controller("a", ControllerState::kStopping, "j", false);
  h.stop(StopKind::kEmergency, "a");
  h.controller("a", ControllerState::kEmergencyStop, "j", false);
  h.advance(0.3);
  EXPECT_EQ(h.status("j").state, JobState::kExecuting);
  const std::size_t repeats = h.stops().size();
  h.advance(DispatcherCore::kStopRepeatS + 0.1);
  EXPECT_EQ(h.stops().size(), repeats) << "a confirmed emergency stop is not sent again";
  h.controller("a", ControllerState::kEmergencyStop, "j", true);
  EXPECT_EQ(h.status("j").state, JobState::kCancelled);
  EXPECT_EQ(h.status("j").reason_code, "emergency_stop");
}

TEST(DispatcherCore, EmergencyStopLatchesCancelsAndRejectsUntilReset) {
  Harness h(true);
  h.submit(request("run", 0.8));
  h.submit(request("queued", 0.2));
  h.submit(request("on-b", 0.5, "b"));
  h.execute("run");
  h.set_position("a", 0.4);
  h.telemetry("a", 0.25);
  h.stop(StopKind::kEmergency, "a");
  EXPECT_TRUE(h.core().emergency_stopped("a"));
  EXPECT_FALSE(h.core().emergency_stopped("b"));
  EXPECT_EQ(h.status("queued").state, JobState::kCancelled);
  EXPECT_EQ(h.status("queued").reason_code, "emergency_stop");
  EXPECT_EQ(h.status("run").state, JobState::kExecuting);
  EXPECT_EQ(h.status("run").reason_code, "stopping");
  EXPECT_EQ(h.core().heartbeat().emergency_stopped_cranes, std::vector<std::string>{"a"});
  EXPECT_EQ(h.core().phase("on-b"), Phase::kPlanning) << "the other crane goes on";

  // The controller brakes: still moving, then at rest.
  h.controller("a", ControllerState::kEmergencyStop, "run", false);
  h.advance(0.5);
  EXPECT_EQ(h.status("run").state, JobState::kExecuting);
  h.set_position("a", 0.47);
  h.telemetry("a", 0.0);
  ControllerReport r = h.last_report("a");
  r.job_id = "";
  r.last_job_id = "run";
  r.last_job_end = MoveEnd::kStopped;
  r.trolley_at_rest = true;
  h.report(r);
  EXPECT_EQ(h.status("run").state, JobState::kCancelled);
  EXPECT_EQ(h.status("run").reason_code, "emergency_stop");
  EXPECT_DOUBLE_EQ(h.status("run").outcome.final_position_m, 0.47);

  h.submit(request("new", 0.1));
  EXPECT_EQ(h.status("new").reason_code, "emergency_stopped");

  // Reset refused while the trolley moves, accepted at rest.
  h.telemetry("a", 0.2);
  h.stop(StopKind::kReset, "a");
  EXPECT_TRUE(h.core().emergency_stopped("a"));
  h.telemetry("a", 0.0);
  h.stop(StopKind::kReset, "a");
  EXPECT_FALSE(h.core().emergency_stopped("a"));
  EXPECT_TRUE(h.core().heartbeat().emergency_stopped_cranes.empty());

  // No job starts while the controller still reports its emergency stop (it resets itself on
  // the same command); within the grace it does not latch the dispatcher again.
  h.submit(request("after", 0.2));
  h.advance(0.2);
  EXPECT_EQ(h.core().phase("after"), Phase::kQueued);
  EXPECT_FALSE(h.core().emergency_stopped("a"));
  h.controller("a", ControllerState::kIdle);
  h.advance(0.1);
  EXPECT_EQ(h.core().phase("after"), Phase::kPlanning);
}

// The dispatcher's newest sample can be a monitor period old when a reset arrives (the trolley
// still braking in it): the reset is then judged on the first sample after it, at most
// kResetWaitS on. A newest sample at rest decides at once (after the controller's release its
// idle hold may move the trolley before the next sample).
// The same reset reaches the controller first: it releases at rest (on its full-rate telemetry)
// and its idle hold moves the trolley to damp the swing before the dispatcher judges the reset.
// The dispatcher, whose controller had reported the emergency stop and now reports it released,
// accepts it; without that report it refuses a moving trolley as before.
TEST(DispatcherCore, AResetTheControllerAlreadyTookIsAcceptedWhileItsIdleHoldMoves) {
  Harness h;
  h.stop(StopKind::kEmergency, "a");
  h.controller("a", ControllerState::kEmergencyStop, "", true);
  h.advance(0.1);
  h.controller("a", ControllerState::kIdle, "", false);  // released by the same reset
  h.telemetry("a", 0.047);                                // the idle hold damps the swing
  h.advance(0.02, "all");
  h.stop(StopKind::kReset, "a");
  h.telemetry("a", 0.047);
  EXPECT_FALSE(h.core().emergency_stopped("a")) << "the controller had released at rest";

  // A controller that never reported the emergency stop proves nothing: refused.
  h.stop(StopKind::kEmergency, "a");
  h.telemetry("a", 0.047);
  h.advance(0.02, "all");
  h.stop(StopKind::kReset, "a");
  h.telemetry("a", 0.047);
  EXPECT_TRUE(h.core().emergency_stopped("a"));
}

// A reset is refused while either axis moves: the bridge braking with the trolley still counts.
TEST(DispatcherCore, AResetIsRefusedWhileTheBridgeStillMoves) {
  Harness h;
  h.stop(StopKind::kEmergency, "a");
  h.telemetry("a", 0.0, 0.05);
  h.advance(0.02, "all");
  h.stop(StopKind::kReset, "a");
  EXPECT_TRUE(h.core().emergency_stopped("a")) << "the bridge still moves";
  h.advance(0.02, "all");
  h.telemetry("a", 0.0, 0.0);
  h.stop(StopKind::kReset, "a");
  EXPECT_FALSE(h.core().emergency_stopped("a")) << "both axes at rest";
}

TEST(DispatcherCore, AResetIsJudgedOnTheFirstTelemetryAfterIt) {
  Harness h;
  h.stop(StopKind::kEmergency, "a");
  h.telemetry("a", 0.0);
  h.advance(0.02, "all");
  h.stop(StopKind::kReset, "a");
  EXPECT_FALSE(h.core().emergency_stopped("a")) << "at rest in the newest sample: released at once";
  h.telemetry("a", 0.02);  // the idle hold damps the swing the stop left
  EXPECT_FALSE(h.core().emergency_stopped("a"));

  h.stop(StopKind::kEmergency, "a");
  h.telemetry("a", 0.02);  // still braking
  h.advance(0.02, "all");  // 20 ms later, no newer sample yet
  h.stop(StopKind::kReset, "a");
  EXPECT_TRUE(h.core().emergency_stopped("a")) << "judged on the stale, moving sample";
  h.telemetry("a", 0.0);  // the next sample: at rest
  EXPECT_FALSE(h.core().emergency_stopped("a"));

  // The next sample still moves: refused, the latch stays and a later reset is needed.
  h.stop(StopKind::kEmergency, "a");
  h.telemetry("a", 0.02);
  h.advance(0.02, "all");
  h.stop(StopKind::kReset, "a");
  h.telemetry("a", 0.02);
  EXPECT_TRUE(h.core().emergency_stopped("a"));
  h.telemetry("a", 0.0);
  EXPECT_TRUE(h.core().emergency_stopped("a")) << "a refused reset is not retried";

  // No sample after the reset: judged on the newest one after kResetWaitS (moving: refused).
  h.advance(0.02, "all");
  h.telemetry("a", 0.02);
  h.advance(0.02, "all");
  h.stop(StopKind::kReset, "a");
  h.advance(DispatcherCore::kResetWaitS + 0.05, "telemetry:a");
  h.telemetry("a", 0.0);
  EXPECT_TRUE(h.core().emergency_stopped("a"));

  // An emergency stop after a waiting reset: the reset never releases it.
  h.advance(0.02, "all");
  h.stop(StopKind::kReset, "a");  // judged later (no newer sample)
  h.stop(StopKind::kEmergency, "a");
  h.telemetry("a", 0.0);
  EXPECT_TRUE(h.core().emergency_stopped("a"));
}

TEST(DispatcherCore, EmergencyStopForAllCranesAndByTheController) {
  Harness h;
  h.stop(StopKind::kEmergency, "");
  EXPECT_TRUE(h.core().emergency_stopped("a"));
  EXPECT_TRUE(h.core().emergency_stopped("b"));
  EXPECT_EQ(h.core().heartbeat().emergency_stopped_cranes.size(), 2u);

  Harness g;
  g.submit(request("j"));
  g.execute("j");
  g.controller("a", ControllerState::kEmergencyStop, "j", false);  // e.g. its own emergency button
  EXPECT_TRUE(g.core().emergency_stopped("a"));
  EXPECT_EQ(g.status("j").reason_code, "stopping");
  g.controller("a", ControllerState::kEmergencyStop, "j", true);
  EXPECT_EQ(g.status("j").state, JobState::kCancelled);
  EXPECT_EQ(g.status("j").reason_code, "emergency_stop");
  // A reset whose controller refuses it: the controller's report latches the dispatcher again
  // once the grace has passed.
  g.stop(StopKind::kReset, "a");
  EXPECT_FALSE(g.core().emergency_stopped("a"));
  g.advance(DispatcherCore::kResetGraceS + 0.1);
  EXPECT_TRUE(g.core().emergency_stopped("a"));
}

// ---------------------------------------------------------------------------- store replay

/// Runs `id` on crane a, 0 -> 0.5 m, to SUCCEEDED.
void run_to_success(Harness& h, const std::string& id) {
  h.submit(request(id, 0.5));
  h.execute(id);
  h.set_position("a", 0.5);
  h.telemetry("a");
  h.controller("a", ControllerState::kDone, id);
}

TEST(DispatcherCore, RestartKeepsFinalsRequeuesAcceptedAndFailsStartedJobs) {
  Harness h(true);
  run_to_success(h, "done");
  h.submit(request("rejected", 5.0));
  h.submit(request("started", 0.2));
  h.execute("started");
  h.submit(request("queued", 0.3));

  Harness restarted(true);
  restarted.run(restarted.core().restore(h.stored(), restarted.now()));
  EXPECT_EQ(restarted.status("done").state, JobState::kSucceeded);
  EXPECT_EQ(restarted.status("rejected").state, JobState::kRejected);
  EXPECT_EQ(restarted.status("started").state, JobState::kFailed);
  EXPECT_EQ(restarted.status("started").reason_code, "dispatcher_restarted");
  EXPECT_EQ(restarted.status("queued").state, JobState::kQueued);
  // (A stored job the store cannot read is skipped there: JobStore.UnreadableRowsAreSkippedAndCounted.)
  restarted.advance(0.1);
  EXPECT_EQ(restarted.core().phase("queued"), Phase::kPlanning);
  EXPECT_EQ(restarted.plan_requests().size(), 1u) << "only the queued job runs";
}

TEST(DispatcherCore, EmergencyStopLatchSurvivesARestart) {
  Harness h(true);
  h.stop(StopKind::kEmergency, "b");
  Harness restarted(true);
  restarted.run(restarted.core().restore(h.stored(), restarted.now()));
  EXPECT_TRUE(restarted.core().emergency_stopped("b"));
  EXPECT_EQ(restarted.core().heartbeat().emergency_stopped_cranes, std::vector<std::string>{"b"});
  restarted.submit(request("x", 0.5, "b"));
  EXPECT_EQ(restarted.status("x").reason_code, "emergency_stopped");
  // After a reset, a restart finds the crane released.
  h.stop(StopKind::kReset, "b");
  Harness released(true);
  released.run(released.core().restore(h.stored(), released.now()));
  EXPECT_FALSE(released.core().emergency_stopped("b"));
}

TEST(DispatcherCore, HostileRequestStoredAndReplayedDoesNotCrash) {
  Harness h(true);
  auto r = request("evil");
  r.target_position_m = std::numeric_limits<double>::quiet_NaN();
  r.submitter = std::string("\xff\xfe\x01", 3);
  h.run(h.core().on_invalid_request(r, Error{"bad_field", "submitter: invalid_utf8"}, h.now()));
  ASSERT_EQ(h.records().size(), 1u);
  Harness restarted(true);
  restarted.run(restarted.core().restore(h.stored(), restarted.now()));
  EXPECT_EQ(restarted.status("evil").state, JobState::kRejected);
  // ... and handed the same request again.
  restarted.run(restarted.core().on_invalid_request(r, Error{"bad_field", "x"}, restarted.now()));
  restarted.submit(r);
  EXPECT_EQ(restarted.status("evil").reason_code, "bad_field");
}

// ---------------------------------------------------------------------------- log severities

/// The severity of the first log line that contains `words` (nullopt: none does).
std::optional<Severity> severity_of(const Effects& effects, const std::string& words) {
  for (const auto& log : all_of<Log>(effects)) {
    if (log.line.find(words) != std::string::npos) return log.severity;
  }
  return std::nullopt;
}

TEST(DispatcherCore, LogLinesSayHowSeriousTheyAre) {
  Harness h(true);
  run_to_success(h, "fine");
  h.submit(request("far", 5.0));  // beyond the rail
  h.run(h.core().on_component_lost("b", Component::kSimulator, h.now()));
  h.stop(StopKind::kEmergency, "a");
  h.stop(StopKind::kReset, "a");
  const Effects& e = h.effects();
  EXPECT_EQ(severity_of(e, "'fine' queued"), Severity::kInfo);
  EXPECT_EQ(severity_of(e, "'fine' SUCCEEDED"), Severity::kInfo);
  EXPECT_EQ(severity_of(e, "'far' REJECTED"), Severity::kWarn);
  EXPECT_EQ(severity_of(e, "simulator lost (liveliness)"), Severity::kWarn);
  EXPECT_EQ(severity_of(e, "emergency stop latched"), Severity::kWarn);
  EXPECT_EQ(severity_of(e, "safety: reset of crane 'a'"), Severity::kWarn);
  EXPECT_EQ(severity_of(e, "emergency stop released"), Severity::kWarn);
  EXPECT_EQ(severity_of(e, "controller up"), Severity::kInfo);
  // A restore that fails jobs, and the store's own errors.
  Harness restarted(true);
  h.submit(request("started", 0.2, "a"));
  restarted.run(restarted.core().restore(h.stored(), restarted.now()));
  EXPECT_EQ(severity_of(restarted.effects(), "job store:"), Severity::kInfo);
  Harness busy(true);
  busy.hold_lookups();
  busy.submit(request("x", 0.3));
  busy.run(busy.core().on_lookup_failed("x", Error{"job_store", "disk I/O error"}, busy.now()));
  EXPECT_EQ(severity_of(busy.effects(), "job_store_error"), Severity::kError);
}

// ---------------------------------------------------------------------------- bounded memory

/// Pushes `n` jobs that are rejected at once (beyond the rail) through the core.
void reject_many(Harness& h, int n) {
  for (int i = 0; i < n; ++i) h.submit(request("beyond-" + std::to_string(i), 5.0));
}

TEST(DispatcherCore, MemoryKeepsLiveJobsAndABoundedCacheOfFinalOnes) {
  Harness h(true);
  run_to_success(h, "old");
  ASSERT_EQ(h.status("old").state, JobState::kSucceeded);
  h.submit(request("queued", 0.2, "b"));
  reject_many(h, static_cast<int>(DispatcherCore::kRetainedFinalStatuses) + 50);
  EXPECT_LE(h.core().jobs(), DispatcherCore::kRetainedFinalStatuses + 2);
  EXPECT_EQ(h.core().status("old"), nullptr) << "the oldest final job left memory";
  EXPECT_NE(h.core().status("queued"), nullptr) << "a live job never leaves memory";
  const auto retired = all_of<RetireStatus>(h.effects());
  EXPECT_EQ(retired.size(), 51u);
}

TEST(DispatcherCore, AForgottenIdIsLookedUpInTheStoreAndNeverRunsTwice) {
  Harness h(true);
  run_to_success(h, "old");
  h.controller("a", ControllerState::kIdle);
  reject_many(h, static_cast<int>(DispatcherCore::kRetainedFinalStatuses) + 1);
  ASSERT_EQ(h.core().status("old"), nullptr);
  const std::size_t plans_before = h.plan_requests().size();
  h.hold_lookups();
  h.submit(request("old", 0.9));  // an MES retrying, long after
  h.submit(request("old", 0.9));  // twice: one lookup
  EXPECT_EQ(h.pending_lookups(), std::vector<std::string>{"old"});
  EXPECT_EQ(h.core().pending_lookups(), 1u);
  EXPECT_EQ(h.core().status("old"), nullptr) << "nothing is decided before the store answers";
  h.answer_lookup("old");
  EXPECT_EQ(h.status("old").state, JobState::kSucceeded);
  EXPECT_EQ(h.published_of("old").back().state, JobState::kSucceeded);
  EXPECT_EQ(h.published_of("old").back().target_position_m, 0.5) << "the stored job, not the retry's";
  h.advance(0.2);
  EXPECT_EQ(h.plan_requests().size(), plans_before) << "a stored job never runs again";
  // An id the store does not know is a new job.
  h.submit(request("new", 0.3));
  h.answer_lookup("new");
  h.advance(0.04);
  EXPECT_EQ(h.core().phase("new"), Phase::kPlanning);
  EXPECT_EQ(h.core().pending_lookups(), 0u);
}

TEST(DispatcherCore, ALookupTheStoreCannotAnswerRejectsWithoutRemembering) {
  Harness h(true);
  h.hold_lookups();
  h.submit(request("x", 0.3));
  h.run(h.core().on_lookup_failed("x", Error{"job_store", "disk I/O error"}, h.now()));
  ASSERT_FALSE(h.published_of("x").empty());
  EXPECT_EQ(h.published_of("x").back().state, JobState::kRejected);
  EXPECT_EQ(h.published_of("x").back().reason_code, "job_store_error");
  EXPECT_EQ(h.core().status("x"), nullptr) << "a retry is looked up again";
  EXPECT_TRUE(h.plan_requests().empty());
}

TEST(DispatcherCore, WithoutAStoreAForgottenIdIsANewJob) {
  Harness h(false);
  h.submit(request("old", 5.0));
  ASSERT_EQ(h.status("old").state, JobState::kRejected);
  reject_many(h, static_cast<int>(DispatcherCore::kRetainedFinalStatuses));
  ASSERT_EQ(h.core().status("old"), nullptr);
  h.submit(request("old", 0.3));
  EXPECT_TRUE(h.pending_lookups().empty()) << "no store, no lookup";
  h.advance(0.04);
  EXPECT_EQ(h.core().phase("old"), Phase::kPlanning);
}

// ---------------------------------------------------------------------------- transport orders

/// The test plant with a floor: two places on crane a's rail, one beyond it, and the load handling
/// confirmed on the bus or by the dispatcher after 0.5 s.
config::PlantConfig hall(config::LoadHandling handling) {
  config::PlantConfig c = plant();
  for (auto& crane : c.cranes) {
    crane.hoist_height_m = 2.0;
    crane.load_height_m = 0.1;
    crane.hook = config::HookConfig{0.2, 0.01, 0.05};
  }
  c.crane = c.cranes.front();
  c.floor.locations = {{"pick", 0.2, 0.0, 0.6}, {"drop", 0.8, 0.0, 0.5}, {"far", 5.0, 0.0, 0.5}};
  c.orders.load_handling = handling;
  c.orders.dwell_s = 0.5;
  c.orders.confirm_timeout_s = 30.0;
  return c;
}

JobRequest order(const std::string& id, const std::string& from = "pick", const std::string& to = "drop") {
  JobRequest r;
  r.job_id = id;
  r.crane_id = "a";
  r.from_location = from;
  r.to_location = to;
  r.submitter = "test";
  return r;
}

/// Plans and runs the order's current move `move` ("<id>/to_pick" or "<id>/carry") to x.
void run_move(Harness& h, const std::string& id, const std::string& move, double x) {
  h.advance(0.04);
  ASSERT_EQ(h.core().phase(id), Phase::kPlanning) << move;
  ASSERT_FALSE(h.plan_requests().empty());
  ASSERT_EQ(h.plan_requests().back().job_id, move);
  h.plan(move);
  ASSERT_EQ(h.core().phase(id), Phase::kExecuting) << move;
  h.controller("a", ControllerState::kTracking, move, false);
  h.set_position("a", x);
  h.telemetry("a");
  h.controller("a", ControllerState::kDone, move, true);
}

TEST(DispatcherOrders, AnOrderRunsItsStepsAndTheDwellConfirmsTheLoad) {
  Harness h(hall(config::LoadHandling::kDwell), false);
  h.submit(order("o1"));
  EXPECT_EQ(h.status("o1").step, OrderStep::kToPick);
  EXPECT_EQ(h.status("o1").target_position_m, 0.8) << "an order's target is its drop location";
  // The empty travel: to the pick location, the hook's mass, height and pendulum, the travel
  // cable left to the planner.
  ASSERT_EQ(h.plan_requests().size(), 1u);
  const PlanRequest to_pick = h.plan_requests().back();
  EXPECT_EQ(to_pick.job_id, "o1/to_pick");
  EXPECT_EQ(to_pick.target_position_m, 0.2);
  EXPECT_EQ(to_pick.cable_end_m, 0.6);
  EXPECT_EQ(to_pick.cable_travel_m, 0.0);
  EXPECT_EQ(to_pick.payload_mass_kg, 0.2);
  EXPECT_EQ(to_pick.load_height_m, 0.05);
  EXPECT_EQ(to_pick.pendulum_offset_m, 0.01);
  h.plan("o1/to_pick");
  const std::int64_t started_ns = h.status("o1").started_ns;
  EXPECT_GT(started_ns, 0);
  h.controller("a", ControllerState::kTracking, "o1/to_pick", false);
  h.set_position("a", 0.2);
  h.telemetry("a");
  h.controller("a", ControllerState::kDone, "o1/to_pick", true);
  EXPECT_EQ(h.core().phase("o1"), Phase::kAwaitingLoad);
  EXPECT_EQ(h.status("o1").state, JobState::kExecuting);
  EXPECT_EQ(h.status("o1").step, OrderStep::kAttach);
  ASSERT_EQ(h.status("o1").steps.size(), 1u);
  EXPECT_TRUE(h.status("o1").steps[0].outcome.valid);
  // The dwell of a simulated plant: the dispatcher confirms after 0.5 s, not before.
  h.advance(0.3);
  EXPECT_EQ(h.status("o1").step, OrderStep::kAttach);
  EXPECT_TRUE(h.confirmations().empty());
  h.advance(0.3);
  ASSERT_EQ(h.confirmations().size(), 1u);
  EXPECT_TRUE(h.confirmations()[0].attached);
  EXPECT_EQ(h.confirmations()[0].job_id, "o1");
  EXPECT_TRUE(h.status("o1").load_on_hook);
  EXPECT_EQ(h.status("o1").step, OrderStep::kCarry);
  // The carry: the job's payload (the model's), the load's height and the model's pendulum.
  const PlanRequest carry = h.plan_requests().back();
  EXPECT_EQ(carry.job_id, "o1/carry");
  EXPECT_EQ(carry.start_position_m, 0.2);
  EXPECT_EQ(carry.target_position_m, 0.8);
  EXPECT_EQ(carry.cable_end_m, 0.5);
  EXPECT_EQ(carry.payload_mass_kg, h.config().model.payload_mass_kg);
  EXPECT_EQ(carry.load_height_m, 0.1);
  EXPECT_EQ(carry.pendulum_offset_m, h.config().model.pendulum_offset_m);
  h.plan("o1/carry");
  ASSERT_EQ(h.core().phase("o1"), Phase::kExecuting);
  EXPECT_EQ(h.status("o1").started_ns, started_ns) << "an order started with its first move";
  // The empty travel's report, repeated, is not the carry's.
  h.controller("a", ControllerState::kDone, "o1/to_pick", true);
  EXPECT_EQ(h.core().phase("o1"), Phase::kExecuting);
  h.controller("a", ControllerState::kTracking, "o1/carry", false);
  h.set_position("a", 0.8);
  h.telemetry("a");
  h.controller("a", ControllerState::kDone, "o1/carry", true);
  EXPECT_EQ(h.status("o1").step, OrderStep::kRelease);
  h.advance(0.6);
  const JobStatus s = h.status("o1");
  EXPECT_EQ(s.state, JobState::kSucceeded);
  EXPECT_EQ(s.step, OrderStep::kDone);
  EXPECT_FALSE(s.load_on_hook);
  ASSERT_EQ(s.steps.size(), 4u);
  EXPECT_EQ(s.steps[2].step, OrderStep::kCarry);
  EXPECT_NEAR(s.outcome.final_position_m, 0.8, 1e-12);
  EXPECT_EQ(h.confirmations().size(), 2u);
  EXPECT_FALSE(h.confirmations()[1].attached);
}

// With load_handling confirm the order waits at the pick location for as long as no confirmation
// comes (the dwell test above went on after 0.5 s), takes only its own, and fails when none
// comes within the timeout.
TEST(DispatcherOrders, ConfirmWaitsForTheOrdersOwnConfirmationWithATimeout) {
  Harness h(hall(config::LoadHandling::kConfirm), false);
  h.submit(order("o2"));
  run_move(h, "o2", "o2/to_pick", 0.2);
  ASSERT_EQ(h.status("o2").step, OrderStep::kAttach);
  h.advance(2.0);
  EXPECT_EQ(h.status("o2").step, OrderStep::kAttach);
  EXPECT_TRUE(h.confirmations().empty()) << "the dispatcher confirms only with load_handling dwell";
  h.run(h.core().on_load_handling(LoadHandling{"a", "other-order", true, "operator", 0}, h.now()));
  h.run(h.core().on_load_handling(LoadHandling{"b", "o2", true, "operator", 0}, h.now()));
  h.run(h.core().on_load_handling(LoadHandling{"a", "o2", false, "operator", 0}, h.now()));
  EXPECT_EQ(h.status("o2").step, OrderStep::kAttach) << "another order's, another crane's, or the wrong action";
  h.run(h.core().on_load_handling(LoadHandling{"a", "o2", true, "operator", 0}, h.now()));
  EXPECT_EQ(h.status("o2").step, OrderStep::kCarry);
  EXPECT_TRUE(h.status("o2").load_on_hook);
  run_move(h, "o2", "o2/carry", 0.8);
  ASSERT_EQ(h.status("o2").step, OrderStep::kRelease);
  h.advance(31.0);
  const JobStatus s = h.status("o2");
  EXPECT_EQ(s.state, JobState::kFailed);
  EXPECT_EQ(s.reason_code, "release_timeout");
  EXPECT_TRUE(s.load_on_hook);
  EXPECT_NE(s.reason_text.find("on the hook"), std::string::npos) << s.reason_text;
}

TEST(DispatcherOrders, ACancelOrAnEmergencyStopEndsAnOrderInEveryStepAndHoldsTheLoad) {
  Harness h(hall(config::LoadHandling::kConfirm), false);
  // Travelling empty: the move stops, nothing on the hook.
  h.submit(order("c1"));
  h.plan("c1/to_pick");
  h.controller("a", ControllerState::kTracking, "c1/to_pick", false);
  h.stop(StopKind::kCancelJob, "", "c1");
  EXPECT_EQ(h.core().phase("c1"), Phase::kStopping);
  // The controller knows the move by its own id: the dispatcher passes the cancel on at once.
  ASSERT_FALSE(h.stops().empty());
  EXPECT_EQ(h.stops().back().job_id, "c1/to_pick");
  h.controller("a", ControllerState::kStopped, "c1/to_pick", true);
  EXPECT_EQ(h.status("c1").state, JobState::kCancelled);
  EXPECT_EQ(h.status("c1").step, OrderStep::kToPick);
  EXPECT_FALSE(h.status("c1").load_on_hook);
  h.controller("a", ControllerState::kIdle);
  // Waiting for the attach: ends at once, nothing on the hook.
  h.submit(order("c2"));
  run_move(h, "c2", "c2/to_pick", 0.2);
  h.stop(StopKind::kCancelJob, "", "c2");
  EXPECT_EQ(h.status("c2").state, JobState::kCancelled);
  EXPECT_EQ(h.status("c2").step, OrderStep::kAttach);
  EXPECT_FALSE(h.status("c2").load_on_hook);
  h.controller("a", ControllerState::kIdle);
  // Carrying: stops, the load stays on the hook, and the status says so.
  h.submit(order("c3"));
  run_move(h, "c3", "c3/to_pick", 0.2);
  h.run(h.core().on_load_handling(LoadHandling{"a", "c3", true, "operator", 0}, h.now()));
  h.advance(0.04);
  h.plan("c3/carry");
  h.controller("a", ControllerState::kTracking, "c3/carry", false);
  h.stop(StopKind::kCancelJob, "", "c3");
  h.controller("a", ControllerState::kStopped, "c3/carry", true);
  EXPECT_EQ(h.status("c3").state, JobState::kCancelled);
  EXPECT_EQ(h.status("c3").step, OrderStep::kCarry);
  EXPECT_TRUE(h.status("c3").load_on_hook);
  EXPECT_NE(h.status("c3").reason_text.find("on the hook"), std::string::npos) << h.status("c3").reason_text;
  h.controller("a", ControllerState::kIdle);
  // Waiting for the release: an emergency stop ends it, the load on the hook.
  h.submit(order("c4", "drop", "pick"));
  run_move(h, "c4", "c4/to_pick", 0.8);
  h.run(h.core().on_load_handling(LoadHandling{"a", "c4", true, "operator", 0}, h.now()));
  run_move(h, "c4", "c4/carry", 0.2);
  ASSERT_EQ(h.status("c4").step, OrderStep::kRelease);
  h.stop(StopKind::kEmergency, "a");
  EXPECT_EQ(h.status("c4").state, JobState::kCancelled);
  EXPECT_EQ(h.status("c4").reason_code, "emergency_stop");
  EXPECT_TRUE(h.status("c4").load_on_hook);
}

TEST(DispatcherOrders, OrdersNamingPlacesTheCraneCannotServeAreRejected) {
  Harness h(hall(config::LoadHandling::kDwell), false);
  h.submit(order("unknown", "pick", "nowhere"));
  EXPECT_EQ(h.status("unknown").state, JobState::kRejected);
  EXPECT_EQ(h.status("unknown").reason_code, "unknown_location");
  EXPECT_NE(h.status("unknown").reason_text.find("'nowhere'"), std::string::npos);
  h.submit(order("beyond", "pick", "far"));
  EXPECT_EQ(h.status("beyond").reason_code, "unreachable_location") << h.status("beyond").reason_text;
  h.submit(order("half", "pick", ""));
  EXPECT_EQ(h.status("half").reason_code, "bad_order");
  h.submit(order(std::string(56, 'o')));
  EXPECT_EQ(h.status(std::string(56, 'o')).reason_code, "bad_job_id") << "its moves' ids would not fit";
  EXPECT_TRUE(h.plan_requests().empty());
}

}  // namespace
}  // namespace crane::dispatch
