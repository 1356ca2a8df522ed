// End-to-end tests of transport orders (tests/integration/lab-hall-it.yaml): the four real services
// on a loopback DDS domain of their own, the 3-D lab crane in a small hall with four locations, a
// low region it clears by lifting and a tall one it goes around. An order runs its steps (travel
// empty, attach, carry, release) with the attach and release confirmed on crane/load_handling as
// an operator would; every move ends swing-free and the load, measured from the telemetry, never
// comes closer than the clearance to a region; a cancel and an emergency stop end an order in
// every step, a load on the hook staying on it; orders naming places the crane cannot serve are
// rejected with the reason.
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "crane/dds/convert.h"
#include "crane/plan/floor.h"
#include "crane/sim/crane_dynamics_3d.h"
#include "system_fixture.h"

namespace crane::it {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr const char* kOperator = "it-operator";

class OrderSystemTest : public CraneSystemTest {
 protected:
  OrderSystemTest() { plant_file_ = CRANE_IT_SOURCE_DIR "/lab-hall-it.yaml"; }

  crane_dds::JobRequest order(const std::string& id, const std::string& from, const std::string& to) const {
    crane_dds::JobRequest r;
    r.job_id(id);
    r.crane_id(config_.crane.id);
    r.from_location(from);
    r.to_location(to);
    r.submitter("integration-test");
    return r;
  }

  /// Waits until the order's newest status is at `step` (and not final).
  bool at_step(const std::string& id, crane_dds::OrderStep step, double timeout_s) const {
    const auto s = mes_->wait_status(
        id, [&](const crane_dds::JobStatus& st) { return st.step() == step || dds::is_final(st.state()); }, timeout_s);
    return s && s->step() == step && !dds::is_final(s->state());
  }

  /// Waits until the crane moves (its trolley or bridge faster than 2 cm/s).
  bool moving(double timeout_s) const {
    return eventually(
        [&] {
          const auto t = mes_->latest_telemetry(config_.crane.id);
          return t && std::hypot(t->trolley_speed_mps(), t->bridge_speed_mps()) > 0.02;
        },
        timeout_s);
  }

  /// The smallest height of the load's lowest point above the top of any region it passed over,
  /// from the telemetry between two instants (`load_height_m` below the hook); +inf over none.
  double min_clearance(const TelemetryLog& log, std::int64_t from_ns, std::int64_t to_ns, double load_height_m) const {
    const plan::Floor floor = config::floor_of(config_, config_.crane);
    double least = std::numeric_limits<double>::infinity();
    for (const auto& t : log.between(from_ns, to_ns)) {
      plan::PlanarSample s;
      s.x_m = t.trolley_position_m();
      s.y_m = t.bridge_position_m();
      s.cable_m = t.cable_length_m();
      s.theta_x_rad = t.swing_rad();
      s.theta_y_rad = t.swing_y_rad();
      const plan::LoadPoint p = plan::load_point(s, floor.hoist_height_m, load_height_m);
      for (const auto& region : floor.regions) {
        if (p.x_m >= region.x_min_m && p.x_m <= region.x_max_m && p.y_m >= region.y_min_m && p.y_m <= region.y_max_m) {
          least = std::min(least, p.bottom_m - region.top_m);
        }
      }
    }
    return least;
  }

  /// Confirms the load attached (or released) as an operator, and checks the order took it.
  void confirm(const std::string& id, bool attached) {
    const auto s = mes_->confirm_load_confirmed(config_.crane.id, id, attached, kOperator, 5.0);
    ASSERT_TRUE(s.has_value()) << id << ": the load " << (attached ? "attach" : "release") << " was not taken";
  }

  /// An order stopped in one of its steps, and what it must leave on the hook.
  struct Case {
    const char* id;
    const char* from;
    const char* to;
    crane_dds::OrderStep step;
    bool load_on_hook;
  };

