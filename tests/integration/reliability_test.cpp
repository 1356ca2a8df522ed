// Reliability of the DDS system (issue 4): lost links, killed components, a killed dispatcher
// with its job store, graceful shutdown, several cranes and overload. The real service executables
// run as child processes on a loopback DDS domain of their own (CRANE_DOMAIN_ID per CTest test);
// every wait polls a condition with a timeout.
#include <signal.h>
#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "crane/store/job_store.h"
#include "crane/dds/convert.h"
#include "crane/dds/participant.h"
#include "system_fixture.h"

namespace crane::it {
namespace {

namespace fs = std::filesystem;
using crane_dds::JobStatus;

/// VmRSS of a process [kB], 0 when unknown.
long rss_kb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return 0;
}

/// The /dev/shm files a process has mapped (Fast DDS shared-memory segments and port files).
std::set<std::string> shm_files_of(pid_t pid) {
  std::set<std::string> out;
  std::ifstream in("/proc/" + std::to_string(pid) + "/maps");
  std::string line;
  while (std::getline(in, line)) {
    const auto at = line.find("/dev/shm/");
    if (at == std::string::npos) continue;
    std::string path = line.substr(at);
    if (const auto del = path.find(" (deleted)"); del != std::string::npos) path.resize(del);
    out.insert(path);
  }
  return out;
}

/// Collects samples of one topic through the test's own participant.
template <typename PubSubType>
class Recorder {
 public:
  using Sample = typename PubSubType::type;
  Recorder(dds::Participant& participant, const dds::TopicSpec& spec)
      : reader_(participant, spec, [this](const Sample& s) {
          std::lock_guard lock(mutex_);
          samples_.push_back({now_s(), s});
        }) {}
  std::vector<std::pair<double, Sample>> since(double t0) const {
    std::lock_guard lock(mutex_);
    std::vector<std::pair<double, Sample>> out;
    for (const auto& s : samples_) {
      if (s.first >= t0) out.push_back(s);
    }
    return out;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<std::pair<double, Sample>> samples_;
  dds::Reader<PubSubType> reader_;
};

class ReliabilityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_NE(std::getenv("CRANE_DOMAIN_ID"), nullptr) << "run through ctest: each test gets its own domain";
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    log_dir_ = std::string(CRANE_IT_BINARY_DIR) + "/logs/" + info->test_suite_name() + "." + info->name();
    fs::remove_all(log_dir_);
    fs::create_directories(log_dir_);
  }

  void TearDown() override {
    recorder_participant_reset();
    mes_.reset();
    for (auto it = order_.rbegin(); it != order_.rend(); ++it) {
      ServiceProcess& p = *services_.at(*it);
      if (p.pid() <= 0) continue;
      EXPECT_EQ(p.stop(10.0), 0) << *it << " did not exit cleanly on SIGTERM; log: " << p.log_file();
    }
    services_.clear();
  }
  virtual void recorder_participant_reset() {}

  /// Writes a plant file into the log folder: tests/integration/`base` with `edits` (text
  /// replacements) and `append` added, the profile path made absolute.
  std::string plant(const std::string& name, const std::string& base,
                    const std::vector<std::pair<std::string, std::string>>& edits = {},
                    const std::string& append = "") {
    std::string text = read_file(std::string(CRANE_IT_SOURCE_DIR) + "/" + base);
    auto replace = [&](const std::string& from, const std::string& to) {
      const auto at = text.find(from);
      EXPECT_NE(at, std::string::npos) << "'" << from << "' not in " << base;
      if (at != std::string::npos) text.replace(at, from.size(), to);
    };
    replace("profile_file: ../../configs/", "profile_file: " CRANE_IT_SOURCE_DIR "/../../configs/");
    for (const auto& [from, to] : edits) replace(from, to);
    text += append;
    const std::string path = log_dir_ + "/" + name;
    std::ofstream(path) << text;
    return path;
  }

  /// Starts (or restarts) the service `key` (e.g. "controller" or "controller-b").
  ServiceProcess& start(const std::string& key, const std::string& service, const std::string& plant_file,
                        const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args{"--config", plant_file};
    args.insert(args.end(), extra.begin(), extra.end());
    const int n = ++starts_[key];
    const std::string log = log_dir_ + "/" + key + (n > 1 ? "." + std::to_string(n) : "") + ".log";
    if (!services_.count(key)) order_.push_back(key);
    services_[key] = std::make_unique<ServiceProcess>(key, executable(service), args, log);
    launch_[key] = {service, plant_file, extra};
    return *services_[key];
  }
  ServiceProcess& restart(const std::string& key) {
    const auto l = launch_.at(key);
    return start(key, l.service, l.plant, l.extra);
  }
  /// The four services of a one-crane plant.
  void start_stack(const std::string& plant_file) {
    for (const char* s : {"simulator", "controller", "planner", "dispatcher"}) start(s, s, plant_file);
    connect_mes(plant_file);
  }
  void connect_mes(const std::string& plant_file) {
    auto config = config::load_plant_config(plant_file);
    ASSERT_TRUE(config.ok()) << config.error().message;
    config_ = *config;
    auto client = client::CraneClient::create(config_);
    ASSERT_TRUE(client.ok()) << client.error().message;
    mes_ = std::move(client).value();
    ASSERT_TRUE(mes_->wait_for_dispatcher(15.0)) << "no dispatcher";
    ASSERT_TRUE(mes_->wait_for_telemetry(15.0)) << "no telemetry";
  }
  ServiceProcess& service(const std::string& key) { return *services_.at(key); }

