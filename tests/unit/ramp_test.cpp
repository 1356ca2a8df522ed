// Stage-1 ramp: swing polynomial, cable profile, and the accuracy of the double integration.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "crane/plan/ramp.h"

namespace crane::plan {
namespace {

RampShape experiment_ramp() { return RampShape{1.0, 4.2237, 1.0, 0.4, 0.4, 9.81}; }
RampShape hoisting_ramp() { return RampShape{3.07, 0.0084, 1.0, 3.0, 1.5, 9.81}; }

double relative(double a, double b) { return std::abs(a - b) / std::abs(b); }

TEST(Ramp, PeakSwingIsKT6Over64AtHalfTime) {
  const RampShape r = experiment_ramp();
  EXPECT_NEAR(std::abs(r.swing(0.5).theta_rad), r.peak_swing_rad(), 1e-15);
  EXPECT_NEAR(r.peak_swing_rad(), 4.2237 / 64.0, 1e-12);
  // Direction convention: forward travel swings the payload back (θ < 0).
  EXPECT_LT(r.swing(0.3).theta_rad, 0.0);
  RampShape back = r;
  back.direction = -1.0;
  EXPECT_GT(back.swing(0.3).theta_rad, 0.0);
}

TEST(Ramp, SwingDerivativesMatchFiniteDifferences) {
  const RampShape r = hoisting_ramp();
  const double h = 1e-5;
  for (double tau : {0.2, 1.1, 1.9, 2.8}) {
    const auto s = r.swing(tau);
    EXPECT_NEAR(s.rate_radps, (r.swing(tau + h).theta_rad - r.swing(tau - h).theta_rad) / (2 * h), 1e-8);
    EXPECT_NEAR(s.accel_radps2, (r.swing(tau + h).rate_radps - r.swing(tau - h).rate_radps) / (2 * h), 1e-8);
    const auto c = r.cable(tau);
    EXPECT_NEAR(c.speed_mps, (r.cable(tau + h).length_m - r.cable(tau - h).length_m) / (2 * h), 1e-8);
    EXPECT_NEAR(c.accel_mps2, (r.cable(tau + h).speed_mps - r.cable(tau - h).speed_mps) / (2 * h), 1e-8);
  }
}

TEST(Ramp, SwingAndCableVanishToSecondOrderAtBothEnds) {
  const RampShape r = hoisting_ramp();
  for (double tau : {0.0, r.duration_s}) {
    const auto s = r.swing(tau);
    EXPECT_EQ(s.theta_rad, 0.0);
    EXPECT_EQ(s.rate_radps, 0.0);
    EXPECT_EQ(s.accel_radps2, 0.0);
    EXPECT_EQ(r.cable(tau).speed_mps, 0.0);
    EXPECT_NEAR(r.cable(tau).accel_mps2, 0.0, 1e-15);
  }
  EXPECT_DOUBLE_EQ(r.cable(0.0).length_m, 3.0);
  EXPECT_DOUBLE_EQ(r.cable(r.duration_s).length_m, 1.5);
  EXPECT_NEAR(r.peak_hoist_speed_mps(), 1.875 * 1.5 / 3.07, 1e-12);
}

// The planner's coarse integration against one 256× finer: relative error below 1e-9.
TEST(Ramp, PlanningIntegrationIsAccurateToOnePartInABillion) {
  const RampShape shapes[] = {experiment_ramp(), hoisting_ramp(),
                              RampShape{2.0, 0.04, -1.0, 1.0, 2.5, 9.81},   // lowering, backwards
                              RampShape{1.2, 1.2, 1.0, 0.5, 0.5, 9.81}};    // large swing ≈ 0.057·… rad
  for (const auto& shape : shapes) {
    const RampSummary coarse = summarize_ramp(shape, kPlanningPanels);
    const RampSummary fine = summarize_ramp(shape, 256 * kPlanningPanels);
    EXPECT_LT(relative(coarse.end_speed_mps, fine.end_speed_mps), 1e-9);
    EXPECT_LT(relative(coarse.displacement_m, fine.displacement_m), 1e-9);
  }
}

TEST(Ramp, SmallAngleClosedFormForConstantCable) {
  // For small swings: v = g k T⁷ / 140 and X1 = v T / 2.
  const RampShape r{1.0, 1e-4, 1.0, 0.4, 0.4, 9.81};
  const Ramp ramp(r);
  EXPECT_LT(relative(ramp.end_speed_mps(), 9.81 * 1e-4 / 140.0), 1e-6);
  EXPECT_LT(relative(ramp.displacement_m(), 0.5 * ramp.end_speed_mps()), 1e-6);
}

TEST(Ramp, EvaluationAtAnyTimeMatchesFineIntegration) {
  const RampShape shape = hoisting_ramp();
  const Ramp ramp(shape);
  const Ramp fine(shape, 4096);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> when(0.0, shape.duration_s);
  for (int i = 0; i < 50; ++i) {
    const double tau = when(rng);
    const auto a = ramp.trolley(tau), b = fine.trolley(tau);
    EXPECT_NEAR(a.speed_mps, b.speed_mps, 1e-12);
    EXPECT_NEAR(a.displacement_m, b.displacement_m, 1e-12);
    EXPECT_DOUBLE_EQ(a.accel_mps2, shape.trolley_accel(tau));
  }
  EXPECT_DOUBLE_EQ(ramp.trolley(shape.duration_s).speed_mps, ramp.end_speed_mps());
}

TEST(Ramp, SignMarginMatchesTheLinearAnalysis) {
  // Constant cable, tiny swing: min d·ẍ/ẍ_ref sits at T/2 and equals g T²/(96 L) − 1/4.
  for (double t : {0.8, 1.0, 1.5}) {
    const RampShape r{t, 1e-6, 1.0, 0.4, 0.4, 9.81};
    const double expected = 9.81 * t * t / (96.0 * 0.4) - 0.25;
    EXPECT_NEAR(sign_margin(r), expected, 1e-6) << "T = " << t;
  }
  // The boundary of the sign condition is T = sqrt(24 L / g).
  const double t_sign = std::sqrt(24.0 * 0.4 / 9.81);
  EXPECT_GT(sign_margin(RampShape{t_sign * 1.001, 1e-6, 1.0, 0.4, 0.4, 9.81}), 0.0);
  EXPECT_LT(sign_margin(RampShape{t_sign * 0.999, 1e-6, 1.0, 0.4, 0.4, 9.81}), 0.0);
}

}  // namespace
}  // namespace crane::plan