  /// Submits the case's order and brings it to its step: a move under way, or a wait for the load.
  void bring_to(const Case& c) {
    ASSERT_TRUE(mes_->submit(order(c.id, c.from, c.to))) << c.id;
    if (c.step != crane_dds::STEP_TO_PICK) {
      ASSERT_TRUE(at_step(c.id, crane_dds::STEP_ATTACH, 60.0)) << c.id;
      if (c.step != crane_dds::STEP_ATTACH) confirm(c.id, true);
    }
    if (c.step == crane_dds::STEP_RELEASE) {
      ASSERT_TRUE(at_step(c.id, crane_dds::STEP_RELEASE, 90.0)) << c.id;
    }
    if (c.step == crane_dds::STEP_TO_PICK || c.step == crane_dds::STEP_CARRY) {
      ASSERT_TRUE(at_step(c.id, c.step, 30.0)) << c.id;
      ASSERT_TRUE(moving(30.0)) << c.id << ": the crane never moved";
    }
  }

  /// Releases the emergency-stop latch once the crane is at rest.
  void reset_latch() {
    ASSERT_FALSE(mes_->open_resets());
    ASSERT_TRUE(eventually(
        [&] {
          const auto c = mes_->controller_status(config_.crane.id);
          return c && c->trolley_at_rest();
        },
        10.0));
    const client::ResetAnswer answer = mes_->reset_confirmed(config_.crane.id, kOperator, 10.0);
    ASSERT_TRUE(answer.done()) << "reset not taken: " << answer.refusal_text;
  }
};

const crane_dds::StepReport* step_of(const crane_dds::JobStatus& s, crane_dds::OrderStep step) {
  for (const auto& r : s.steps()) {
    if (r.step() == step) return &r;
  }
  return nullptr;
}

}  // namespace

// bay-a (0.2, 0.2) -> bay-b (0.2, 1.3): the machine (0-0.6 x 0.6-0.9 m, 1 m tall) stands between,
// too tall to clear under a 1.2 m hoist, so the carry goes round it. The crane travels empty from
// its park position to bay-a, waits there (the order does not go on without the confirmation),
// carries the load once it is attached and waits again at bay-b for its release.
TEST_F(OrderSystemTest, OrderBetweenLocationsRunsAroundTheTallRegionWithConfirmations) {
  TelemetryLog log(*mes_);
  ASSERT_TRUE(mes_->submit(order("order-1", "bay-a", "bay-b")));
  ASSERT_TRUE(at_step("order-1", crane_dds::STEP_ATTACH, 60.0)) << "the crane never reached the pick location";
  // Without a confirmation the order waits at the pick location.
  const auto waiting = mes_->wait_status(
      "order-1", [](const crane_dds::JobStatus& s) { return s.step() != crane_dds::STEP_ATTACH; }, 1.5);
  ASSERT_TRUE(waiting.has_value());
  EXPECT_EQ(waiting->step(), crane_dds::STEP_ATTACH) << "the order went on without the attach confirmation";
  EXPECT_FALSE(waiting->load_on_hook());
  confirm("order-1", true);
  ASSERT_TRUE(at_step("order-1", crane_dds::STEP_RELEASE, 90.0)) << "the carry did not reach the drop location";
  const auto carried = mes_->status("order-1");
  ASSERT_TRUE(carried.has_value());
  EXPECT_TRUE(carried->load_on_hook());
  confirm("order-1", false);
  const auto s = mes_->wait_final("order-1", 10.0);
  ASSERT_TRUE(s.has_value());
  ASSERT_EQ(s->state(), crane_dds::JOB_SUCCEEDED) << s->reason_code().to_string() << ": " << s->reason_text().to_string();
  EXPECT_FALSE(s->load_on_hook());
  EXPECT_EQ(s->step(), crane_dds::STEP_DONE);
  ASSERT_EQ(s->steps().size(), 4u);
  EXPECT_EQ(s->steps()[0].step(), crane_dds::STEP_TO_PICK);
  EXPECT_EQ(s->steps()[1].step(), crane_dds::STEP_ATTACH);
  EXPECT_EQ(s->steps()[2].step(), crane_dds::STEP_CARRY);
  EXPECT_EQ(s->steps()[3].step(), crane_dds::STEP_RELEASE);
  // Both moves swing-free and on target; the carry ended at bay-b.
  const auto* to_pick = step_of(*s, crane_dds::STEP_TO_PICK);
  const auto* carry = step_of(*s, crane_dds::STEP_CARRY);
  ASSERT_TRUE(to_pick && carry);
  for (const auto* move : {to_pick, carry}) {
    ASSERT_TRUE(move->outcome().valid());
    EXPECT_LT(move->outcome().residual_swing_rad(), 0.01 * kDeg) << "step " << move->step();
    EXPECT_LT(move->outcome().final_position_error_m(), 0.005) << "step " << move->step();
  }
  EXPECT_NEAR(s->outcome().final_position_m(), 0.2, 0.005);
  EXPECT_NEAR(s->outcome().final_bridge_position_m(), 1.3, 0.005);
  // The carry went round the machine: its plan is longer than the straight 1.1 m at 0.2 m/s.
  EXPECT_GT(carry->plan().duration_s(), 1.1 / 0.2);
  // Measured from the telemetry: the load kept the clearance above every region it passed over,
  // the empty hook on its way to bay-a and the load on its way to bay-b.
  const double clearance = config_.floor.clearance_m;
  const double empty = min_clearance(log, s->started_ns(), s->steps()[0].finished_ns(), config_.crane.hook.height_m);
  const double loaded =
      min_clearance(log, s->steps()[1].finished_ns(), s->steps()[2].finished_ns(), config_.crane.load_height_m);
  std::cout << "[ MEASURED ] to_pick " << to_pick->plan().duration_s() << " s, residual "
            << to_pick->outcome().residual_swing_rad() / kDeg << " deg; carry " << carry->plan().duration_s()
            << " s, residual " << carry->outcome().residual_swing_rad() / kDeg << " deg, final error "
            << carry->outcome().final_position_error_m() * 1e3 << " mm; smallest clearance: empty " << empty
            << " m, loaded " << loaded << " m (needed " << clearance << " m); order "
            << (s->finished_ns() - s->started_ns()) * 1e-9 << " s" << std::endl;
  EXPECT_GE(empty, clearance);
  EXPECT_GE(loaded, clearance);
}

