// Stops against the real services: an emergency stop during a cancel's stop ramp, the latch and
// its reset, a cancel in stage 1 of the paper's job, and statuses that never claim rest early.
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <mutex>
#include <numbers>
#include <vector>

#include "crane/dds/convert.h"
#include "system_fixture.h"

namespace crane::it {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kRestSpeedMps = 0.005;
using crane_dds::JobStatus;

/// Every telemetry sample the MES sees of the crane.
class Recorder {
 public:
  explicit Recorder(client::CraneClient& c) : client_(c) {
    c.on_telemetry([this](const crane_dds::Telemetry& t) {
      std::lock_guard lock(mutex_);
      samples_.push_back(t);
    });
  }
  ~Recorder() { client_.on_telemetry({}); }
  std::vector<crane_dds::Telemetry> since(std::int64_t from_ns) const {
    std::lock_guard lock(mutex_);
    std::vector<crane_dds::Telemetry> out;
    for (const auto& t : samples_) {
      if (t.stamp_ns() >= from_ns) out.push_back(t);
    }
    return out;
  }
  /// First stamp at or after `from_ns` from which the trolley stays below the rest speed.
  std::optional<std::int64_t> still_from(std::int64_t from_ns) const {
    std::optional<std::int64_t> still;
    for (const auto& t : since(from_ns)) {
      if (std::abs(t.trolley_speed_mps()) >= kRestSpeedMps) {
        still.reset();
      } else if (!still) {
        still = t.stamp_ns();
      }
    }
    return still;
  }

 private:
  client::CraneClient& client_;
  mutable std::mutex mutex_;
  std::vector<crane_dds::Telemetry> samples_;
};

bool reaches(const client::CraneClient& c, const std::string& job_id, crane_dds::JobState state, double timeout_s) {
  const auto s = c.wait_status(job_id, [&](const JobStatus& st) { return st.state() == state; }, timeout_s);
  return s && s->state() == state;
}

bool controller_in(const client::CraneClient& c, const std::string& crane, crane_dds::ControllerState state,
                   double timeout_s) {
  return c.wait_crane(crane, [&](const auto& s, const auto&) { return s && s->state() == state; }, timeout_s);
}

/// No status says a job ended while its crane still moves: every sample stamped after the final
/// status shows the trolley at rest.
void expect_at_rest_after(const Recorder& recorder, const JobStatus& final_status) {
  // The half second of telemetry after the final status.
  const std::int64_t until_ns = final_status.finished_ns() + 500000000LL;
  ASSERT_TRUE(eventually(
      [&] {
        const auto s = recorder.since(until_ns);
        return !s.empty();
      },
      5.0))
      << "no telemetry after the final status";
  std::vector<crane_dds::Telemetry> after;
  for (const auto& t : recorder.since(final_status.finished_ns())) {
    if (t.stamp_ns() <= until_ns) after.push_back(t);
  }
  ASSERT_FALSE(after.empty());
  for (const auto& t : after) {
    ASSERT_LT(std::abs(t.trolley_speed_mps()), kRestSpeedMps)
        << "the trolley moved after job '" << final_status.job_id().to_string() << "' was reported "
        << dds::to_string(final_status.state()) << " (speed " << t.trolley_speed_mps() << " m/s)";
  }
}

double seconds_between(std::int64_t from_ns, std::int64_t to_ns) { return (to_ns - from_ns) * 1e-9; }

const std::string kCranectl = CRANE_IT_BINARY_DIR "/../../services/cranectl/cranectl";

/// Instrumented builds (AddressSanitizer) start processes and run discovery several times slower:
/// their time bounds are this much wider.
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr double kSlowFactor = 3.0;
#else
constexpr double kSlowFactor = 1.0;
#endif
#elif defined(__SANITIZE_ADDRESS__)
constexpr double kSlowFactor = 3.0;
#else
constexpr double kSlowFactor = 1.0;
#endif

/// Waits in the background (up to `timeout_s`) for the crane's controller to report its
/// emergency stop: the stamp of that status (the controller's wall clock), or nullopt.
std::future<std::optional<std::int64_t>> watch_for_emergency_stop(const client::CraneClient& c,
                                                                  const std::string& crane, double timeout_s) {
  return std::async(std::launch::async, [&c, crane, timeout_s] {
    std::optional<std::int64_t> stamp;
    c.wait_crane(
        crane,
        [&](const auto& s, const auto&) {
          if (s && s->state() == crane_dds::CONTROLLER_EMERGENCY_STOP) stamp = s->stamp_ns();
          return stamp.has_value();
        },
        timeout_s);
    return stamp;
  });
}

bool latched_at_dispatcher(const client::CraneClient& c, const std::string& crane) {
  const auto d = c.dispatcher_status();
  return d && client::lists_crane(*d, crane);
}

/// Resets the crane once its trolley is at rest, and waits until both latches are released.
::testing::AssertionResult reset_at_rest(client::CraneClient& c, const std::string& crane) {
  if (!c.wait_crane(crane, [](const auto& s, const auto&) { return s && s->trolley_at_rest(); }, 10.0)) {
    return ::testing::AssertionFailure() << "the trolley did not come to rest";
  }
  if (auto refused = c.open_resets()) return ::testing::AssertionFailure() << refused->message;
  const auto released = [&](const auto& s, const auto& d) {
    return s && s->state() != crane_dds::CONTROLLER_EMERGENCY_STOP && d && !client::lists_crane(*d, crane);
  };
  // Written again until taken, also after a refusal (unlike reset_confirmed, which answers the
  // refusal): the test wants the crane free.
  bool done = false;
  for (int i = 0; i < 50 && !done; ++i) {
    c.reset(crane, "integration-test");
    done = c.wait_crane(crane, released, 0.2);
  }
  return done ? ::testing::AssertionSuccess() : ::testing::AssertionFailure() << "the reset was not taken";
}

}  // namespace

