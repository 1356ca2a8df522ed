// The crane with a bridge (crane/sim/crane_dynamics_3d.h): the exact 3-D model against the
// one-axis one, its energy, and the straight diagonal move that swings only in its own plane.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "crane/sim/crane_dynamics.h"
#include "crane/sim/crane_dynamics_3d.h"

namespace crane::sim {
namespace {

CraneParams lab() { return CraneParams{}; }

TEST(CraneDynamics3D, WithoutABridgeForceItIsTheOneAxisCrane) {
  CraneState one;
  one.cable_m = 0.6;
  one.theta_rad = 0.05;
  CraneState3D three;
  three.cable_m = 0.6;
  three.theta_x_rad = 0.05;
  CraneSimulator one_axis(lab(), one);
  CraneSimulator3D bridge(lab(), BridgeParams{}, three);
  for (int i = 0; i < 2000; ++i) {  // 2 s of a force profile and a hoist at 0.2 m/s
    const double f = 6.0 * std::sin(0.01 * i);
    const HoistSetpoint hoist{0.6 + 0.2e-3 * i, 0.2, 0.0};
    one_axis.advance(f, hoist, 1e-3, 1e-3);
    bridge.advance(f, 0.0, hoist, 1e-3, 1e-3);
  }
  const CraneState& a = one_axis.state();
  const CraneState3D& b = bridge.state();
  EXPECT_NEAR(b.x_m, a.x_m, 1e-12);
  EXPECT_NEAR(b.xd_mps, a.xd_mps, 1e-12);
  EXPECT_NEAR(b.theta_x_rad, a.theta_rad, 1e-12);
  EXPECT_NEAR(b.theta_xd_radps, a.thetad_radps, 1e-12);
  EXPECT_EQ(b.y_m, 0.0);
  EXPECT_EQ(b.theta_y_rad, 0.0);
  EXPECT_NEAR(b.cable_m, a.cable_m, 1e-12);
}

TEST(CraneDynamics3D, EnergyIsKeptWithoutDrivesFrictionAndHoisting) {
  CraneParams p = lab();
  p.friction_static_n = 0.0;
  p.friction_kr_ns2pm2 = 0.0;
  BridgeParams b;
  b.friction_static_n = 0.0;
  b.friction_kr_ns2pm2 = 0.0;
  CraneState3D s;
  s.cable_m = 0.5;
  s.theta_x_rad = 0.3;  // a spherical swing: both angles and both rates
  s.theta_y_rad = -0.2;
  s.theta_xd_radps = 0.4;
  s.theta_yd_radps = 0.9;
  s.xd_mps = 0.1;
  CraneSimulator3D sim(p, b, s);
  const double e0 = mechanical_energy(p, b, sim.state());
  double worst = 0.0;
  for (int i = 0; i < 10000; ++i) {  // 10 s
    sim.advance(0.0, 0.0, HoistSetpoint{0.5, 0.0, 0.0}, 1e-3, 1e-3);
    worst = std::max(worst, std::abs(mechanical_energy(p, b, sim.state()) - e0));
  }
  EXPECT_LT(worst, 1e-9 * std::max(1.0, std::abs(e0))) << "energy " << e0 << " J";
  EXPECT_GT(std::abs(sim.state().y_m), 1e-3) << "the swing moved the bridge: the axes are coupled";
}

TEST(CraneDynamics3D, AStraightDiagonalMoveSwingsOnlyInItsOwnPlane) {
  // Prescribed accelerations along a path at 30°, with hoisting: the exact model's out-of-plane
  // swing stays zero and the in-plane swing is the one-axis pendulum's along the path.
  const double psi = std::numbers::pi / 6.0, g = 9.81;
  double tx = 0.0, txd = 0.0, ty = 0.0, tyd = 0.0;  // 3-D
  double phi = 0.0, phid = 0.0;                     // the path's own pendulum
  double L = 0.4, Ld = 0.1;
  const double h = 1e-4;
  double worst_out_of_plane = 0.0, worst_angle = 0.0;
  for (int i = 0; i < 30000; ++i) {  // 3 s, semi-implicit Euler on both (the same steps)
    const double t = i * h;
    const double sdd = t < 1.0 ? 0.5 : (t < 2.0 ? 0.0 : -0.5);
    const model::Cable cable{L, Ld, 0.0};
    const auto [txdd, tydd] =
        swing_accelerations(tx, txd, ty, tyd, sdd * std::cos(psi), sdd * std::sin(psi), cable, g);
    const auto [phidd, zero] = swing_accelerations(phi, phid, 0.0, 0.0, sdd, 0.0, cable, g);
    EXPECT_EQ(zero, 0.0);
    txd += h * txdd;
    tyd += h * tydd;
    tx += h * txd;
    ty += h * tyd;
    phid += h * phidd;
    phi += h * phid;
    L += h * Ld;
    // The cable direction's component across the path's vertical plane.
    const double across = -std::sin(psi) * std::sin(tx) * std::cos(ty) + std::cos(psi) * std::sin(ty);
    worst_out_of_plane = std::max(worst_out_of_plane, std::abs(across));
    worst_angle = std::max(worst_angle, std::abs(total_swing(tx, ty) - std::abs(phi)));
  }
  EXPECT_LT(worst_out_of_plane, 1e-6);
  EXPECT_LT(worst_angle, 1e-4);
  EXPECT_GT(std::abs(phi), 1e-3) << "the payload did swing";
  EXPECT_NEAR(std::sin(ty), std::sin(psi) * std::sin(phi), 1e-4) << "sin θy = sin ψ · sin φ";
}

TEST(CraneDynamics3D, TotalSwingIsTheAngleFromTheVertical) {
  EXPECT_NEAR(total_swing(0.1, 0.0), 0.1, 1e-15);
  EXPECT_NEAR(total_swing(0.0, -0.1), 0.1, 1e-15);
  EXPECT_NEAR(total_swing(0.1, 0.1), std::acos(std::cos(0.1) * std::cos(0.1)), 1e-15);
}

TEST(CraneDynamics3D, TheBrakeHoldsBothAxesAndTheHoistWhileThePayloadSwings) {
  CraneState3D s;
  s.cable_m = 0.6;
  s.xd_mps = 0.2;
  s.yd_mps = -0.1;
  s.theta_x_rad = 0.05;
  s.theta_y_rad = 0.03;
  CraneSimulator3D sim(lab(), BridgeParams{}, s);
  sim.apply_brake();
  EXPECT_TRUE(sim.braked());
  for (int i = 0; i < 500; ++i) sim.advance(30.0, -30.0, HoistSetpoint{0.8, 0.3, 0.0}, 1e-3, 2.5e-4);
  EXPECT_EQ(sim.state().x_m, 0.0);
  EXPECT_EQ(sim.state().y_m, 0.0);
  EXPECT_EQ(sim.state().xd_mps, 0.0);
  EXPECT_EQ(sim.state().yd_mps, 0.0);
  EXPECT_EQ(sim.state().xdd_mps2, 0.0);
  EXPECT_EQ(sim.state().ydd_mps2, 0.0);
  EXPECT_EQ(sim.state().cable_m, 0.6);  // the hoist held, whatever the set-point
  EXPECT_EQ(sim.state().cabled_mps, 0.0);
  EXPECT_NE(sim.state().theta_x_rad, 0.05) << "the payload swings on under the stopped crane";
  EXPECT_NE(sim.state().theta_y_rad, 0.03);
  sim.release_brake();
  sim.advance(30.0, -30.0, HoistSetpoint{0.6, 0.0, 0.0}, 0.01, 2.5e-4);
  EXPECT_GT(sim.state().x_m, 0.0);
  EXPECT_LT(sim.state().y_m, 0.0);
}

TEST(CraneDynamics3D, ARunwayEndStopStopsTheBridgeAndCutsTheDriveTowardsIt) {
  CraneState3D s;
  s.cable_m = 0.6;
  s.y_m = 1.4;
  CraneSimulator3D sim(lab(), BridgeParams{}, s);
  sim.set_rail_end_stops(-0.02, 1.02);
  sim.set_runway_end_stops(-0.02, 1.52);
  for (int i = 0; i < 3000; ++i) sim.advance(20.0, 40.0, HoistSetpoint{0.6, 0.0, 0.0}, 1e-3, 2.5e-4);
  EXPECT_EQ(sim.end_stop_y(), 1);
  EXPECT_EQ(sim.end_stop_trips_y(), 1);
  EXPECT_NEAR(sim.state().y_m, 1.52, 0.01);
  EXPECT_EQ(sim.state().yd_mps, 0.0);
  EXPECT_EQ(sim.state().ydd_mps2, 0.0) << "held: the drive towards the switch cut";
  EXPECT_EQ(sim.end_stop_x(), 1) << "the trolley, pushed on, reaches its own switch";
  EXPECT_EQ(sim.end_stop_trips_x(), 1);
  EXPECT_EQ(sim.state().xd_mps, 0.0);
  EXPECT_NE(sim.state().theta_y_rad, 0.0) << "the payload swings on";
  // A force inward drives the bridge back onto the runway; the trolley stays held.
  for (int i = 0; i < 300; ++i) sim.advance(20.0, -40.0, HoistSetpoint{0.6, 0.0, 0.0}, 1e-3, 2.5e-4);
  EXPECT_EQ(sim.end_stop_y(), 0);
  EXPECT_LT(sim.state().y_m, 1.52);
  EXPECT_LT(sim.state().yd_mps, 0.0);
  EXPECT_EQ(sim.end_stop_x(), 1);
  EXPECT_EQ(sim.end_stop_trips_y(), 1);
}

TEST(CraneDynamics3D, TheHoistStopsAtTheEndsOfItsRange) {
  CraneState3D s;
  s.cable_m = 0.6;
  CraneSimulator3D sim(lab(), BridgeParams{}, s);
  sim.set_hoist_range(0.2, 0.8);
  sim.advance(0.0, 0.0, HoistSetpoint{0.6, 0.5, 0.0}, 1.0, 2.5e-4);
  EXPECT_EQ(sim.state().cable_m, 0.8);
  EXPECT_EQ(sim.state().cabled_mps, 0.0);
  sim.advance(0.0, 0.0, HoistSetpoint{0.8, -1.0, 0.0}, 1.0, 2.5e-4);
  EXPECT_EQ(sim.state().cable_m, 0.2);
}

}  // namespace
}  // namespace crane::sim
