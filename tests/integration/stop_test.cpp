// Stops against the real services: an emergency stop during a cancel's stop ramp, the latch and
// its reset, a cancel in stage 1 of the paper's job, and statuses that never claim rest early.
#include <chrono>
#include <cmath>
#include <mutex>
#include <numbers>
#include <vector>

#include "crane_dds/convert.h"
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
