// Hostile samples on every topic a service reads, against the four real services over loopback
// DDS, and the dispatcher crash loop. Each sample below once killed a service or poisoned the
// crane; whatever arrives from the bus must now be dropped (and counted and logged), or, for a
// job request whose id can be echoed, rejected with bad_job_id / bad_crane_id / bad_field.
//
// The samples come from crane_hostile_peer (hostile_peer.cpp), a separate program that writes raw
// CDR under the generated type names: the project's own types cannot carry a 100 kB string or a
// NaN where the IDL wants a number from a sender that validates. After each case the test checks:
//  - every service process is still running (a dead one is reported with the end of its log and
//    restarted, so that the remaining cases still test something);
//  - the crane never left its envelope: every telemetry sample of the crane (as the test's own
//    participant receives it, valid or not) is finite, within the rail +- 3 cm, at most 0.33 m/s;
//  - job statuses: an echoable hostile request is REJECTED with its code; no other status appears
//    for anything but the test's own jobs (checked after a later job's final status: the
//    dispatcher's status writer delivers in order);
//  - a job running while the samples arrive succeeds, and so does the next valid job.
// Every wait is on a condition with a timeout.
#include <signal.h>
#include <sys/types.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "crane/plan/path_plan.h"
#include "crane/plan/trajectory.h"
#include "crane/util/text.h"
#include "crane/dds/convert.h"
#include "crane/dds/participant.h"
#include "system_fixture.h"