// The defect: an emergency stop sent while a cancel's stop ramp ran was ignored, and the trolley
// kept moving for seconds. Now the emergency stop overrides the ramp at once.
TEST_F(CraneSystemTest, EmergencyStopDuringCancelStopRampHaltsWithinOneSecond) {
  Recorder recorder(*mes_);
  ASSERT_TRUE(mes_->wait_for_stop_readers(2, 10.0));
  const std::string crane = config_.crane.id;
  // A slow job: α = 100 makes stage 1 last about 2.6 s.
  ASSERT_TRUE(mes_->submit(job("slow", 0.9, 0.4, 0.3, 100.0)));
  ASSERT_TRUE(reaches(*mes_, "slow", crane_dds::JOB_EXECUTING, 20.0));
  ASSERT_TRUE(eventually(
      [&] {
        const auto t = mes_->latest_telemetry(crane);
        return t && t->trolley_position_m() > 0.01;
      },
      10.0));
  ASSERT_TRUE(mes_->cancel("slow", "integration-test"));
  ASSERT_TRUE(controller_in(*mes_, crane, crane_dds::CONTROLLER_STOPPING, 5.0)) << "the cancel did not start a stop";
  const auto stopping = mes_->wait_status(
      "slow", [](const JobStatus& s) { return s.reason_code().to_string() == "stopping"; }, 5.0);
  ASSERT_TRUE(stopping.has_value());
  EXPECT_EQ(stopping->state(), crane_dds::JOB_EXECUTING) << "a job whose trolley still moves is executing";

  const std::int64_t estop_ns = dds::wall_ns();
  ASSERT_TRUE(mes_->emergency_stop(crane, "integration-test"));
  ASSERT_TRUE(controller_in(*mes_, crane, crane_dds::CONTROLLER_EMERGENCY_STOP, 2.0))
      << "the emergency stop was not taken";
  const auto final_status = mes_->wait_final("slow", 20.0);
  ASSERT_TRUE(final_status.has_value());
  EXPECT_EQ(final_status->state(), crane_dds::JOB_CANCELLED)
      << final_status->reason_code().to_string() << ": " << final_status->reason_text().to_string();
  ASSERT_TRUE(final_status->outcome().valid());
  const auto still = recorder.still_from(estop_ns);
  ASSERT_TRUE(still.has_value()) << "the trolley never came to rest";
  const double to_rest_s = seconds_between(estop_ns, *still);
  std::cerr << "[ MEASURE  ] estop_during_cancel_ramp_time_to_rest_s = " << to_rest_s << "\n";
  EXPECT_LT(to_rest_s, 1.0) << "at rest within 1 s of the emergency stop";
  EXPECT_NEAR(final_status->outcome().final_position_m(), mes_->latest_telemetry(crane)->trolley_position_m(), 0.002)
      << "the final status carries where the trolley stopped";
  expect_at_rest_after(recorder, *final_status);
}