// A cancel in each step: travelling empty (the crane stops swing-free, nothing on the hook),
// waiting for the attach (nothing on the hook), carrying (stops, the load stays on the hook and the
// status says where), waiting for the release (the load on the hook).
TEST_F(OrderSystemTest, CancelInEveryStepEndsTheOrderAndHoldsTheLoad) {
  ASSERT_TRUE(mes_->wait_for_stop_readers(2, 10.0));
  const Case cases[] = {{"cancel-to-pick", "press-feed", "bay-a", crane_dds::STEP_TO_PICK, false},
                        {"cancel-attach", "test-stand", "bay-a", crane_dds::STEP_ATTACH, false},
                        {"cancel-carry", "test-stand", "press-feed", crane_dds::STEP_CARRY, true},
                        {"cancel-release", "press-feed", "test-stand", crane_dds::STEP_RELEASE, true}};
  for (const Case& c : cases) {
    bring_to(c);
    if (HasFatalFailure()) return;
    ASSERT_TRUE(mes_->cancel_confirmed(c.id, "integration-test", 3.0)) << c.id << ": the cancel was not confirmed";
    const auto s = mes_->wait_final(c.id, 30.0);
    ASSERT_TRUE(s.has_value()) << c.id;
    EXPECT_EQ(s->state(), crane_dds::JOB_CANCELLED) << c.id << ": " << s->reason_text().to_string();
    EXPECT_EQ(s->reason_code().to_string(), "cancelled") << c.id;
    EXPECT_EQ(s->step(), c.step) << c.id << ": the step the order ended in";
    EXPECT_EQ(s->load_on_hook(), c.load_on_hook) << c.id;
    EXPECT_EQ(s->reason_text().to_string().find("on the hook") != std::string::npos, c.load_on_hook)
        << c.id << ": " << s->reason_text().to_string();
    // The crane is at rest and free for the next order.
    ASSERT_TRUE(eventually(
        [&] {
          const auto ctl = mes_->controller_status(config_.crane.id);
          return ctl && ctl->trolley_at_rest() && ctl->state() == crane_dds::CONTROLLER_IDLE;
        },
        15.0))
        << c.id;
  }
}