  crane_dds::JobRequest job(const std::string& id, double target_m, const std::string& crane = "",
                            double cable_m = 0.4) const {
    crane_dds::JobRequest r;
    r.job_id(id);
    r.crane_id(crane.empty() ? config_.crane.id : crane);
    r.target_position_m(target_m);
    r.cable_travel_m(cable_m);
    r.cable_drop_m(cable_m);
    r.max_speed_mps(0.3);
    r.alpha_s_per_rad(5.0);
    r.submitter("reliability-test");
    return r;
  }

  std::optional<JobStatus> wait_for(const std::string& id, const std::function<bool(const JobStatus&)>& done,
                                    double timeout_s) {
    auto s = mes_->wait_status(id, done, timeout_s);
    if (s && done(*s)) return s;
    return std::nullopt;
  }
  std::optional<JobStatus> wait_final(const std::string& id, double timeout_s) {
    return wait_for(id, [](const JobStatus& s) { return dds::is_final(s.state()); }, timeout_s);
  }
  /// The job stays non-final (queued) for `duration_s`.
  bool stays_queued(const std::string& id, double duration_s) {
    const double end = now_s() + duration_s;
    while (now_s() < end) {
      const auto s = mes_->status(id);
      if (!s || s->state() != crane_dds::JOB_QUEUED) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
  }
  void expect_succeeds(const std::string& id, double timeout_s = 40.0) {
    const auto s = wait_final(id, timeout_s);
    ASSERT_TRUE(s.has_value()) << "job '" << id << "' did not end";
    EXPECT_EQ(s->state(), crane_dds::JOB_SUCCEEDED)
        << id << ": " << dds::to_string(s->state()) << " " << s->reason_code().to_string() << ": " << s->reason_text().to_string();
  }
  /// Waits for the job to fail with `code`; returns the seconds since `t0` (or -1).
  double expect_fails(const std::string& id, const std::string& code, double t0, double timeout_s = 10.0) {
    const auto s = wait_final(id, timeout_s);
    const double dt = now_s() - t0;
    EXPECT_TRUE(s.has_value()) << "job '" << id << "' did not end";
    if (!s) return -1.0;
    EXPECT_EQ(s->state(), crane_dds::JOB_FAILED) << dds::to_string(s->state());
    EXPECT_EQ(s->reason_code().to_string(), code) << s->reason_text().to_string();
    return dt;
  }
  void report(const std::string& key, double value) {
    std::cout << "[ MEASURE  ] " << key << " = " << value << std::endl;
    RecordProperty(key, std::to_string(value));
  }

  struct Launch {
    std::string service, plant;
    std::vector<std::string> extra;
  };
  std::string log_dir_;
  config::PlantConfig config_;
  std::unique_ptr<client::CraneClient> mes_;
  std::map<std::string, std::unique_ptr<ServiceProcess>> services_;
  std::vector<std::string> order_;
  std::map<std::string, int> starts_;
  std::map<std::string, Launch> launch_;
};

bool executing(const JobStatus& s) { return s.state() == crane_dds::JOB_EXECUTING; }

}  // namespace

// ---------------------------------------------------------------------- 1. lost links

// The controller dies mid-move: the simulator's command deadline (simulator.command_timeout_s)
// passes, it brakes the trolley and holds the hoist; the dispatcher fails the job
// "controller_lost".
TEST_F(ReliabilityTest, SimulatorBrakesWhenActuatorCommandsStop) {
  start_stack(plant("plant.yaml", "lab-crane-it.yaml", {{"settle_s: 2.0", "settle_s: 0.5"}}));
  std::mutex m;
  std::vector<std::pair<double, crane_dds::Telemetry>> telemetry;
  mes_->on_telemetry([&](const crane_dds::Telemetry& t) {
    std::lock_guard lock(m);
    telemetry.push_back({now_s(), t});
  });
  ASSERT_TRUE(mes_->submit(job("far", 0.9)));
  ASSERT_TRUE(wait_for("far", [](const JobStatus& s) { return executing(s) && s.progress() > 0.4; }, 20.0));
  const double t_kill = now_s();
  service("controller").kill_hard();
  // Braked within the command timeout (plus scheduling), trolley at rest soon after.
  ASSERT_TRUE(eventually(
      [&] {
        std::lock_guard lock(m);
        return !telemetry.empty() && telemetry.back().second.braked();
      },
      2.0));
  double t_brake = 0.0, speed_at_kill = 0.0;
  {
    std::lock_guard lock(m);
    for (const auto& [t, s] : telemetry) {
      if (t <= t_kill) speed_at_kill = std::abs(s.trolley_speed_mps());
      if (t > t_kill && s.braked()) {
        t_brake = t;
        break;
      }
    }
  }
  EXPECT_GT(speed_at_kill, 0.1) << "the trolley was not moving when the controller died";
  report("brake_after_controller_kill_s", t_brake - t_kill);
  EXPECT_LT(t_brake - t_kill, config_.simulator.command_timeout_s + 0.3);
  ASSERT_TRUE(eventually(
      [&] {
        std::lock_guard lock(m);
        const auto& s = telemetry.back().second;
        return std::abs(s.trolley_speed_mps()) < 1e-4 && std::abs(s.cable_speed_mps()) < 1e-4;
      },
      1.0))
      << "the brake does not hold the trolley and the hoist";
  const double detect = expect_fails("far", "controller_lost", t_kill, 5.0);
  report("controller_lost_detection_s", detect);
  EXPECT_LT(detect, config_.dispatcher.component_timeout_s + 0.25);
  mes_->on_telemetry({});
}