// The defect of issue 18: `cranectl cancel --emergency` from a second process during a cancel's
// stop ramp said "sent" and exited 0, while the controller braked in only 4 of 10 tries (one
// sample, written right after the writer had matched, lost to a reader that had not matched it
// yet; the dispatcher did not repeat an emergency stop to a controller already stopping). Now
// cranectl keeps the command in force until both confirm, the dispatcher repeats it, and the
// controller latches from its supervisor's heartbeat: twenty in a row, every one braking.
TEST_F(CraneSystemTest, EmergencyStopFromCranectlDuringACancelsStopRampBrakesEveryTime) {
  const std::string crane = config_.crane.id;
  ASSERT_TRUE(mes_->wait_for_stop_readers(2, 10.0));
  ASSERT_FALSE(mes_->open_resets());
  ASSERT_TRUE(mes_->wait_for_reset_readers(2, 10.0));
  constexpr int kTries = 20;
  std::vector<double> to_brake_s;
  for (int i = 0; i < kTries; ++i) {
    const std::string id = "ramp-" + std::to_string(i);
    const double from = mes_->latest_telemetry(crane)->trolley_position_m();
    // A slow job (α 100: stage 1 about 2.6 s), away from where the trolley stands.
    ASSERT_TRUE(mes_->submit(job(id, from < 0.45 ? 0.9 : 0.0, 0.4, 0.3, 100.0)));
    ASSERT_TRUE(reaches(*mes_, id, crane_dds::JOB_EXECUTING, 20.0)) << id;
    ASSERT_TRUE(eventually(
        [&] { return std::abs(mes_->latest_telemetry(crane)->trolley_position_m() - from) > 0.01; }, 10.0));
    ASSERT_TRUE(mes_->cancel_confirmed(id, "integration-test", 2.0)) << id << ": the cancel was not confirmed";
    ASSERT_TRUE(controller_in(*mes_, crane, crane_dds::CONTROLLER_STOPPING, 5.0)) << id << ": no stop ramp";

    auto braked = watch_for_emergency_stop(*mes_, crane, 5.0);
    const std::int64_t command_ns = dds::wall_ns();
    std::string output;
    // (A generous confirmation timeout: what is measured is how long the brake takes; the default
    // 1 s is held to in the paused-controller test.)
    const int code = run_to_completion(
        kCranectl, {"cancel", "--emergency", "--config", config_path(), "--crane", crane, "--confirm-timeout", "5"},
        output, 10.0);
    const auto brake_ns = braked.get();
    ASSERT_EQ(code, 0) << id << ": " << output;
    EXPECT_NE(output.find("confirmed in"), std::string::npos) << output;
    ASSERT_TRUE(brake_ns.has_value()) << id << ": the controller never braked";
    to_brake_s.push_back(seconds_between(command_ns, *brake_ns));
    EXPECT_TRUE(latched_at_dispatcher(*mes_, crane)) << id;

    const auto final_status = mes_->wait_final(id, 20.0);
    ASSERT_TRUE(final_status.has_value()) << id;
    EXPECT_EQ(final_status->state(), crane_dds::JOB_CANCELLED) << id;
    EXPECT_EQ(final_status->reason_code().to_string(), "emergency_stop")
        << id << ": " << final_status->reason_text().to_string();
    ASSERT_TRUE(reset_at_rest(*mes_, crane)) << id;
  }
  ASSERT_EQ(to_brake_s.size(), static_cast<std::size_t>(kTries));
  std::sort(to_brake_s.begin(), to_brake_s.end());
  const double p50 = to_brake_s[to_brake_s.size() / 2];
  const double p99 = to_brake_s[static_cast<std::size_t>(std::ceil(0.99 * to_brake_s.size())) - 1];
  std::cerr << "[ MEASURE  ] estop_cli_to_controller_brake_s p50 = " << p50 << ", p99 = " << p99
            << ", max = " << to_brake_s.back() << " (" << kTries << " tries, cranectl start and discovery included)\n";
  // The target is p99 < 0.3 s on a quiet machine (the figure above); CI runs other stacks beside
  // this one, and the sanitizer build runs instrumented services, so the test holds every brake
  // to the default confirmation timeout of an unsecured bus.
  EXPECT_LT(to_brake_s.back(), kSlowFactor * 1.0);
}