// An emergency stop in each step latches the crane and ends the order cancelled
// "emergency_stop", the load held where it is; after the reset the next order runs.
TEST_F(OrderSystemTest, EmergencyStopInEveryStepLatchesAndHoldsTheLoad) {
  ASSERT_TRUE(mes_->wait_for_stop_readers(2, 10.0));
  ASSERT_FALSE(mes_->open_resets());
  ASSERT_TRUE(mes_->wait_for_reset_readers(2, 10.0));
  const Case cases[] = {{"estop-to-pick", "press-feed", "bay-a", crane_dds::STEP_TO_PICK, false},
                        {"estop-attach", "test-stand", "bay-a", crane_dds::STEP_ATTACH, false},
                        {"estop-carry", "test-stand", "press-feed", crane_dds::STEP_CARRY, true},
                        {"estop-release", "press-feed", "test-stand", crane_dds::STEP_RELEASE, true}};
  for (const Case& c : cases) {
    bring_to(c);
    if (HasFatalFailure()) return;
    const auto confirmation = mes_->emergency_stop_confirmed(config_.crane.id, "integration-test", 3.0);
    ASSERT_TRUE(confirmation.confirmed()) << c.id << ": the emergency stop was not confirmed";
    const auto s = mes_->wait_final(c.id, 30.0);
    ASSERT_TRUE(s.has_value()) << c.id;
    EXPECT_EQ(s->state(), crane_dds::JOB_CANCELLED) << c.id << ": " << s->reason_text().to_string();
    EXPECT_EQ(s->reason_code().to_string(), "emergency_stop") << c.id;
    EXPECT_EQ(s->step(), c.step) << c.id;
    EXPECT_EQ(s->load_on_hook(), c.load_on_hook) << c.id << ": " << s->reason_text().to_string();
    reset_latch();
  }
  // Free again: an order runs to its end.
  ASSERT_TRUE(mes_->submit(order("after-resets", "bay-a", "test-stand")));
  ASSERT_TRUE(at_step("after-resets", crane_dds::STEP_ATTACH, 60.0));
  confirm("after-resets", true);
  ASSERT_TRUE(at_step("after-resets", crane_dds::STEP_RELEASE, 60.0));
  confirm("after-resets", false);
  const auto s = mes_->wait_final("after-resets", 10.0);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->state(), crane_dds::JOB_SUCCEEDED) << s->reason_text().to_string();
}

// Orders the crane cannot serve are rejected at once, with the reason; the crane keeps serving.
TEST_F(OrderSystemTest, OrdersNamingPlacesTheCraneCannotServeAreRejected) {
  ASSERT_TRUE(mes_->submit(order("to-nowhere", "bay-a", "nowhere")));
  auto s = mes_->wait_final("to-nowhere", 10.0);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->state(), crane_dds::JOB_REJECTED);
  EXPECT_EQ(s->reason_code().to_string(), "unknown_location") << s->reason_text().to_string();
  EXPECT_NE(s->reason_text().to_string().find("nowhere"), std::string::npos) << s->reason_text().to_string();

  // The yard is the one-axis yard crane's, 2.5 m along its rail: beyond the lab crane's.
  ASSERT_TRUE(mes_->submit(order("to-yard", "bay-a", "yard")));
  s = mes_->wait_final("to-yard", 10.0);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->state(), crane_dds::JOB_REJECTED);
  EXPECT_EQ(s->reason_code().to_string(), "unreachable_location") << s->reason_text().to_string();

  // Half an order (a pick without a drop) is refused by the dispatcher's reader.
  crane_dds::JobRequest half = order("half-order", "bay-a", "");
  ASSERT_TRUE(mes_->submit(half));
  s = mes_->wait_final("half-order", 10.0);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->state(), crane_dds::JOB_REJECTED);
  EXPECT_EQ(s->reason_code().to_string(), "bad_field") << s->reason_text().to_string();

  // A load 0.8 m tall under the hook clears neither the pallets nor the machine, and no way
  // round both is left between them: no route, and the region in the way named.
  crane_dds::JobRequest tall = order("tall-load", "test-stand", "bay-a");
  tall.load_height_m(0.8);
  ASSERT_TRUE(mes_->submit(tall));
  s = mes_->wait_final("tall-load", 10.0);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->state(), crane_dds::JOB_REJECTED);
  EXPECT_EQ(s->reason_code().to_string(), "no_route") << s->reason_text().to_string();

  // And a plain move of coordinates still runs on a plant with a floor.
  crane_dds::JobRequest plain = job("plain", 0.8, 0.4);
  plain.target_bridge_position_m(0.2);
  ASSERT_TRUE(mes_->submit(plain));
  s = mes_->wait_final("plain", 60.0);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->state(), crane_dds::JOB_SUCCEEDED) << s->reason_code().to_string() << ": " << s->reason_text().to_string();
}

}  // namespace crane::it