// ------------------------------------------------------------------- 2. component faults

// The simulator dies mid-move: the controller's telemetry deadline (controller.telemetry_timeout_s)
// passes, it reports FAULT and commands zero force; the dispatcher fails the job
// "simulator_lost"; a queued job waits until the simulator is back, then runs, as does the next.
TEST_F(ReliabilityTest, SimulatorKilledMidMoveFailsJobQueuedJobWaits) {
  start_stack(plant("plant.yaml", "lab-crane-it.yaml", {{"settle_s: 2.0", "settle_s: 0.5"}}));
  auto observer = dds::Participant::create(config_, "reliability-test", "mes");
  ASSERT_TRUE(observer.ok());
  Recorder<crane_dds::ControllerStatusPubSubType> statuses(**observer, dds::kControllerStatusTopic);
  Recorder<crane_dds::ActuatorCommandPubSubType> commands(**observer, dds::kActuatorCommandTopic);

  ASSERT_TRUE(mes_->submit(job("a", 0.8)));
  ASSERT_TRUE(mes_->submit(job("b", 0.2)));
  ASSERT_TRUE(wait_for("a", [](const JobStatus& s) { return executing(s) && s.progress() > 0.3; }, 20.0));
  ASSERT_TRUE(wait_for("b", [](const JobStatus& s) { return s.state() == crane_dds::JOB_QUEUED; }, 5.0));
  const double t_kill = now_s();
  service("simulator").kill_hard();

  ASSERT_TRUE(eventually(
      [&] {
        for (const auto& [t, s] : statuses.since(t_kill)) {
          if (s.state() == crane_dds::CONTROLLER_FAULT) return true;
        }
        return false;
      },
      3.0))
      << "the controller did not report a fault";
  double t_fault = 0.0;
  for (const auto& [t, s] : statuses.since(t_kill)) {
    if (s.state() == crane_dds::CONTROLLER_FAULT) {
      t_fault = t;
      break;
    }
  }
  report("controller_fault_after_simulator_kill_s", t_fault - t_kill);
  EXPECT_LT(t_fault - t_kill, config_.controller.telemetry_timeout_s + 0.3);
  const double detect = expect_fails("a", "simulator_lost", t_kill);
  report("simulator_lost_detection_s", detect);
  EXPECT_LT(detect, config_.dispatcher.component_timeout_s + 0.25);
  // Zero force while the fault lasts.
  ASSERT_TRUE(eventually([&] { return commands.since(t_fault + 0.05).size() >= 5; }, 2.0));
  for (const auto& [t, c] : commands.since(t_fault + 0.05)) EXPECT_EQ(c.trolley_force_n(), 0.0);

  EXPECT_TRUE(stays_queued("b", 1.5)) << "the queued job did not wait for the simulator";
  restart("simulator");
  expect_succeeds("b");
  ASSERT_TRUE(mes_->submit(job("c", 0.5)));
  expect_succeeds("c");
}

// The controller dies while the job settles: "controller_lost"; the queued job waits for the
// restarted controller and succeeds, as does the next.
TEST_F(ReliabilityTest, ControllerKilledDuringJobFailsJobQueuedJobWaits) {
  start_stack(plant("plant.yaml", "lab-crane-it.yaml", {{"settle_s: 2.0", "settle_s: 3.0"}}));
  ASSERT_TRUE(mes_->submit(job("a", 0.6)));
  ASSERT_TRUE(mes_->submit(job("b", 0.2)));
  ASSERT_TRUE(wait_for("a", [](const JobStatus& s) { return executing(s) && s.progress() >= 1.0; }, 20.0));
  const double t_kill = now_s();
  service("controller").kill_hard();
  const double detect = expect_fails("a", "controller_lost", t_kill);
  report("controller_lost_detection_s", detect);
  EXPECT_LT(detect, config_.dispatcher.component_timeout_s + 0.25);
  EXPECT_TRUE(stays_queued("b", 1.5)) << "the queued job did not wait for the controller";
  restart("controller");
  expect_succeeds("b");
  ASSERT_TRUE(mes_->submit(job("c", 0.5)));
  expect_succeeds("c");
}