namespace crane::it {
namespace {

namespace fs = std::filesystem;
using crane_dds::JobStatus;

/// The peer's telemetry and command counters start here (hostile_peer.cpp, kPeerCounterBase).
constexpr std::uint64_t kPeerCounterBase = 7000000000000ULL;
/// The crane's envelope: the rail with this much slack, and this speed.
constexpr double kRailSlackM = 0.03;
constexpr double kSpeedLimitMps = 0.33;

/// The last `lines` lines of a file.
std::string tail(const std::string& path, std::size_t lines = 20) {
  const std::string text = read_file(path);
  std::size_t at = text.size();
  for (std::size_t n = 0; n <= lines && at > 0; ++n) {
    at = text.rfind('\n', at - 1);
    if (at == std::string::npos) return text;
  }
  return text.substr(at + 1);
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

std::string peer_executable() { return CRANE_HOSTILE_PEER; }
std::string profile_path() { return CRANE_IT_SOURCE_DIR "/../../configs/loopback-profile.xml"; }

std::string printable(const std::string& s) { return text::printable(s, 48); }

bool is_final(const JobStatus& s) { return dds::is_final(s.state()); }
bool executing(const JobStatus& s) { return s.state() == crane_dds::JOB_EXECUTING; }

/// What the test's own participant sees on the bus, valid or not: the crane's telemetry against
/// its envelope, every job status, every plan and every controller status.
class BusRecorder {
 public:
  BusRecorder(dds::Participant& participant, const config::PlantConfig& config)
      : x_min_(config.crane.limits.rail_min_m - kRailSlackM),
        x_max_(config.crane.limits.rail_max_m + kRailSlackM),
        telemetry_(participant, dds::kTelemetryTopic,
                   dds::ReaderHooks<crane_dds::Telemetry>{
                       [this](const crane_dds::Telemetry& t, const auto&) { on_telemetry(t, ""); },
                       [this](const crane_dds::Telemetry& t, const Error& e) { on_telemetry(t, e.message); },
                       {},
                       {}}),
        statuses_(participant, dds::kJobStatusTopic,
                  dds::ReaderHooks<JobStatus>{[this](const JobStatus& s, const auto&) { on_status(s, ""); },
                                              [this](const JobStatus& s, const Error& e) { on_status(s, e.message); },
                                              {},
                                              {}}),
        plans_(participant, dds::kPlanTopic,
               dds::ReaderHooks<crane_dds::Plan>{
                   [this](const crane_dds::Plan& p, const auto&) { on_plan(p, ""); },
                   [this](const crane_dds::Plan& p, const Error& e) { on_plan(p, e.message); },
                   {},
                   {}}),
        controller_(participant, dds::kControllerStatusTopic,
                    dds::ReaderHooks<crane_dds::ControllerStatus>{
                        [this](const crane_dds::ControllerStatus& s, const auto&) {
                          std::lock_guard lock(mutex_);
                          controller_statuses_.push_back(s);
                        },
                        [this](const crane_dds::ControllerStatus&, const Error& e) {
                          std::lock_guard lock(mutex_);
                          invalid_controller_statuses_.push_back(e.message);
                        },
                        {},
                        {}}) {}

  struct Envelope {
    std::uint64_t samples = 0;     ///< the crane's samples (not the peer's)
    std::uint64_t violations = 0;  ///< out of the envelope, not finite or invalid
    std::string first_violation;
    std::uint64_t peer_valid = 0;    ///< the peer's samples that passed validation (must be 0)
    std::uint64_t peer_dropped = 0;  ///< the peer's (or undecodable) samples refused
    double x_lo = 1e9, x_hi = -1e9, v_max = 0.0;
  };
  Envelope envelope() const {
    std::lock_guard lock(mutex_);
    return envelope_;
  }

  struct Status {
    std::string job_id;  ///< raw bytes as received
    crane_dds::JobState state;
    std::string reason_code;
    std::string invalid;  ///< the validation error when the status itself was invalid
  };
  std::vector<Status> statuses() const {
    std::lock_guard lock(mutex_);
    return statuses_seen_;
  }
  /// Job ids of the plans seen, with the validation error of an invalid one.
  std::vector<std::pair<std::string, std::string>> plans() const {
    std::lock_guard lock(mutex_);
    return plans_seen_;
  }
  std::vector<crane_dds::ControllerStatus> controller_statuses() const {
    std::lock_guard lock(mutex_);
    return controller_statuses_;
  }
  /// The validation errors of the invalid controller statuses seen (the peer's).
  std::vector<std::string> invalid_controller_statuses() const {
    std::lock_guard lock(mutex_);
    return invalid_controller_statuses_;
  }

 private:
  void on_telemetry(const crane_dds::Telemetry& t, const std::string& invalid) {
    std::lock_guard lock(mutex_);
    Envelope& e = envelope_;
    const bool peer = t.sample_number() >= kPeerCounterBase || t.sample_number() == 0;  // 0: undecodable
    if (peer) {
      if (invalid.empty()) {
        ++e.peer_valid;
      } else {
        ++e.peer_dropped;
      }
      return;
    }
    ++e.samples;
    const double x = t.trolley_position_m(), v = t.trolley_speed_mps();
    if (std::isfinite(x)) {
      e.x_lo = std::min(e.x_lo, x);
      e.x_hi = std::max(e.x_hi, x);
    }
    if (std::isfinite(v)) e.v_max = std::max(e.v_max, std::abs(v));
    std::string problem;
    if (!invalid.empty()) {
      problem = "invalid telemetry from the crane: " + invalid;
    } else if (!(x >= x_min_ && x <= x_max_)) {
      problem = "position " + std::to_string(x) + " m off the rail";
    } else if (!(std::abs(v) <= kSpeedLimitMps)) {
      problem = "speed " + std::to_string(v) + " m/s";
    }
    if (problem.empty()) return;
    if (e.violations++ == 0) {
      e.first_violation = problem + " (sample " + std::to_string(t.sample_number()) + ", x " + std::to_string(x) +
                          " m, v " + std::to_string(v) + " m/s, swing " + std::to_string(t.swing_rad()) + " rad)";
    }
  }
  void on_status(const JobStatus& s, const std::string& invalid) {
    std::lock_guard lock(mutex_);
    statuses_seen_.push_back({s.job_id().to_string(), s.state(), s.reason_code().to_string(), invalid});
  }
  void on_plan(const crane_dds::Plan& p, const std::string& invalid) {
    std::lock_guard lock(mutex_);
    plans_seen_.push_back({p.job_id().to_string(), invalid});
  }

  const double x_min_, x_max_;
  mutable std::mutex mutex_;
  Envelope envelope_;
  std::vector<Status> statuses_seen_;
  std::vector<std::pair<std::string, std::string>> plans_seen_;
  std::vector<crane_dds::ControllerStatus> controller_statuses_;
  std::vector<std::string> invalid_controller_statuses_;
  // Readers last: their callbacks use the members above, and they go first.
  dds::Reader<crane_dds::TelemetryPubSubType> telemetry_;
  dds::Reader<crane_dds::JobStatusPubSubType> statuses_;
  dds::Reader<crane_dds::PlanPubSubType> plans_;
  dds::Reader<crane_dds::ControllerStatusPubSubType> controller_;
};

struct PeerRun {
  int code = -1;
  std::string output;
  double seconds = 0.0;
};

class HostileTest : public CraneSystemTest {
 protected:
  void SetUp() override {
    CraneSystemTest::SetUp();
    if (HasFatalFailure()) return;
    auto participant = dds::Participant::create(config_, "hostile-test", "mes");
    ASSERT_TRUE(participant.ok()) << participant.error().message;
    participant_ = std::move(participant).value();
    bus_ = std::make_unique<BusRecorder>(*participant_, config_);
    // The services see the recorder's readers before anything hostile happens.
    ASSERT_TRUE(eventually([&] { return bus_->envelope().samples > 10; }, 10.0)) << "no telemetry at the recorder";
  }

  void TearDown() override {
    const auto e = bus_ ? bus_->envelope() : BusRecorder::Envelope{};
    if (bus_) {
      std::cout << "[ ENVELOPE ] " << e.samples << " crane samples, x in [" << e.x_lo << ", " << e.x_hi
                << "] m, |v| <= " << e.v_max << " m/s; peer samples dropped " << e.peer_dropped << ", passed "
                << e.peer_valid << std::endl;
    }
    bus_.reset();
    participant_.reset();
    CraneSystemTest::TearDown();
  }

  /// Runs the peer to completion with `cases` (and `extra` arguments); its output goes to the
  /// test's log folder and to stdout.
  PeerRun run_peer(const std::vector<std::string>& cases, const std::vector<std::string>& extra = {},
                   double timeout_s = 90.0) {
    // Readers in this test's stack besides the services' own: the MES client reads telemetry,
    // controller and dispatcher status, the recorder telemetry, controller status and plans. The
    // peer waits for all of them, so that a volatile sample reaches every service (telemetry:
    // the controller, the MES and the recorder; the dispatcher reads the monitor stream).
    std::vector<std::string> args{"--profile",     profile_path(),          "--min-readers", "telemetry=3",
                                  "--min-readers", "controller_status=3",   "--min-readers", "dispatcher_status=2",
                                  "--min-readers", "plan=2"};
    for (const auto& c : cases) {
      args.push_back("--case");
      args.push_back(c);
    }
    args.insert(args.end(), extra.begin(), extra.end());
    PeerRun run;
    const double t0 = now_s();
    run.code = run_to_completion(peer_executable(), args, run.output, timeout_s);
    run.seconds = now_s() - t0;
    std::string name = "peer";
    for (const auto& c : cases) name += "." + c;
    std::ofstream(log_dir() + "/" + name.substr(0, 200) + ".log") << run.output;
    std::cout << run.output;
    report("peer_s." + (cases.size() == 1 ? cases.front() : cases.front() + "+"), run.seconds);
    return run;
  }

  /// The peer ran its cases to the end.
  void expect_peer_done(const PeerRun& run, const std::string& what) {
    EXPECT_EQ(run.code, 0) << "crane_hostile_peer " << what << " exited " << run.code << ":\n" << run.output;
  }

  /// Every service still runs; a dead one is reported and restarted (with the same plant file).
  void expect_services_alive(const std::string& after) {
    for (auto& s : services_) {
      if (s->running()) continue;
      const std::string name = s->name();
      ADD_FAILURE() << "crane-" << name << " died after " << after << "; the end of " << s->log_file() << ":\n"
                    << tail(s->log_file());
      const int n = ++restarts_[name] + 1;
      const auto special = service_config_.find(name);
      const std::string file = special == service_config_.end() ? plant_file_ : special->second;
      s = std::make_unique<ServiceProcess>(name, executable(name), std::vector<std::string>{"--config", file},
                                           log_dir() + "/" + name + "." + std::to_string(n) + ".log");
      if (name == "dispatcher") wait_for_dispatcher_process(s->pid());
    }
    if (restarts_.count("simulator") || restarts_.count("controller")) {
      eventually([&] { return bus_->envelope().samples > 0; }, 10.0);
    }
  }

  /// Waits until the MES hears the heartbeat of the dispatcher process `pid`.
  bool wait_for_dispatcher_process(pid_t pid) {
    const std::string suffix = "-" + std::to_string(pid);
    return eventually(
        [&] {
          const auto beat = mes_->dispatcher_status();
          if (!beat) return false;
          const std::string id = beat->dispatcher_id().to_string();
          return id.size() > suffix.size() && id.compare(id.size() - suffix.size(), suffix.size(), suffix) == 0;
        },
        15.0);
  }

  ServiceProcess& service(const std::string& name) {
    for (auto& s : services_) {
      if (s->name() == name) return *s;
    }
    throw std::runtime_error("no service " + name);
  }

  /// The crane stayed in its envelope, and no telemetry of the peer passed validation.
  void expect_envelope_held(const std::string& after) {
    const auto e = bus_->envelope();
    EXPECT_EQ(e.violations, 0u) << "after " << after << ": the crane left its envelope (rail +-" << kRailSlackM
                                << " m, " << kSpeedLimitMps << " m/s) " << e.violations
                                << " times; first: " << e.first_violation;
    EXPECT_EQ(e.peer_valid, 0u) << "after " << after << ": the peer's telemetry passed validation";
  }

  std::optional<JobStatus> wait_final(const std::string& id, double timeout_s) {
    auto s = mes_->wait_final(id, timeout_s);
    if (s && is_final(*s)) return s;
    return std::nullopt;
  }
  void expect_succeeds(const std::string& id, double timeout_s = 40.0) {
    const auto s = wait_final(id, timeout_s);
    ASSERT_TRUE(s.has_value()) << "job '" << id << "' did not end within " << timeout_s << " s";
    EXPECT_EQ(s->state(), crane_dds::JOB_SUCCEEDED) << id << ": " << dds::to_string(s->state()) << " "
                                                    << s->reason_code().to_string() << ": "
                                                    << s->reason_text().to_string();
  }
  /// Submits a valid job and expects it to succeed.
  void expect_valid_job_succeeds(const std::string& id, double target_m) {
    ASSERT_TRUE(mes_->submit(job(id, target_m))) << id;
    expect_succeeds(id);
  }
  void expect_rejected(const std::string& id, const std::string& code, double timeout_s = 10.0) {
    const auto s = wait_final(id, timeout_s);
    ASSERT_TRUE(s.has_value()) << "no final status for the hostile job '" << id << "' within " << timeout_s << " s";
    EXPECT_EQ(s->state(), crane_dds::JOB_REJECTED) << id << ": " << dds::to_string(s->state());
    EXPECT_EQ(s->reason_code().to_string(), code) << id << ": " << s->reason_text().to_string();
    std::cout << "[ REJECTED ] " << id << ": " << s->reason_code().to_string() << ": "
              << s->reason_text().to_string() << std::endl;
  }
  /// No status (valid or not) for any job but `allowed`, and no invalid status at all.
  void expect_statuses_only_for(const std::set<std::string>& allowed) {
    for (const auto& s : bus_->statuses()) {
      EXPECT_TRUE(allowed.count(s.job_id)) << "a status for job '" << printable(s.job_id) << "' ("
                                           << dds::to_string(s.state) << " " << printable(s.reason_code)
                                           << ") that is none of the test's";
      EXPECT_TRUE(s.invalid.empty()) << "an invalid status for '" << printable(s.job_id) << "': " << s.invalid;
    }
  }

  /// Starts a 0 -> 0.9 m job and waits until it executes.
  /// A job that runs while the peer writes: 0 -> 0.9 m at `vmax_mps` (a slower one runs longer).
  void start_carrier(const std::string& id, double vmax_mps = 0.3) {
    ASSERT_TRUE(mes_->submit(job(id, 0.9, 0.4, vmax_mps)));
    const auto s = mes_->wait_status(id, [](const JobStatus& st) { return executing(st) || is_final(st); }, 20.0);
    ASSERT_TRUE(s && executing(*s)) << "the carrier job did not start: "
                                    << (s ? dds::to_string(s->state()) : std::string("no status"));
  }
  /// The carrier was still running when the hostile samples had all been delivered.
  void expect_still_running(const std::string& id, const std::string& after) {
    const auto s = mes_->status(id);
    EXPECT_TRUE(s && !is_final(*s)) << "the carrier job had ended before the peer finished (" << after
                                    << "): the case did not test a running job";
  }
  void expect_no_emergency_latch() {
    ASSERT_TRUE(eventually([&] { return mes_->dispatcher_status().has_value(); }, 5.0));
    const auto beat = mes_->dispatcher_status();
    EXPECT_EQ(beat->emergency_stopped_cranes().size(), 0u) << "a crane is emergency-stopped at the dispatcher";
    ASSERT_TRUE(eventually([&] { return mes_->controller_status(config_.crane.id).has_value(); }, 5.0));
    const auto controller = mes_->controller_status(config_.crane.id);
    EXPECT_NE(controller->state(), crane_dds::CONTROLLER_EMERGENCY_STOP) << "the controller latched an emergency stop";
  }
  /// The number of lines of `log` that say a sample of `topic` was dropped: by validation
  /// (dds::Reader), or before (Fast DDS's reader history refuses a sample larger than the type's
  /// bound outright, and logs it without the topic's name).
  static std::size_t dropped_lines(const std::string& log, const std::string& topic) {
    const std::string text = read_file(log);
    return count_of(text, "dropped an invalid sample on " + topic) +
           count_of(text, "is larger than the history payload size");
  }

  void report(const std::string& key, double value) {
    std::cout << "[ MEASURE  ] " << key << " = " << value << std::endl;
    RecordProperty(key, std::to_string(value));
  }

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<BusRecorder> bus_;
  std::map<std::string, int> restarts_;
};

/// The stage times and cruise speed plan::make_trajectory gives the stranger's plan (0 -> 3 m,
/// T = 0.5 s, k = 4000, cable 0.4 m), as "--plan-times TF1,TF2,TOTAL,CRUISE".
std::vector<std::string> beyond_rail_plan_times() {
  plan::Task task;
  task.start_m = 0.0;
  task.target_m = 3.0;
  task.cable_start_m = task.cable_travel_m = task.cable_end_m = 0.4;
  plan::RampShape ramp;
  ramp.duration_s = 0.5;
  ramp.k = 4000.0;
  ramp.direction = 1.0;
  ramp.cable_from_m = ramp.cable_to_m = 0.4;
  ramp.gravity_mps2 = 9.81;
  const plan::Trajectory t(task, ramp, ramp);
  std::ostringstream s;
  s.precision(12);
  s << t.tf1_s() << "," << t.tf2_s() << "," << t.duration_s() << "," << std::abs(t.cruise_speed_mps());
  std::cout << "[ PLAN     ] stranger's plan: tf1, tf2, total [s], cruise [m/s] = " << s.str() << std::endl;
  return {"--plan-times", s.str()};
}

bool tracked(const std::vector<crane_dds::ControllerStatus>& statuses, const std::string& prefix) {
  return std::any_of(statuses.begin(), statuses.end(), [&](const crane_dds::ControllerStatus& s) {
    return s.job_id().to_string().rfind(prefix, 0) == 0 &&
           (s.state() == crane_dds::CONTROLLER_TRACKING || s.state() == crane_dds::CONTROLLER_SETTLING);
  });
}

/// The stranger's plan through a region (HostileFloorTest): a swing-free plan along the runway from
/// (x, 0) to (x, 1.2) m at the 0.4 m park cable, planned here with the plant's own limits so that
/// it passes every check of the controller but the floor's; the peer's arguments for it.
std::vector<std::string> through_region_plan_args(const config::PlantConfig& config, double x_m) {
  plan::PlanarTask task;
  task.start_x_m = task.target_x_m = x_m;
  task.target_y_m = 1.2;
  task.cable_start_m = task.cable_travel_m = task.cable_end_m = 0.4;
  const auto path = plan::plan_path(task, config.crane.limits, config.crane.bridge->runway, config.planner);
  if (!path) {
    ADD_FAILURE() << "the stranger's plan: " << path.error().message;
    return {};
  }
  const plan::Trajectory& t = path->trajectory();
  std::ostringstream times, ramp, where;
  times.precision(12);
  ramp.precision(12);
  times << t.tf1_s() << "," << t.tf2_s() << "," << t.duration_s() << "," << std::abs(t.cruise_speed_mps());
  ramp << path->plan().accel.duration_s << "," << path->plan().accel.k;
  where << x_m << ",0," << x_m << ",1.2," << config.crane.bridge->runway.bridge_speed_max_mps;
  std::cout << "[ PLAN     ] stranger's plan through a region: T, k = " << ramp.str() << "; tf1, tf2, total, cruise = "
            << times.str() << std::endl;
  return {"--plan-times", times.str(), "--plan-ramp", ramp.str(), "--plan-path", where.str(), "--crane", config.crane.id};
}

}  // namespace

// ------------------------------------------------------------------------ crane/job_request

// To the dispatcher, one case at a time: the echoable ones are rejected with their code, the
// others dropped without a status; the dispatcher stays up and the next job runs.
TEST_F(HostileTest, JobRequestsAreRejectedOrDropped) {
  struct Expected {
    const char* peer_case;
    const char* echoed_id;  ///< nullptr: dropped, no status
    const char* code;
  };
  const std::vector<Expected> expected{
      {"job_request_invalid_utf8_id", nullptr, nullptr},
      {"job_request_invalid_utf8_crane", "hostile-utf8-crane", "bad_crane_id"},
      {"job_request_huge_id", nullptr, nullptr},
      {"job_request_control_chars_id", nullptr, nullptr},
      {"job_request_nan_target", "hostile-nan-target", "bad_field"},
      {"job_request_nan_bridge_target", "hostile-nan-bridge", "bad_field"},
      {"job_request_inf_speed", "hostile-inf-speed", "bad_field"},
      {"job_request_huge_priority", "hostile-huge-priority", "bad_field"},
  };
  std::set<std::string> allowed{"after-job-requests"};
  for (const auto& e : expected) {
    const PeerRun run = run_peer({e.peer_case});
    expect_peer_done(run, e.peer_case);
    expect_services_alive(e.peer_case);
    if (e.echoed_id != nullptr) {
      expect_rejected(e.echoed_id, e.code);
      allowed.insert(e.echoed_id);
    }
    expect_services_alive(std::string(e.peer_case) + " (after its status)");
  }
  expect_valid_job_succeeds("after-job-requests", 0.3);
  expect_services_alive("the valid job");
  expect_statuses_only_for(allowed);
  expect_envelope_held("the job requests");
  if (!restarts_.count("dispatcher")) {
    EXPECT_GE(dropped_lines(service("dispatcher").log_file(), "crane/job_request"), expected.size())
        << "the dispatcher did not log every dropped request";
  }
}

// ------------------------------------------------------------------------ crane/stop_command

// To the dispatcher and the controller while a job runs: a cancel with a 100 kB id that starts
// with the running job's, a stop of kind 77 for it, an emergency stop of "lab-crane\xff", a
// reset of "lab-crane\xff" and one naming a 100 kB person. None stops anything: the running job
// succeeds, nothing is latched, the next job runs.
TEST_F(HostileTest, StopCommandsDoNotStopTheRunningJob) {
  start_carrier("carrier");
  const PeerRun run = run_peer({"stop_command_huge_job_id", "stop_command_bad_kind", "stop_command_invalid_utf8_crane",
                                "reset_command_invalid_utf8_crane", "reset_command_huge_person"},
                               {"--job-id", "carrier"});
  expect_peer_done(run, "stop commands");
  expect_still_running("carrier", "stop commands");
  expect_services_alive("the stop commands");
  expect_succeeds("carrier");
  expect_no_emergency_latch();
  expect_valid_job_succeeds("after-stops", 0.3);
  expect_services_alive("the valid job");
  expect_statuses_only_for({"carrier", "after-stops"});
  expect_envelope_held("the stop commands");
  // Both readers saw them (kind 77 and the bad crane id are logged; the 100 kB cancel, whose key
  // is short, leaves no trace in Fast DDS 2.9: it never reaches the application).
  for (const char* s : {"dispatcher", "controller"}) {
    if (restarts_.count(s)) continue;
    EXPECT_GE(dropped_lines(service(s).log_file(), "crane/stop_command"), 2u) << s << " did not log the stop commands";
    EXPECT_GE(dropped_lines(service(s).log_file(), "crane/reset_command"), 1u) << s << " did not log the bad resets";
  }
}

// ------------------------------------------------------------------------ crane/plan_request

// To the planner: a request with a 100 kB job id, and one with NaN start, cable and speed. The
// planner drops both (no plan for either) and plans the next job.
TEST_F(HostileTest, PlanRequestsAreDroppedByThePlanner) {
  for (const char* c : {"plan_request_huge_id", "plan_request_nan"}) {
    const PeerRun run = run_peer({c});
    expect_peer_done(run, c);
    expect_services_alive(c);
  }
  expect_valid_job_succeeds("after-plan-requests", 0.3);
  expect_services_alive("the valid job");
  for (const auto& [id, invalid] : bus_->plans()) {
    EXPECT_EQ(id, "after-plan-requests") << "the planner answered a hostile request: plan for '" << printable(id)
                                         << "'" << (invalid.empty() ? "" : " (invalid: " + invalid + ")");
  }
  expect_statuses_only_for({"after-plan-requests"});
  expect_envelope_held("the plan requests");
  if (!restarts_.count("planner")) {
    EXPECT_GE(dropped_lines(service("planner").log_file(), "crane/plan_request"), 2u)
        << "the planner did not log the dropped requests";
  }
}

// ------------------------------------------------------------------------------ crane/plan

// To the dispatcher while a job runs: a "plan" for the running job with 8192 samples (590 kB,
// twice the bound of 4096; 100 000 samples, 7.2 MB, are dropped the same way but take the peer
// over a minute to send under the sanitizers). Dropped: the job runs on and succeeds, as does
// the next.
TEST_F(HostileTest, OversizedPlanDoesNotDisturbTheRunningJob) {
  // A plan of 8192 points of 14 numbers is 0.9 MB; under a sanitizer the peer takes some 7 s to
  // write it out to readers that refuse it, so the carrier moves slowly (about 9 s).
  start_carrier("carrier", 0.12);
  const PeerRun run = run_peer({"plan_huge_samples"}, {"--job-id", "carrier"});
  // Not acknowledged (exit 3) is acceptable: a reader may discard a sample that large unread.
  EXPECT_TRUE(run.code == 0 || run.code == 3) << "crane_hostile_peer exited " << run.code << ":\n" << run.output;
  expect_still_running("carrier", "plan_huge_samples");
  expect_services_alive("plan_huge_samples");
  expect_succeeds("carrier");
  expect_valid_job_succeeds("after-huge-plan", 0.3);
  expect_services_alive("the valid job");
  expect_statuses_only_for({"carrier", "after-huge-plan"});
  expect_envelope_held("the oversized plan");
}

// ---------------------------------------------------------------------------- crane/execute

// To the controller, from a stranger (not the supervising dispatcher): 0 -> 3 m on the 1 m rail
// with T = 0.5 s ramps of k = 4000 (56 degrees of swing mid-ramp, the sign condition broken: with
// the exact model the trolley speeds up and slows down again within each ramp and cruises at
// 0.27 m/s for 11 s), consistent in itself so that it passes the DDS checks. Not executed: the
// crane does not move, the next job runs.
TEST_F(HostileTest, StrangersPlanBeyondTheRailIsNotExecuted) {
  std::vector<std::string> extra = beyond_rail_plan_times();
  extra.insert(extra.end(), {"--job-id", "hostile-beyond-rail"});
  const PeerRun run = run_peer({"execute_beyond_rail"}, extra);
  expect_peer_done(run, "execute_beyond_rail");
  expect_services_alive("execute_beyond_rail");
  // The controller takes its plans in order: once the next job has run, the stranger's was handled.
  expect_valid_job_succeeds("after-stranger", 0.3);
  expect_services_alive("the valid job");
  EXPECT_FALSE(tracked(bus_->controller_statuses(), "hostile-beyond-rail"))
      << "the controller executed the stranger's plan";
  EXPECT_EQ(count_of(read_file(service("controller").log_file()), "job 'hostile-beyond-rail': tracking"), 0u);
  expect_statuses_only_for({"after-stranger"});
  expect_envelope_held("the stranger's plan");
}

// The same plan, twice, from a stranger that first sends dispatcher heartbeats at 10 Hz (so that
// it is the last supervisor the controller heard when the plan comes). The controller's own check
// against the crane's limits must refuse it: refusals counts it, refused_job_id names it, the code
// is plan_rejected_by_controller; nothing moves; the dispatcher ignores the refusal of a job it
// does not know and runs the next job.
TEST_F(HostileTest, FakeSupervisorsPlanBeyondTheRailIsRefusedByTheController) {
  ASSERT_TRUE(eventually([&] { return mes_->controller_status(config_.crane.id).has_value(); }, 10.0))
      << "no status from the controller";
  const auto before = mes_->controller_status(config_.crane.id);
  std::vector<std::string> extra = beyond_rail_plan_times();
  extra.insert(extra.end(), {"--job-id", "hostile-supervised"});
  const PeerRun run = run_peer({"execute_beyond_rail_supervised"}, extra);
  expect_peer_done(run, "execute_beyond_rail_supervised");
  expect_services_alive("execute_beyond_rail_supervised");
  const bool refused = eventually(
      [&] {
        for (const auto& s : bus_->controller_statuses()) {
          if (s.refusals() > before->refusals() && s.refused_job_id().to_string().rfind("hostile-supervised-", 0) == 0 &&
              s.refusal_code().to_string() == "plan_rejected_by_controller") {
            std::cout << "[ REFUSED  ] " << s.refused_job_id().to_string() << ": " << s.refusal_text().to_string()
                      << std::endl;
            return true;
          }
        }
        return false;
      },
      5.0);
  EXPECT_TRUE(refused) << "no controller status reports the refusal of the fake supervisor's plan (refusals before "
                       << before->refusals() << ", now "
                       << (mes_->controller_status(config_.crane.id) ? mes_->controller_status(config_.crane.id)->refusals()
                                                                     : 0u)
                       << ")";
  expect_valid_job_succeeds("after-fake-supervisor", 0.3);
  expect_services_alive("the valid job");
  EXPECT_FALSE(tracked(bus_->controller_statuses(), "hostile-supervised"))
      << "the controller executed the fake supervisor's plan";
  expect_statuses_only_for({"after-fake-supervisor"});
  expect_envelope_held("the fake supervisor's plan");
}

// ------------------------------------------------------------------------ crane/actuator_command

// To the simulator, at 200 Hz for 0.5 s each, between the controller's own commands: a NaN
// trolley force, then 1e9 N, then a NaN bridge force. Ignored: the idle crane stays put, its telemetry stays finite.
TEST_F(HostileTest, OutOfRangeActuatorCommandsDoNotMoveTheCrane) {
  for (const char* c : {"actuator_nan_force", "actuator_huge_force", "actuator_nan_bridge_force"}) {
    const PeerRun run = run_peer({c});
    expect_peer_done(run, c);
    expect_services_alive(c);
    // The next telemetry samples show the result of the commands.
    const auto n = bus_->envelope().samples;
    EXPECT_TRUE(eventually([&] { return bus_->envelope().samples > n + 50; }, 5.0)) << "no telemetry after " << c;
    expect_envelope_held(c);
  }
  expect_valid_job_succeeds("after-actuator", 0.3);
  expect_services_alive("the valid job");
  expect_statuses_only_for({"after-actuator"});
  expect_envelope_held("the actuator commands");
}

// ------------------------------------------------------------------------------ crane/telemetry

// To the controller and the MES while a job runs: telemetry of "lab-crane" with NaN position and
// swing at 500 Hz for 0.5 s; to the dispatcher the same on its monitor stream at 50 Hz. Dropped
// everywhere: the job succeeds (within the
// dispatcher's tolerance), the MES never sees the samples, the next job runs.
TEST_F(HostileTest, NonFiniteTelemetryDoesNotDisturbTheMove) {
  start_carrier("carrier");
  const PeerRun run = run_peer({"telemetry_nan", "telemetry_monitor_nan", "telemetry_nan_bridge"});
  expect_peer_done(run, "telemetry_nan, telemetry_monitor_nan, telemetry_nan_bridge");
  expect_still_running("carrier", "telemetry_nan");
  expect_services_alive("telemetry_nan");
  const auto latest = mes_->latest_telemetry(config_.crane.id);
  ASSERT_TRUE(latest.has_value());
  EXPECT_TRUE(std::isfinite(latest->trolley_position_m()) && std::isfinite(latest->swing_rad()))
      << "the MES holds non-finite telemetry";
  expect_succeeds("carrier");
  expect_valid_job_succeeds("after-telemetry", 0.3);
  expect_services_alive("the valid job");
  expect_statuses_only_for({"carrier", "after-telemetry"});
  expect_envelope_held("the NaN telemetry");
  EXPECT_GT(bus_->envelope().peer_dropped, 0u) << "the recorder saw none of the peer's telemetry";
}

// ------------------------------------------------------------------ controller, planner, dispatcher status

// While a job runs: controller statuses of "lab-crane" with NaN fields, a 100 kB job id (FAULT),
// state 99 and a bad crane id (to the dispatcher and the MES); planner heartbeats with bad ids,
// beat 0 and a stamp before 1970 (to the dispatcher); dispatcher heartbeats with a bad id and the
// largest beat, a 100 kB id, beat 0, a sequence length of 2^32 - 1 with nothing behind it and 65
// stopped cranes (to the controller and the MES). None of them reaches a core: the job succeeds,
// the controller stays supervised, nothing is latched, the next job runs.
TEST_F(HostileTest, GarbageStatusesDoNotDisturbTheMove) {
  start_carrier("carrier");
  const PeerRun run = run_peer({"controller_status_garbage", "planner_status_garbage", "dispatcher_status_garbage"},
                               {"--job-id", "carrier"});
  expect_peer_done(run, "status garbage");
  expect_still_running("carrier", "status garbage");
  expect_services_alive("the status garbage");
  const auto controller = mes_->controller_status(config_.crane.id);
  ASSERT_TRUE(controller.has_value());
  EXPECT_TRUE(controller->supervised()) << "the controller lost its supervision";
  expect_succeeds("carrier");
  expect_no_emergency_latch();
  expect_valid_job_succeeds("after-statuses", 0.3);
  expect_services_alive("the valid job");
  expect_statuses_only_for({"carrier", "after-statuses"});
  expect_envelope_held("the status garbage");
  if (!restarts_.count("dispatcher")) {
    EXPECT_GE(dropped_lines(service("dispatcher").log_file(), "crane/controller_status"), 3u)
        << "the dispatcher did not log the controller-status garbage";
  }
  // What the test's own controller-status reader made of the garbage (for the report).
  for (const auto& e : bus_->invalid_controller_statuses()) std::cout << "[ DROPPED  ] " << e << std::endl;
}

// ------------------------------------------------------------------------------ the crash loop

// The peer holds every hostile job request on the transient-local request topic (its writer stays
// alive). The dispatcher is killed (SIGKILL) and restarted with its job store, twice: each restarted
// dispatcher is handed the same requests again, drops or rejects them, stays up and runs a job.
class HostileCrashLoopTest : public HostileTest {
 protected:
  void SetUp() override {
    // The dispatcher's plant file goes where CraneSystemTest::SetUp puts the logs; its job store
    // is the fixture's (dispatcher.jobs.sqlite there), kept across the restarts.
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string dir =
        std::string(CRANE_IT_BINARY_DIR) + "/logs/" + info->test_suite_name() + "." + info->name();
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::string text = read_file(config_path());
    const std::string from = "profile_file: ../../configs/";
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos);
    text.replace(at, from.size(), "profile_file: " CRANE_IT_SOURCE_DIR "/../../configs/");
    const std::string plant = dir + "/plant.yaml";
    std::ofstream(plant) << text;
    service_config_["dispatcher"] = plant;
    HostileTest::SetUp();
  }
  void TearDown() override {
    if (peer_) {
      EXPECT_EQ(peer_->stop(10.0), 0) << "crane_hostile_peer did not exit cleanly on SIGTERM";
    }
    peer_.reset();
    HostileTest::TearDown();
  }