// A paused controller (SIGSTOP) cannot confirm: cranectl says so within its timeout, naming the
// controller, and exits non-zero; the dispatcher latched. Once the controller resumes it brakes
// and latches at once (the dispatcher's heartbeat lists the crane, whatever became of the
// command).
TEST_F(CraneSystemTest, EmergencyStopOfAPausedControllerIsNotConfirmedAndLatchesOnResume) {
  const std::string crane = config_.crane.id;
  ASSERT_TRUE(mes_->wait_for_stop_readers(2, 10.0));
  ASSERT_TRUE(mes_->wait_crane(crane, [](const auto& s, const auto& d) { return s && d; }, 10.0));
  ServiceProcess& controller = *services_[1];
  ASSERT_EQ(controller.name(), "controller");
  controller.signal(SIGSTOP);
  const double start_s = now_s();
  std::string output;
  const int code =
      run_to_completion(kCranectl, {"cancel", "--emergency", "--config", config_path(), "--crane", crane}, output, 10.0);
  const double took_s = now_s() - start_s;
  controller.signal(SIGCONT);
  std::cerr << "[ MEASURE  ] estop_paused_controller_cli_answer_s = " << took_s << "\n";
  EXPECT_EQ(code, client::kNoSystem) << output;
  EXPECT_LT(took_s, kSlowFactor * 1.5) << "not confirmed is reported within 1.5 s";
  EXPECT_NE(output.find("the controller did not confirm"), std::string::npos) << output;
  EXPECT_NE(output.find("\"dispatcher_latched\": true"), std::string::npos) << output;
  const double resumed_s = now_s();
  ASSERT_TRUE(controller_in(*mes_, crane, crane_dds::CONTROLLER_EMERGENCY_STOP, 2.0))
      << "the resumed controller did not latch";
  std::cerr << "[ MEASURE  ] estop_after_resume_s = " << now_s() - resumed_s << "\n";
  EXPECT_TRUE(latched_at_dispatcher(*mes_, crane));
  ASSERT_TRUE(reset_at_rest(*mes_, crane));
}