// The planner dies while it plans (a deliberately slow planner): "planner_lost"; the queued job
// waits for the restarted planner and succeeds, as does the next.
TEST_F(ReliabilityTest, PlannerKilledWhilePlanningFailsJobQueuedJobWaits) {
  const std::string normal = plant("plant.yaml", "lab-crane-it.yaml", {{"settle_s: 2.0", "settle_s: 0.5"}});
  const std::string slow = plant("slow-planner.yaml", "lab-crane-it.yaml",
                                 {{"settle_s: 2.0", "settle_s: 0.5"},
                                  {"planner:\n  alpha: 5",
                                   "planner:\n  alpha: 5\n  method: pso\n  pso:\n    swarm_size: 4000\n    iterations: 500"}});
  start("simulator", "simulator", normal);
  start("controller", "controller", normal);
  start("planner", "planner", slow);
  start("dispatcher", "dispatcher", normal);
  connect_mes(normal);
  ASSERT_TRUE(mes_->submit(job("a", 0.6)));
  ASSERT_TRUE(mes_->submit(job("b", 0.2)));
  ASSERT_TRUE(wait_for("a", [](const JobStatus& s) { return s.state() == crane_dds::JOB_PLANNING; }, 15.0));
  ASSERT_TRUE(eventually(
      [&] { return read_file(service("planner").log_file()).find("job 'a': planning") != std::string::npos; }, 5.0));
  const auto before = mes_->status("a");
  ASSERT_TRUE(before && before->state() == crane_dds::JOB_PLANNING) << "the planner answered too fast";
  const double t_kill = now_s();
  service("planner").kill_hard();
  const double detect = expect_fails("a", "planner_lost", t_kill);
  report("planner_lost_detection_s", detect);
  EXPECT_LT(detect, config_.dispatcher.component_timeout_s + 0.25);
  EXPECT_TRUE(stays_queued("b", 1.5)) << "the queued job did not wait for the planner";
  start("planner", "planner", normal);
  expect_succeeds("b");
  ASSERT_TRUE(mes_->submit(job("c", 0.5)));
  expect_succeeds("c");
}

// --------------------------------------------------------------- 3. dispatcher restart

class DispatcherRestartTest : public ReliabilityTest {
 protected:
  /// The dispatcher's job store (the fixture's, kept across restarts).
  std::string store() const { return ServiceProcess::job_store_path(log_dir_ + "/dispatcher.log", "dispatcher"); }

