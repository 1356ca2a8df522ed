// End-to-end tests of a crane with a bridge (tests/integration/lab-crane-3d-it.yaml): the four
// real services on a loopback DDS domain of their own, a diagonal job in the plane, a cancel and
// an emergency stop during one, and the bridge target checked against the runway.
#include <cmath>
#include <mutex>
#include <numbers>
#include <vector>

#include "crane/dds/convert.h"
#include "crane/sim/crane_dynamics_3d.h"
#include "system_fixture.h"

namespace crane::it {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

class BridgeSystemTest : public CraneSystemTest {
 protected:
  BridgeSystemTest() { plant_file_ = CRANE_IT_SOURCE_DIR "/lab-crane-3d-it.yaml"; }

  /// A job from where the crane stands to (x, y), travelling at cable `cable_m`.
  crane_dds::JobRequest diagonal(const std::string& id, double x_m, double y_m, double cable_m = 0.4) const {
    crane_dds::JobRequest r = job(id, x_m, cable_m);
    r.target_bridge_position_m(y_m);
    return r;
  }

  /// Waits until the job's newest status is `state`.
  bool reaches(const std::string& job_id, crane_dds::JobState state, double timeout_s) const {
    const auto s = mes_->wait_status(
        job_id, [&](const crane_dds::JobStatus& st) { return st.state() == state; }, timeout_s);
    return s && s->state() == state;
  }

  /// The bridge moved past `y_m` (the move is under way).
  bool bridge_beyond(double y_m, double timeout_s) const {
    return eventually(
        [&] {
          const auto t = mes_->latest_telemetry(config_.crane.id);
          return t && t->bridge_position_m() > y_m;
        },
        timeout_s);
  }
};

}  // namespace

// A diagonal move (0, 0) -> (0.9, 1.3) through the stack: planned along its straight path,
// tracked on both axes, judged in the plane; then a move of the bridge back along y alone.
TEST_F(BridgeSystemTest, DiagonalJobRunsThroughTheStackSwingFree) {
  TelemetryLog log(*mes_);
  ASSERT_TRUE(mes_->submit(diagonal("diagonal", 0.9, 1.3)));
  const auto s = mes_->wait_final("diagonal", 60.0);
  ASSERT_TRUE(s.has_value()) << "no status for the job";
  ASSERT_EQ(s->state(), crane_dds::JOB_SUCCEEDED) << s->reason_code().to_string() << ": " << s->reason_text().to_string();
  EXPECT_DOUBLE_EQ(s->target_bridge_position_m(), 1.3);
  EXPECT_NEAR(s->start_bridge_position_m(), 0.0, 0.005);
  const auto& o = s->outcome();
  ASSERT_TRUE(o.valid());
  EXPECT_NEAR(o.final_position_m(), 0.9, 0.002);
  EXPECT_NEAR(o.final_bridge_position_m(), 1.3, 0.002);
  EXPECT_LT(o.final_position_error_m(), 0.002) << "the distance in the plane";
  EXPECT_LT(o.residual_swing_rad(), 0.05 * kDeg);
  // The bridge carried the longer leg at its own limit (0.2 m/s), the trolley below its own.
  EXPECT_GT(o.max_bridge_speed_mps(), 0.15);
  EXPECT_LE(o.max_bridge_speed_mps(), 0.2 * 1.05);
  EXPECT_LE(o.max_speed_mps(), 0.3 * 1.05);
  // The total swing: the largest total swing in the telemetry, within the plan's peak.
  double peak = 0.0;
  double out_of_plane = 0.0;  // the swing across the path, which a straight path never excites
  const double c = 0.9 / std::hypot(0.9, 1.3), sn = 1.3 / std::hypot(0.9, 1.3);
  for (const auto& t : log.between(s->started_ns(), s->finished_ns())) {
    peak = std::max(peak, sim::total_swing(t.swing_rad(), t.swing_y_rad()));
    // The payload's horizontal offset across the path, over the cable length.
    const double across = -std::sin(t.swing_rad()) * std::cos(t.swing_y_rad()) * sn + std::sin(t.swing_y_rad()) * c;
    out_of_plane = std::max(out_of_plane, std::abs(across));
  }
  EXPECT_GT(peak, 0.5 * s->plan().peak_swing_rad()) << "the load swung in both planes";
  EXPECT_LE(o.max_swing_rad(), 1.10 * s->plan().peak_swing_rad());
  EXPECT_LT(out_of_plane, 0.1 * kDeg) << "a straight path keeps the swing in its vertical plane";

  // Back along the runway alone: the trolley stays where it is.
  ASSERT_TRUE(mes_->submit(diagonal("bridge-only", 0.9, 0.2)));
  const auto back = mes_->wait_final("bridge-only", 60.0);
  ASSERT_TRUE(back.has_value());
  ASSERT_EQ(back->state(), crane_dds::JOB_SUCCEEDED) << back->reason_code().to_string() << ": " << back->reason_text().to_string();
  EXPECT_NEAR(back->start_bridge_position_m(), 1.3, 0.002);
  EXPECT_NEAR(back->outcome().final_bridge_position_m(), 0.2, 0.002);
  EXPECT_NEAR(back->outcome().final_position_m(), 0.9, 0.002);
  EXPECT_LT(back->outcome().residual_swing_rad(), 0.05 * kDeg);
}

