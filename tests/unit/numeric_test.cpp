// The shared quadrature and 1-D search (crane/util/numeric.h): Gauss–Legendre exact for
// polynomials up to degree 15, the composite rule and the moment on smooth functions, golden
// section on known minima.

#include "crane/util/numeric.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>


namespace crane::numeric {
namespace {

// ∫ₐᵇ s^n ds.
double power_integral(int n, double a, double b) {
  return (std::pow(b, n + 1) - std::pow(a, n + 1)) / (n + 1);
}

TEST(GaussLegendre, WeightsSumToTwoAndNodesAreSymmetric) {
  double sum = 0.0;
  for (std::size_t i = 0; i < kGaussPoints; ++i) {
    sum += kGaussWeight[i];
    EXPECT_DOUBLE_EQ(kGaussNode[i], -kGaussNode[kGaussPoints - 1 - i]);
    EXPECT_DOUBLE_EQ(kGaussWeight[i], kGaussWeight[kGaussPoints - 1 - i]);
    if (i > 0) {
      EXPECT_LT(kGaussNode[i - 1], kGaussNode[i]);
    }
  }
  EXPECT_NEAR(sum, 2.0, 1e-15);
  const auto nodes = gauss_nodes(2.0, 4.0);
  for (std::size_t i = 0; i < kGaussPoints; ++i) EXPECT_DOUBLE_EQ(nodes[i], 3.0 + kGaussNode[i]);
}

TEST(GaussLegendre, IsExactForPolynomialsUpToDegree15) {
  for (int n = 0; n <= 15; ++n) {
    const double exact = power_integral(n, -0.3, 1.7);
    const double got = integrate([n](double s) { return std::pow(s, n); }, -0.3, 1.7);
    EXPECT_NEAR(got, exact, 1e-13 * std::max(1.0, std::abs(exact))) << "degree " << n;
  }
  // Degree 16 is the first the rule misses.
  const double exact = power_integral(16, -1.0, 1.0);
  EXPECT_GT(std::abs(integrate([](double s) { return std::pow(s, 16); }, -1.0, 1.0) - exact), 1e-6);
}

TEST(GaussLegendre, CompositeRuleConvergesOnSmoothFunctions) {
  const double exact = 1.0 - std::cos(3.0);  // ∫₀³ sin
  EXPECT_NEAR(integrate([](double s) { return std::sin(s); }, 0.0, 3.0, 1), exact, 1e-9);
  EXPECT_NEAR(integrate([](double s) { return std::sin(s); }, 0.0, 3.0, 4), exact, 1e-15);
  EXPECT_NEAR(integrate([](double s) { return std::exp(s); }, 0.0, 2.0, 3), std::exp(2.0) - 1.0, 1e-13);
  // One panel of the composite rule is the single-panel rule.
  const auto f = [](double s) { return std::exp(-s * s); };
  EXPECT_EQ(integrate(f, 0.2, 1.1, 1), integrate(f, 0.2, 1.1));
  // The integrand is called once per node, in increasing order.
  double last = -std::numeric_limits<double>::infinity();
  int calls = 0;
  integrate(
      [&](double s) {
        EXPECT_GT(s, last);
        last = s;
        ++calls;
        return 1.0;
      },
      0.0, 1.0, 3);
  EXPECT_EQ(calls, 3 * static_cast<int>(kGaussPoints));
}

TEST(GaussLegendre, IntegrateTwiceGivesSpeedAndDisplacement) {
  // A constant acceleration a over [t0, t1]: Δv = a (t1 − t0), Δx − v0 (t1 − t0) = a (t1 − t0)² / 2.
  const auto constant = integrate_twice([](double) { return 2.0; }, 1.0, 4.0);
  EXPECT_NEAR(constant.once, 6.0, 1e-14);
  EXPECT_NEAR(constant.twice, 9.0, 1e-14);
  // f = s³ on [0, 2]: ∫ s³ = 4, ∫ (2 − s) s³ = 2·4 − 32/5 = 1.6 (degree 4: exact).
  const auto cubic = integrate_twice([](double s) { return s * s * s; }, 0.0, 2.0);
  EXPECT_NEAR(cubic.once, 4.0, 1e-14);
  EXPECT_NEAR(cubic.twice, 1.6, 1e-14);
  // f = cos on [0, π/2]: ∫ cos = 1, ∫ (π/2 − s) cos s ds = 1 − cos(π/2) = 1.
  const auto wave = integrate_twice([](double s) { return std::cos(s); }, 0.0, std::numbers::pi / 2.0);
  EXPECT_NEAR(wave.once, 1.0, 1e-14);
  EXPECT_NEAR(wave.twice, 1.0, 1e-14);
  // The same as the plain integrals of f and (b − s) f.
  const auto f = [](double s) { return std::exp(s) * std::sin(3.0 * s); };
  const auto both = integrate_twice(f, 0.5, 1.5);
  EXPECT_NEAR(both.once, integrate(f, 0.5, 1.5), 1e-15);
  EXPECT_NEAR(both.twice, integrate([&](double s) { return (1.5 - s) * f(s); }, 0.5, 1.5), 1e-15);
}

TEST(GoldenSection, FindsAKnownMinimumWithinTheBracketTolerance) {
  const auto parabola = [](double x) { return (x - 0.3) * (x - 0.3) + 2.0; };
  // Each step shrinks the bracket by 1/φ: after n steps it is (1/φ)^n of the start.
  for (int steps : {16, 25, 32}) {
    const double width = 2.0 * std::pow(0.6180339887498949, steps);
    const Minimum m = golden_section_minimize(parabola, -1.0, 1.0, steps);
    EXPECT_NEAR(m.x, 0.3, width) << steps << " steps";
    EXPECT_NEAR(m.value, 2.0, width * width);
    EXPECT_EQ(m.value, parabola(m.x));
  }
  // A non-polynomial: cos has its minimum at π on [2, 4].
  const Minimum c = golden_section_minimize([](double x) { return std::cos(x); }, 2.0, 4.0, 40);
  EXPECT_NEAR(c.x, std::numbers::pi, 1e-7);
  EXPECT_NEAR(c.value, -1.0, 1e-14);
  // A minimum at the edge of the bracket: the search closes in on that edge.
  const Minimum edge = golden_section_minimize([](double x) { return x; }, 1.0, 2.0, 30);
  EXPECT_NEAR(edge.x, 1.0, 1e-6);
  // +∞ marks infeasible points: the search stays on the finite side.
  const auto fenced = [](double x) {
    return x < 0.5 ? std::numeric_limits<double>::infinity() : (x - 0.7) * (x - 0.7);
  };
  EXPECT_NEAR(golden_section_minimize(fenced, 0.4, 1.0, 40).x, 0.7, 1e-6);
}

TEST(GoldenSection, StopsAtARelativeBracketWidth) {
  int evaluations = 0;
  const auto f = [&](double x) {
    ++evaluations;
    return (x - 10.0) * (x - 10.0);
  };
  const Minimum m = golden_section_minimize_to(f, 5.0, 20.0, 1e-6);
  EXPECT_NEAR(m.x, 10.0, 20.0 * 1e-6);
  // A bracket of 15 down to 1e-6 · max(|lo|, |hi|) ≈ 1e-5 around x = 10: ln(15 / 1e-5) / ln φ ≈ 29.6,
  // so 30 steps, and the two evaluations to start.
  EXPECT_EQ(evaluations, 2 + 30);
  // The fixed-step form with as many steps gives the same point.
  EXPECT_EQ(golden_section_minimize(f, 5.0, 20.0, 30).x, m.x);
}

TEST(Brent, FindsSmoothMinimaInFewerEvaluationsThanGoldenSection) {
  int evaluations = 0;
  const auto f = [&](double x) {
    ++evaluations;
    return std::cos(x) + 0.1 * (x - 3.0) * (x - 3.0);
  };
  const Minimum m = brent_minimize_to(f, 2.0, 4.5, 1e-8);
  const int brent = evaluations;
  evaluations = 0;
  const Minimum g = golden_section_minimize_to(f, 2.0, 4.5, 1e-8);
  EXPECT_NEAR(m.x, g.x, 1e-7);
  EXPECT_LE(m.value, g.value + 1e-14);
  EXPECT_LT(brent * 2, evaluations) << brent << " vs " << evaluations;
  // A kink and a wall of +∞: golden steps still close in on the minimum.
  const auto kink = [](double x) {
    return x < 0.5 ? std::numeric_limits<double>::infinity() : std::abs(x - 0.7);
  };
  EXPECT_NEAR(brent_minimize_to(kink, 0.4, 1.0, 1e-9).x, 0.7, 1e-8);
  const auto wall = [](double x) { return x < 0.5 ? std::numeric_limits<double>::infinity() : x; };
  EXPECT_NEAR(brent_minimize_to(wall, 0.4, 1.0, 1e-9).x, 0.5, 1e-8);
}

TEST(RegulaFalsi, KeepsTheFeasibleEndOfTheBracket) {
  // A slack falling through zero at x = 2 (feasible below), and one rising through it.
  const auto falling = [](double x) { return 1.0 - x * x / 4.0; };
  const Crossing below = regula_falsi_feasible(falling, 0.0, falling(0.0), 3.0, falling(3.0), 1e-12, 0.0);
  EXPECT_GT(below.value, 0.0);
  EXPECT_LE(below.x, 2.0);
  EXPECT_NEAR(below.x, 2.0, 1e-11);
  const auto rising = [](double x) { return std::log(x); };
  const Crossing above = regula_falsi_feasible(rising, 0.5, rising(0.5), 4.0, rising(4.0), 1e-12, 0.0);
  EXPECT_GT(above.value, 0.0);
  EXPECT_NEAR(above.x, 1.0, 1e-11);
  // It stops once the feasible end's value is small enough, and bisects past −∞.
  const auto fenced = [](double x) { return x > 2.5 ? -std::numeric_limits<double>::infinity() : 2.0 - x; };
  const Crossing c = regula_falsi_feasible(fenced, 0.0, 2.0, 3.0, fenced(3.0), 1e-15, 1e-6);
  EXPECT_GT(c.value, 0.0);
  EXPECT_LE(c.value, 1e-6);
}

}  // namespace
}  // namespace crane::numeric