  /// Runs a, b, c; kills the dispatcher while a executes (and the controller too when
  /// `kill_controller`); restarts; the MES's request writer stays alive throughout.
  void run(bool kill_controller) {
    const std::string p = plant("plant.yaml", "lab-crane-it.yaml", {{"settle_s: 2.0", "settle_s: 0.5"}});
    start_stack(p);
    ASSERT_TRUE(mes_->submit(job("done", 0.3)));
    expect_succeeds("done");
    ASSERT_TRUE(mes_->submit(job("rejected", 5.0)));
    ASSERT_TRUE(wait_final("rejected", 5.0));
    ASSERT_TRUE(mes_->submit(job("a", 0.9)));
    ASSERT_TRUE(mes_->submit(job("b", 0.4)));
    ASSERT_TRUE(wait_for("a", [](const JobStatus& s) { return executing(s) && s.progress() > 0.2; }, 20.0));
    ASSERT_TRUE(mes_->submit(job("c", 0.1)));
    ASSERT_TRUE(wait_for("c", [](const JobStatus& s) { return s.state() == crane_dds::JOB_QUEUED; }, 5.0));
    service("dispatcher").kill_hard();
    if (kill_controller) {
      // Both gone: a restarted controller no longer remembers which job ids it ran.
      service("controller").kill_hard();
      restart("controller");
    }
    restart("dispatcher");

    const auto a = wait_final("a", 10.0);
    ASSERT_TRUE(a.has_value());
    EXPECT_EQ(a->state(), crane_dds::JOB_FAILED);
    EXPECT_EQ(a->reason_code().to_string(), "dispatcher_restarted");
    expect_succeeds("b");
    expect_succeeds("c");
    // The same ids again (an MES retrying): the stored status, nothing runs twice.
    for (const char* id : {"done", "a", "b"}) ASSERT_TRUE(mes_->submit(job(id, 0.7)));
    ASSERT_TRUE(mes_->submit(job("d", 0.5)));
    expect_succeeds("d");
    EXPECT_EQ(mes_->status("a")->reason_code().to_string(), "dispatcher_restarted");
    // A late MES reads every job's status from the restarted dispatcher.
    auto late = client::CraneClient::create(config_);
    ASSERT_TRUE(late.ok());
    ASSERT_TRUE((*late)->wait_for_dispatcher(10.0));
    (*late)->wait_status_quiet(1.0, 10.0);
    const auto all = (*late)->statuses();
    for (const char* id : {"done", "rejected", "a", "b", "c", "d"}) EXPECT_TRUE(all.count(id)) << id;
    EXPECT_EQ(all.at("done").state(), crane_dds::JOB_SUCCEEDED);
    EXPECT_EQ(all.at("rejected").state(), crane_dds::JOB_REJECTED);
    // Every job started once: count the controllers' executions (every controller log).
    std::string controller_log;
    for (const auto& entry : fs::directory_iterator(log_dir_)) {
      if (entry.path().filename().string().rfind("controller", 0) == 0) controller_log += read_file(entry.path());
    }
    for (const char* id : {"'done'", "'a'", "'b'", "'c'", "'d'"}) {
      std::size_t n = 0;
      for (auto at = controller_log.find(std::string("job ") + id + ": tracking"); at != std::string::npos;
           at = controller_log.find(std::string("job ") + id + ": tracking", at + 1)) {
        ++n;
      }
      EXPECT_EQ(n, 1u) << "job " << id << " executed " << n << " times";
    }
    const std::string restarted_log = read_file(service("dispatcher").log_file());
    EXPECT_NE(restarted_log.find("failed dispatcher_restarted"), std::string::npos);
    EXPECT_NE(restarted_log.find("job store '" + store() + "' opened"), std::string::npos) << restarted_log;
    // The store holds every job with its final state: what `cranectl history` reads.
    const auto rows = store::JobStore::history(store(), {});
    ASSERT_TRUE(rows.ok()) << rows.error().message;
    std::map<std::string, std::string> states;
    for (const auto& r : rows.value()) states[r.job_id] = r.state;
    EXPECT_EQ(states, (std::map<std::string, std::string>{{"done", "succeeded"}, {"rejected", "rejected"},
                                                          {"a", "failed"}, {"b", "succeeded"}, {"c", "succeeded"},
                                                          {"d", "succeeded"}}));
    // cranectl history reads it while the dispatcher runs.
    std::string out;
    ASSERT_EQ(run_to_completion(CRANE_IT_BINARY_DIR "/../../services/cranectl/cranectl",
                                {"history", "--store", store(), "--state", "failed", "--format", "json"}, out),
              0)
        << out;
    EXPECT_NE(out.find("\"job_id\":\"a\""), std::string::npos) << out;
    EXPECT_NE(out.find("dispatcher_restarted"), std::string::npos) << out;
    EXPECT_EQ(out.find("\"job_id\":\"done\""), std::string::npos) << "--state failed: " << out;
    ASSERT_EQ(run_to_completion(CRANE_IT_BINARY_DIR "/../../services/cranectl/cranectl",
                                {"history", "--config", p, "--crane", config_.crane.id, "--since", "1h"}, out,
                                20.0, {"CRANE_JOB_STORE=" + store()}),
              0)
        << out;
    EXPECT_NE(out.find("SUBMITTED (UTC)"), std::string::npos) << out;
    EXPECT_NE(out.find("(6 jobs, newest first)"), std::string::npos) << out;
  }
};

TEST_F(DispatcherRestartTest, KilledDispatcherLosesNoJobAndNeverRerunsAMove) { run(false); }

// The dispatcher and the controller both killed while the MES's transient-local request writer
// stays alive: the restarted dispatcher is handed "done" again, finds it in its store, and it
// neither runs again (the new controller would not have refused it) nor changes its status.
TEST_F(DispatcherRestartTest, KilledDispatcherAndControllerWithALiveMesWriterNeverRerunAFinishedJob) {
  run(true);
  const auto history = mes_->history("done");
  ASSERT_FALSE(history.empty());
  for (const auto& s : history) {
    if (dds::is_final(s.state())) {
      EXPECT_EQ(s.state(), crane_dds::JOB_SUCCEEDED) << "done changed its final status";
    }
  }
}

// A damaged store stops the restarted dispatcher with a message naming the file: it never starts
// silently empty (which would run old jobs again).
TEST_F(DispatcherRestartTest, CorruptStoreStopsTheDispatcherNamingTheFile) {
  const std::string p = plant("plant.yaml", "lab-crane-it.yaml", {{"settle_s: 2.0", "settle_s: 0.5"}});
  start_stack(p);
  ASSERT_TRUE(mes_->submit(job("done", 0.3)));
  expect_succeeds("done");
  EXPECT_EQ(service("dispatcher").stop(10.0), 0);
  ASSERT_TRUE(fs::exists(store()));
  {
    std::fstream f(store(), std::ios::in | std::ios::out | std::ios::binary);
    const std::string garbage(4096, '\x5a');
    f.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  }
  ServiceProcess& again = restart("dispatcher");
  EXPECT_EQ(again.wait(20.0), 1) << "the dispatcher must stop at start-up";
  const std::string log = read_file(again.log_file());
  EXPECT_NE(log.find("job store '" + store() + "'"), std::string::npos) << log;
  EXPECT_NE(log.find("corrupt"), std::string::npos) << log;
}