// An emergency stop whose command never reached the controller: a peer that only writes the
// dispatcher's heartbeat, listing the crane, brakes the running move and latches the crane (the
// real dispatcher then latches too, from the controller's report), with no stop command at all.
TEST_F(CraneSystemTest, AHeartbeatListingTheCraneAloneBrakesAndLatchesIt) {
  const std::string crane = config_.crane.id;
  auto peer = dds::Participant::create(config_, "test-heartbeat-peer", "dispatcher");
  ASSERT_TRUE(peer.ok()) << peer.error().message;
  dds::Writer<crane_dds::DispatcherStatusPubSubType> beats(
      **peer, dds::kDispatcherStatusTopic, dds::EndpointTiming{config_.controller.supervision_timeout_s, 0.0});
  ASSERT_TRUE(beats.wait_matched(2, std::chrono::seconds(10))) << "the controller and the MES read heartbeats";
  ASSERT_TRUE(mes_->submit(job("moving", 0.6)));
  ASSERT_TRUE(mes_->wait_status(
      "moving", [](const JobStatus& s) { return s.state() == crane_dds::JOB_EXECUTING && s.progress() > 0.3; }, 20.0));
  crane_dds::DispatcherStatus beat;
  beat.dispatcher_id("test-heartbeat-peer");
  beat.emergency_stopped_cranes().push_back(crane);
  auto braked = watch_for_emergency_stop(*mes_, crane, 3.0);
  const std::int64_t first_ns = dds::wall_ns();
  for (std::uint64_t n = 1; braked.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready && n < 60; ++n) {
    beat.beat(n);
    beat.stamp_ns(dds::wall_ns());
    beats.write(beat);
  }
  const auto brake_ns = braked.get();
  ASSERT_TRUE(brake_ns.has_value()) << "the listing did not brake the crane";
  std::cerr << "[ MEASURE  ] estop_by_heartbeat_s = " << seconds_between(first_ns, *brake_ns) << "\n";
  EXPECT_LT(seconds_between(first_ns, *brake_ns), 0.5);
  const auto final_status = mes_->wait_final("moving", 20.0);
  ASSERT_TRUE(final_status.has_value());
  EXPECT_EQ(final_status->state(), crane_dds::JOB_CANCELLED);
  EXPECT_EQ(final_status->reason_code().to_string(), "emergency_stop") << final_status->reason_text().to_string();
  ASSERT_TRUE(eventually([&] { return latched_at_dispatcher(*mes_, crane); }, 3.0))
      << "the dispatcher latches from the controller's report";
}

// The latch: after an emergency stop no job runs on the crane until a reset, and a reset is
// refused while the trolley still moves. `cranectl reset` exits 0 once the reset took effect.
TEST_F(CraneSystemTest, EmergencyStopLatchesUntilReset) {
  Recorder recorder(*mes_);
  ASSERT_TRUE(mes_->wait_for_stop_readers(2, 10.0));
  ASSERT_FALSE(mes_->open_resets());  // an open bus: any identity may reset
  ASSERT_TRUE(mes_->wait_for_reset_readers(2, 10.0));
  const std::string crane = config_.crane.id;
  ASSERT_TRUE(mes_->submit(job("moving", 0.6)));
  ASSERT_TRUE(mes_->wait_status(
      "moving", [](const JobStatus& s) { return s.state() == crane_dds::JOB_EXECUTING && s.progress() > 0.4; }, 20.0));
  ASSERT_TRUE(mes_->emergency_stop(crane, "integration-test"));
  // A reset right behind the emergency stop finds the trolley braking: refused, with a reason.
  const auto before = mes_->controller_status(crane);
  ASSERT_TRUE(mes_->reset(crane, "integration-test"));
  ASSERT_TRUE(mes_->wait_crane(
      crane,
      [&](const auto& s, const auto&) {
        return s && s->refusals() > (before ? before->refusals() : 0) &&
               s->refusal_code().to_string() == "reset_refused";
      },
      5.0))
      << "a reset while the trolley moves must be refused";
  EXPECT_FALSE(mes_->controller_status(crane)->refusal_text().to_string().empty());

  const auto stopped = mes_->wait_final("moving", 20.0);
  ASSERT_TRUE(stopped.has_value());
  EXPECT_EQ(stopped->state(), crane_dds::JOB_CANCELLED);
  EXPECT_EQ(stopped->reason_code().to_string(), "emergency_stop");
  expect_at_rest_after(recorder, *stopped);
  ASSERT_TRUE(mes_->wait_crane(
      crane,
      [&](const auto& s, const auto& d) {
        if (!s || s->state() != crane_dds::CONTROLLER_EMERGENCY_STOP || !s->trolley_at_rest() || !d) return false;
        for (const auto& c : d->emergency_stopped_cranes()) {
          if (c == crane) return true;
        }
        return false;
      },
      10.0))
      << "controller and dispatcher must both report the latch";

  // Latched: a new job is rejected with emergency_stopped.
  ASSERT_TRUE(mes_->submit(job("while-latched", 0.3)));
  const auto rejected = mes_->wait_final("while-latched", 10.0);
  ASSERT_TRUE(rejected.has_value());
  EXPECT_EQ(rejected->state(), crane_dds::JOB_REJECTED);
  EXPECT_EQ(rejected->reason_code().to_string(), "emergency_stopped");

  // cranectl reset releases it once the trolley is at rest.
  std::string output;
  const int code = run_to_completion(CRANE_IT_BINARY_DIR "/../../services/cranectl/cranectl",
                                     {"reset", "--config", config_path(), "--crane", crane, "--wait", "10"}, output, 30.0);
  ASSERT_EQ(code, 0) << output;
  // Released, the idle hold damps the swing the stop left; the next job is planned once the
  // payload is at rest (the dispatcher waits for that, up to 10 s, then rejects the job).
  ASSERT_TRUE(eventually(
      [&] {
        const auto t = mes_->latest_telemetry(crane);
        return t && std::abs(t->swing_rad()) < 0.01 && std::abs(t->swing_rate_radps()) < 0.05;
      },
      30.0))
      << "the swing left by the emergency stop was not damped after the reset";
  ASSERT_TRUE(mes_->submit(job("after-reset", 0.3)));
  const auto after = mes_->wait_final("after-reset", 40.0);
  ASSERT_TRUE(after.has_value());
  EXPECT_EQ(after->state(), crane_dds::JOB_SUCCEEDED)
      << after->reason_code().to_string() << ": " << after->reason_text().to_string();
}