  /// Kills the dispatcher and starts it again with the same plant file; returns the new process.
  ServiceProcess& restart_dispatcher(int n) {
    for (auto& s : services_) {
      if (s->name() != "dispatcher") continue;
      s->kill_hard();
      s = std::make_unique<ServiceProcess>("dispatcher", executable("dispatcher"),
                                           std::vector<std::string>{"--config", service_config_.at("dispatcher")},
                                           log_dir() + "/dispatcher.restart-" + std::to_string(n) + ".log");
      return *s;
    }
    throw std::runtime_error("no dispatcher");
  }

  std::unique_ptr<ServiceProcess> peer_;
};

TEST_F(HostileCrashLoopTest, RestartedDispatcherReadsTheHeldHostileRequestsAndStaysUp) {
  const std::vector<std::pair<std::string, std::string>> echoed{{"hostile-utf8-crane", "bad_crane_id"},
                                                                {"hostile-nan-target", "bad_field"},
                                                                {"hostile-nan-bridge", "bad_field"},
                                                                {"hostile-inf-speed", "bad_field"},
                                                                {"hostile-huge-priority", "bad_field"}};
  constexpr std::size_t kHostileRequests = 8;  // every job_request_* case of the peer
  const std::string peer_log = log_dir() + "/peer.hold.log";
  peer_ = std::make_unique<ServiceProcess>(
      "hostile-peer", peer_executable(),
      std::vector<std::string>{"--profile", profile_path(), "--case", "job_request_all", "--hold-s", "120"}, peer_log);
  ASSERT_TRUE(eventually([&] { return read_file(peer_log).find("holding the writers") != std::string::npos; }, 60.0))
      << "the peer did not get its requests acknowledged:\n"
      << read_file(peer_log);
  for (const auto& [id, code] : echoed) expect_rejected(id, code);
  expect_services_alive("the held requests");
  expect_valid_job_succeeds("before-crash", 0.3);

  std::set<std::string> allowed{"before-crash"};
  for (const auto& [id, code] : echoed) allowed.insert(id);
  for (int n = 1; n <= 2; ++n) {
    const double t0 = now_s();
    ServiceProcess& dispatcher = restart_dispatcher(n);
    ASSERT_TRUE(wait_for_dispatcher_process(dispatcher.pid())) << "the restarted dispatcher is not heard";
    // It reads every held request again (the peer's writer is alive) and drops or rejects it.
    const bool read_all = eventually(
        [&] { return !dispatcher.running() || dropped_lines(dispatcher.log_file(), "crane/job_request") >= kHostileRequests; },
        20.0);
    report("restart_" + std::to_string(n) + "_requests_read_s", now_s() - t0);
    ASSERT_TRUE(dispatcher.running()) << "the restarted dispatcher died on the held requests (restart " << n
                                      << "); the end of its log:\n"
                                      << tail(dispatcher.log_file());
    EXPECT_TRUE(read_all) << "restart " << n << ": the dispatcher logged "
                          << dropped_lines(dispatcher.log_file(), "crane/job_request") << " dropped requests, "
                          << kHostileRequests << " held";
    const std::string id = "after-restart-" + std::to_string(n);
    allowed.insert(id);
    expect_valid_job_succeeds(id, n % 2 == 1 ? 0.0 : 0.3);
    EXPECT_TRUE(dispatcher.running()) << "restart " << n << ": the dispatcher died; log:\n" << tail(dispatcher.log_file());
    for (const auto& [hid, code] : echoed) {
      const auto s = mes_->status(hid);
      ASSERT_TRUE(s.has_value()) << hid;
      EXPECT_EQ(s->state(), crane_dds::JOB_REJECTED) << hid << " after restart " << n;
      EXPECT_EQ(s->reason_code().to_string(), code) << hid << " after restart " << n;
    }
    report("restart_" + std::to_string(n) + "_cycle_s", now_s() - t0);
  }
  expect_services_alive("the restarts");
  expect_statuses_only_for(allowed);
  expect_envelope_held("the crash loop");
  EXPECT_TRUE(peer_->running()) << "the peer stopped holding its requests:\n" << read_file(peer_log);
}

// ------------------------------------------------------------------------ a floor (transport orders)

/// The hall of the transport-order tests (lab-hall-it.yaml): a crane with a bridge over a floor
/// with blocked regions.
class HostileFloorTest : public HostileTest {
 protected:
  HostileFloorTest() { plant_file_ = CRANE_IT_SOURCE_DIR "/lab-hall-it.yaml"; }
};

// A fake supervisor's plan that is swing-free and within every limit of the crane, but carries
// the load under the machine (0-0.6 x 0.6-0.9 m, 1 m tall, under a 1.2 m hoist): the controller's
// check against the floor refuses it and names the region; nothing moves; the next job runs.
TEST_F(HostileFloorTest, FakeSupervisorsPlanThroughABlockedRegionIsRefusedByTheController) {
  crane_dds::JobRequest to_start = job("to-start", 0.3);
  ASSERT_TRUE(mes_->submit(to_start));
  expect_succeeds("to-start", 60.0);
  ASSERT_TRUE(eventually([&] { return mes_->controller_status(config_.crane.id).has_value(); }, 10.0));
  const auto before = mes_->controller_status(config_.crane.id);
  std::vector<std::string> extra = through_region_plan_args(config_, 0.3);
  ASSERT_FALSE(extra.empty());
  extra.insert(extra.end(), {"--job-id", "hostile-region"});
  const PeerRun run = run_peer({"execute_through_region_supervised"}, extra);
  expect_peer_done(run, "execute_through_region_supervised");
  expect_services_alive("execute_through_region_supervised");
  std::string text;
  const bool refused = eventually(
      [&] {
        for (const auto& s : bus_->controller_statuses()) {
          if (s.refusals() > before->refusals() && s.refused_job_id().to_string().rfind("hostile-region-", 0) == 0 &&
              s.refusal_code().to_string() == "plan_rejected_by_controller") {
            text = s.refusal_text().to_string();
            return true;
          }
        }
        return false;
      },
      5.0);
  ASSERT_TRUE(refused) << "no controller status reports the refusal of the plan through the region";
  std::cout << "[ REFUSED  ] " << text << std::endl;
  EXPECT_NE(text.find("machine"), std::string::npos) << "the refusal names the region: " << text;
  EXPECT_FALSE(tracked(bus_->controller_statuses(), "hostile-region"))
      << "the controller executed the plan through the region";
  expect_valid_job_succeeds("after-region", 0.6);
  expect_services_alive("the valid job");
}

}  // namespace crane::it