// Without a store (an explicit `job_store: none`) the dispatcher says loudly what that costs.
TEST_F(DispatcherRestartTest, NoStoreIsAnExplicitChoiceThatTheDispatcherWarnsAbout) {
  const std::string p = plant("plant.yaml", "lab-crane-it.yaml", {}, "\ndispatcher:\n  job_store: none\n");
  ::setenv("CRANE_JOB_STORE", "", 1);  // (the fixture's per-test store would override the file)
  start("dispatcher", "dispatcher", p);
  ::unsetenv("CRANE_JOB_STORE");
  EXPECT_TRUE(eventually([&] { return read_file(service("dispatcher").log_file()).find("running") != std::string::npos; },
                         20.0));
  const std::string log = read_file(service("dispatcher").log_file());
  EXPECT_NE(log.find("WARNING: no job store"), std::string::npos) << log;
  EXPECT_NE(log.find("cannot tell old jobs from new ones"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(store()));
}

// ------------------------------------------------------------------- 7. graceful shutdown

// SIGTERM during a move: the controller stops the trolley swing-free before it exits; every
// service exits within 2 s and leaves none of its shared-memory segments behind.
TEST_F(ReliabilityTest, SigtermDuringMoveStopsTrolleyAndCleansUp) {
  start_stack(plant("plant.yaml", "lab-crane-it.yaml", {{"settle_s: 2.0", "settle_s: 0.5"}}));
  std::mutex m;
  std::vector<crane_dds::Telemetry> telemetry;
  mes_->on_telemetry([&](const crane_dds::Telemetry& t) {
    std::lock_guard lock(m);
    telemetry.push_back(t);
  });
  std::map<std::string, std::set<std::string>> shm;
  for (const auto& key : order_) shm[key] = shm_files_of(service(key).pid());
  ASSERT_TRUE(mes_->submit(job("far", 0.9)));
  ASSERT_TRUE(wait_for("far", [](const JobStatus& s) { return executing(s) && s.progress() > 0.45; }, 20.0));

  ServiceProcess& controller = service("controller");
  const double t0 = now_s();
  controller.signal(SIGTERM);
  const int code = controller.wait(5.0);
  const double took = now_s() - t0;
  EXPECT_EQ(code, 0);
  report("controller_exit_s", took);
  EXPECT_LT(took, 2.0);
  {
    // The last samples the controller drove (before the brake came on) show the trolley at rest.
    std::lock_guard lock(m);
    ASSERT_FALSE(telemetry.empty());
    const crane_dds::Telemetry* last_driven = nullptr;
    for (const auto& t : telemetry) {
      if (!t.braked()) last_driven = &t;
    }
    ASSERT_NE(last_driven, nullptr);
    report("trolley_speed_at_controller_exit_mps", last_driven->trolley_speed_mps());
    report("swing_at_controller_exit_rad", last_driven->swing_rad());
    EXPECT_LT(std::abs(last_driven->trolley_speed_mps()), 0.01);
    EXPECT_LT(std::abs(last_driven->swing_rad()), 0.02);
  }
  const auto final_status = wait_final("far", 5.0);
  ASSERT_TRUE(final_status.has_value());
  EXPECT_NE(final_status->state(), crane_dds::JOB_SUCCEEDED);
  mes_->on_telemetry({});

  for (const char* key : {"dispatcher", "planner", "simulator"}) {
    const double t1 = now_s();
    EXPECT_EQ(service(key).stop(5.0), 0) << key;
    report(std::string(key) + "_exit_s", now_s() - t1);
    EXPECT_LT(now_s() - t1, 2.0) << key;
  }
  // With the test's own participant gone too, no segment any of them used may be left (the
  // per-port ones are shared by every participant of the domain and reused: not checked).
  mes_.reset();
  for (const auto& [key, files] : shm) {
    for (const auto& f : files) {
      if (f.find("fastrtps_port") != std::string::npos) continue;
      EXPECT_FALSE(fs::exists(f)) << key << " left " << f << " behind";
    }
  }
}

// ----------------------------------------------------------------------- 5. several cranes

TEST_F(ReliabilityTest, ThreeCranesRunConcurrentlyAndAFaultStaysOnItsCrane) {
  const std::string p = plant("cranes.yaml", "three-cranes-it.yaml");
  for (const char* crane : {"bay-1", "bay-2", "bay-3"}) {
    start(std::string("simulator-") + crane, "simulator", p, {"--crane", crane});
    start(std::string("controller-") + crane, "controller", p, {"--crane", crane});
  }
  start("planner", "planner", p);
  start("dispatcher", "dispatcher", p);
  connect_mes(p);
  ASSERT_EQ(config_.cranes.size(), 3u);
  for (const char* crane : {"bay-1", "bay-2", "bay-3"}) {
    ASSERT_TRUE(eventually([&] { return mes_->latest_telemetry(crane).has_value(); }, 10.0)) << crane;
  }
  // Concurrent: the three first jobs execute at the same time.
  for (const char* crane : {"bay-1", "bay-2", "bay-3"}) {
    ASSERT_TRUE(mes_->submit(job(std::string(crane) + "-1", 0.8, crane)));
    ASSERT_TRUE(mes_->submit(job(std::string(crane) + "-2", 0.2, crane)));
  }
  for (const char* crane : {"bay-1", "bay-2", "bay-3"}) {
    ASSERT_TRUE(wait_for(std::string(crane) + "-1", executing, 15.0)) << crane;
  }
  for (const char* crane : {"bay-1", "bay-2", "bay-3"}) {
    EXPECT_EQ(mes_->status(std::string(crane) + "-1")->state(), crane_dds::JOB_EXECUTING) << "not concurrent";
  }
  // Kill bay-2's simulator mid-move: only bay-2's job fails.
  const double t_kill = now_s();
  service("simulator-bay-2").kill_hard();
  report("simulator_lost_detection_s", expect_fails("bay-2-1", "simulator_lost", t_kill));
  for (const char* crane : {"bay-1", "bay-3"}) {
    expect_succeeds(std::string(crane) + "-1");
    expect_succeeds(std::string(crane) + "-2");
  }
  EXPECT_EQ(mes_->status("bay-2-2")->state(), crane_dds::JOB_QUEUED);
  restart("simulator-bay-2");
  expect_succeeds("bay-2-2");
  // Telemetry of each crane carries its own id, and a job for an unknown crane is rejected.
  ASSERT_TRUE(mes_->submit(job("nowhere", 0.5, "bay-9")));
  const auto r = wait_final("nowhere", 5.0);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->reason_code().to_string(), "unknown_crane");
}