// A cancel in stage 1 of the paper's experiment: a swing-free stop ramp from the current speed,
// swing angle and its derivatives; at rest within the plan's own deceleration time plus one
// pendulum period, with almost no swing left.
TEST_F(CraneSystemTest, CancelInStageOneStopsSwingFree) {
  Recorder recorder(*mes_);
  ASSERT_TRUE(mes_->wait_for_stop_readers(2, 10.0));
  const std::string crane = config_.crane.id;
  ASSERT_TRUE(mes_->submit(job("paper", 0.6)));
  ASSERT_TRUE(reaches(*mes_, "paper", crane_dds::JOB_EXECUTING, 20.0));
  const auto plan = mes_->status("paper")->plan();
  ASSERT_TRUE(plan.valid());
  // Well inside stage 1 (tf1 ≈ 1 s): the trolley is accelerating and the payload swings.
  ASSERT_TRUE(eventually(
      [&] {
        const auto s = mes_->controller_status(crane);
        return s && s->state() == crane_dds::CONTROLLER_TRACKING && s->move_time_s() > 0.4 * plan.tf1_s();
      },
      10.0));
  const std::int64_t cancel_ns = dds::wall_ns();
  ASSERT_TRUE(mes_->cancel("paper", "integration-test"));
  const auto final_status = mes_->wait_final("paper", 20.0);
  ASSERT_TRUE(final_status.has_value());
  EXPECT_EQ(final_status->state(), crane_dds::JOB_CANCELLED);
  EXPECT_EQ(final_status->reason_code().to_string(), "cancelled");
  ASSERT_TRUE(final_status->outcome().valid());
  EXPECT_LT(final_status->outcome().final_position_m(), 0.3) << "stopped well short of the target";

  const double pendulum_s = 2.0 * std::numbers::pi * std::sqrt(0.4 / config_.simulator.crane.gravity_mps2);
  const double bound_s = (plan.duration_s() - plan.tf2_s()) + pendulum_s;
  const double to_rest_s = seconds_between(cancel_ns, final_status->finished_ns());
  // Residual swing: over the 2 s after the final status.
  ASSERT_TRUE(eventually([&] { return dds::wall_ns() > final_status->finished_ns() + 2000000000LL; }, 5.0));
  double residual = 0.0;
  for (const auto& t : recorder.since(final_status->finished_ns())) residual = std::max(residual, std::abs(t.swing_rad()));
  std::cerr << "[ MEASURE  ] cancel_stage1_time_to_rest_s = " << to_rest_s << " (bound " << bound_s << ")\n";
  std::cerr << "[ MEASURE  ] cancel_stage1_residual_swing_deg = " << residual / kDeg << "\n";
  EXPECT_LT(to_rest_s, bound_s);
  EXPECT_LT(residual, 0.5 * kDeg);
  expect_at_rest_after(recorder, *final_status);
}

}  // namespace crane::it