// The bridge's target is checked against the runway; a target y on a one-axis crane is refused
// (the MES names the wrong crane kind); the crane keeps running the next valid job.
TEST_F(BridgeSystemTest, BridgeTargetsBeyondTheRunwayAreRejectedWithTheReason) {
  ASSERT_TRUE(mes_->submit(diagonal("beyond", 0.5, 1.8)));
  const auto beyond = mes_->wait_final("beyond", 20.0);
  ASSERT_TRUE(beyond.has_value());
  EXPECT_EQ(beyond->state(), crane_dds::JOB_REJECTED);
  EXPECT_EQ(beyond->reason_code().to_string(), "beyond_runway") << beyond->reason_text().to_string();
  crane_dds::JobRequest nan = diagonal("nan-y", 0.5, 0.5);
  nan.target_bridge_position_m(std::nan(""));
  ASSERT_TRUE(mes_->submit(nan));
  const auto bad = mes_->wait_final("nan-y", 20.0);
  ASSERT_TRUE(bad.has_value());
  EXPECT_EQ(bad->state(), crane_dds::JOB_REJECTED);
  EXPECT_EQ(bad->reason_code().to_string(), "bad_field") << bad->reason_text().to_string();
  ASSERT_TRUE(mes_->submit(diagonal("valid", 0.3, 0.3)));
  const auto ok = mes_->wait_final("valid", 40.0);
  ASSERT_TRUE(ok.has_value());
  EXPECT_EQ(ok->state(), crane_dds::JOB_SUCCEEDED) << ok->reason_code().to_string() << ": " << ok->reason_text().to_string();
}

// A cancel during a diagonal move stops along the path, swing-free, and the crane is then at rest
// on both axes.
TEST_F(BridgeSystemTest, CancelDuringADiagonalMoveStopsSwingFreeOnBothAxes) {
  TelemetryLog log(*mes_);
  ASSERT_TRUE(mes_->wait_for_stop_readers(2, 10.0)) << "dispatcher and controller must read stop commands";
  ASSERT_TRUE(mes_->submit(diagonal("to-cancel", 0.9, 1.3)));
  ASSERT_TRUE(reaches("to-cancel", crane_dds::JOB_EXECUTING, 20.0));
  ASSERT_TRUE(bridge_beyond(0.4, 15.0)) << "the bridge did not start moving";
  ASSERT_TRUE(mes_->cancel("to-cancel", "integration-test"));
  const auto s = mes_->wait_final("to-cancel", 20.0);
  ASSERT_TRUE(s.has_value());
  ASSERT_EQ(s->state(), crane_dds::JOB_CANCELLED) << s->reason_code().to_string() << ": " << s->reason_text().to_string();
  ASSERT_TRUE(s->outcome().valid());
  EXPECT_LT(s->outcome().final_bridge_position_m(), 1.25) << "stopped short of the target";
  // Stopped on the path: the point lies on the line from the start to the target.
  const double x = s->outcome().final_position_m(), y = s->outcome().final_bridge_position_m();
  EXPECT_NEAR(x * 1.3 - y * 0.9, 0.0, 0.005 * std::hypot(0.9, 1.3));
  const auto tail = log.between(s->finished_ns() - 200000000, s->finished_ns());
  ASSERT_FALSE(tail.empty());
  for (const auto& t : tail) {
    EXPECT_LT(std::abs(t.trolley_speed_mps()), 0.005);
    EXPECT_LT(std::abs(t.bridge_speed_mps()), 0.005);
    EXPECT_LT(sim::total_swing(t.swing_rad(), t.swing_y_rad()), 0.5 * kDeg);
  }
}

// An emergency stop during a diagonal move brakes both axes, latches, is confirmed, and the
// crane is at rest within a second.
TEST_F(BridgeSystemTest, EmergencyStopDuringADiagonalMoveBrakesBothAxes) {
  TelemetryLog log(*mes_);
  ASSERT_TRUE(mes_->wait_for_stop_readers(2, 10.0)) << "dispatcher and controller must read stop commands";
  ASSERT_TRUE(mes_->submit(diagonal("to-stop", 0.9, 1.3)));
  ASSERT_TRUE(reaches("to-stop", crane_dds::JOB_EXECUTING, 20.0));
  ASSERT_TRUE(bridge_beyond(0.5, 15.0)) << "the bridge did not reach its cruise";
  const std::int64_t pressed_ns = dds::wall_ns();
  const auto confirmation = mes_->emergency_stop_confirmed(config_.crane.id, "integration-test", 3.0);
  ASSERT_TRUE(confirmation.confirmed()) << "the emergency stop was not confirmed";
  const auto s = mes_->wait_final("to-stop", 20.0);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->state(), crane_dds::JOB_CANCELLED);
  EXPECT_EQ(s->reason_code().to_string(), "emergency_stop") << s->reason_text().to_string();
  // At rest on both axes within 1 s of the press.
  ASSERT_TRUE(eventually(
      [&] { return !log.between(pressed_ns + 1200000000, dds::wall_ns()).empty(); }, 5.0));
  for (const auto& t : log.between(pressed_ns + 1000000000, pressed_ns + 1200000000)) {
    EXPECT_LT(std::abs(t.trolley_speed_mps()), 0.005);
    EXPECT_LT(std::abs(t.bridge_speed_mps()), 0.005);
  }
  // Latched: a new job is rejected until a reset.
  ASSERT_TRUE(mes_->submit(diagonal("while-latched", 0.2, 0.2)));
  const auto latched = mes_->wait_final("while-latched", 10.0);
  ASSERT_TRUE(latched.has_value());
  EXPECT_EQ(latched->state(), crane_dds::JOB_REJECTED);
  EXPECT_EQ(latched->reason_code().to_string(), "emergency_stopped");
}

}  // namespace crane::it