// The same plant with one simulator and one controller process for all three cranes
// (`--cranes all`): the jobs run at the same time, and an emergency stop of bay-2 stops bay-2
// only; its latch and reset are its own, and its next job runs.
TEST_F(ReliabilityTest, ThreeCranesHostedByOneProcessEachAndAStopStaysOnItsCrane) {
  const std::string p = plant("cranes.yaml", "three-cranes-it.yaml");
  start("simulator", "simulator", p, {"--cranes", "all"});
  start("controller", "controller", p, {"--cranes", "all"});
  start("planner", "planner", p);
  start("dispatcher", "dispatcher", p);
  connect_mes(p);
  for (const char* crane : {"bay-1", "bay-2", "bay-3"}) {
    ASSERT_TRUE(eventually([&] { return mes_->latest_telemetry(crane) && mes_->controller_status(crane); }, 10.0))
        << crane;
  }
  ASSERT_TRUE(mes_->wait_for_stop_readers(2, 10.0));
  for (const char* crane : {"bay-1", "bay-2", "bay-3"}) ASSERT_TRUE(mes_->submit(job(std::string(crane) + "-1", 0.8, crane)));
  for (const char* crane : {"bay-1", "bay-2", "bay-3"}) {
    ASSERT_TRUE(wait_for(std::string(crane) + "-1", executing, 15.0)) << crane;
  }
  // bay-2 moving (not just handed over), the others too.
  ASSERT_TRUE(wait_for("bay-2-1", [](const JobStatus& s) { return executing(s) && s.progress() > 0.2; }, 15.0));
  ASSERT_TRUE(mes_->emergency_stop("bay-2", "reliability-test"));
  const auto stopped = wait_final("bay-2-1", 20.0);
  ASSERT_TRUE(stopped.has_value());
  EXPECT_EQ(stopped->state(), crane_dds::JOB_CANCELLED) << dds::to_string(stopped->state());
  EXPECT_EQ(stopped->reason_code().to_string(), "emergency_stop");
  for (const char* crane : {"bay-1", "bay-3"}) expect_succeeds(std::string(crane) + "-1");
  const auto dispatcher = mes_->dispatcher_status();
  ASSERT_TRUE(dispatcher.has_value());
  ASSERT_EQ(dispatcher->emergency_stopped_cranes().size(), 1u);
  EXPECT_EQ(dispatcher->emergency_stopped_cranes()[0].to_string(), "bay-2") << "the latch is bay-2's only";
  // bay-2 stays latched until its reset (once at rest); then its next job runs.
  ASSERT_TRUE(mes_->wait_crane("bay-2", [](const auto& s, const auto&) { return s && s->trolley_at_rest(); }, 15.0));
  ASSERT_FALSE(mes_->open_resets());
  ASSERT_TRUE(mes_->wait_for_reset_readers(2, 10.0));
  ASSERT_TRUE(mes_->reset("bay-2", "reliability-test"));
  ASSERT_TRUE(mes_->wait_crane(
      "bay-2",
      [](const auto& s, const auto& d) {
        return s && s->state() != crane_dds::CONTROLLER_EMERGENCY_STOP && d && d->emergency_stopped_cranes().empty();
      },
      10.0))
      << "the reset did not take effect";
  ASSERT_TRUE(mes_->submit(job("bay-2-2", 0.2, "bay-2")));
  expect_succeeds("bay-2-2");
}

// -------------------------------------------------------------------------- 4. overload

// 5 submitters × 100 jobs at once, plus re-sent ids: every job gets exactly one final state,
// the bounded queue rejects the excess "queue_full", re-sent ids never run twice, and the
// dispatcher's memory stays bounded.
TEST_F(ReliabilityTest, BurstOf500JobsFromFiveSubmitters) {
  constexpr int kSubmitters = 5, kJobsEach = 100;
  const std::string p = plant("burst.yaml", "lab-crane-it.yaml", {{"settle_s: 2.0", "settle_s: 0.0"}},
                              "\ndispatcher:\n  queue_limit: 20\n");
  start_stack(p);
  const long rss_before = rss_kb(service("dispatcher").pid());

  std::vector<std::unique_ptr<client::CraneClient>> clients;
  for (int i = 0; i < kSubmitters; ++i) {
    auto c = client::CraneClient::create(config_);
    ASSERT_TRUE(c.ok());
    ASSERT_TRUE((*c)->wait_for_dispatcher(15.0));
    clients.push_back(std::move(c).value());
  }
  const auto park = mes_->latest_telemetry(config_.crane.id);
  ASSERT_TRUE(park.has_value());
  // Zero travel, same cable: a 0 s move (the plan of a hoist-only job with nothing to hoist).
  auto burst_job = [&](const std::string& id) {
    crane_dds::JobRequest r = job(id, park->trolley_position_m(), "", park->cable_length_m());
    return r;
  };
  std::atomic<int> sent{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kSubmitters; ++i) {
    threads.emplace_back([&, i] {
      for (int k = 0; k < kJobsEach; ++k) {
        if (clients[i]->submit(burst_job("s" + std::to_string(i) + "-" + std::to_string(k)))) ++sent;
      }
    });
  }
  for (auto& t : threads) t.join();
  ASSERT_EQ(sent.load(), kSubmitters * kJobsEach);

  // Every job reaches exactly one final state (seen by the submitter's own client).
  std::map<std::string, JobStatus> finals;
  for (int i = 0; i < kSubmitters; ++i) {
    for (int k = 0; k < kJobsEach; ++k) {
      const std::string id = "s" + std::to_string(i) + "-" + std::to_string(k);
      const auto s = clients[i]->wait_final(id, 120.0);
      ASSERT_TRUE(s.has_value()) << id << " never ended";
      finals[id] = *s;
      int final_states = 0;
      std::set<int> kinds;
      for (const auto& h : clients[i]->history(id)) {
        if (dds::is_final(h.state())) {
          ++final_states;
          kinds.insert(h.state());
        }
      }
      EXPECT_EQ(kinds.size(), 1u) << id << " has more than one final state";
    }
  }
  int succeeded = 0, queue_full = 0, other = 0;
  for (const auto& [id, s] : finals) {
    if (s.state() == crane_dds::JOB_SUCCEEDED) {
      ++succeeded;
    } else if (s.state() == crane_dds::JOB_REJECTED && s.reason_code().to_string() == "queue_full") {
      ++queue_full;
    } else {
      ++other;
      ADD_FAILURE() << id << ": " << dds::to_string(s.state()) << " " << s.reason_code().to_string() << ": " << s.reason_text().to_string();
    }
  }
  report("jobs_submitted", kSubmitters * kJobsEach);
  report("jobs_succeeded", succeeded);
  report("jobs_rejected_queue_full", queue_full);
  EXPECT_EQ(succeeded + queue_full, kSubmitters * kJobsEach);
  EXPECT_GT(queue_full, 0) << "the queue never filled";
  EXPECT_GE(succeeded, config_.dispatcher.queue_limit);

  // Re-sent ids (an MES retrying): the stored final status again, nothing runs twice.
  const std::string controller_log_before = read_file(service("controller").log_file());
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(clients[0]->submit(burst_job("s0-" + std::to_string(k))));
  ASSERT_TRUE(mes_->submit(burst_job("after-retries")));
  expect_succeeds("after-retries");
  for (int k = 0; k < 20; ++k) {
    const std::string id = "s0-" + std::to_string(k);
    EXPECT_EQ(clients[0]->status(id)->state(), finals[id].state()) << id;
  }
  const std::string controller_log = read_file(service("controller").log_file());
  std::size_t executions = 0;
  for (auto at = controller_log.find(": tracking"); at != std::string::npos;
       at = controller_log.find(": tracking", at + 1)) {
    ++executions;
  }
  report("controller_executions", static_cast<double>(executions));
  EXPECT_EQ(executions, static_cast<std::size_t>(succeeded) + 1) << "a job ran twice or not at all";

  const long rss_after = rss_kb(service("dispatcher").pid());
  report("dispatcher_rss_before_kb", rss_before);
  report("dispatcher_rss_after_kb", rss_after);
#if defined(__SANITIZE_ADDRESS__)
#define CRANE_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define CRANE_UNDER_ASAN 1
#endif
#endif
#ifndef CRANE_UNDER_ASAN
  EXPECT_LT(rss_after - rss_before, 64 * 1024) << "dispatcher memory grew by more than 64 MiB";
#else
  // Instrumented, RSS holds AddressSanitizer's quarantine of freed blocks (up to 256 MB) and its
  // shadow memory: the bound says nothing about the dispatcher there (the figure is reported).
#endif
  clients.clear();
}

}  // namespace crane::it
