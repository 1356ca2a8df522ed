#pragma once
// The quadrature and the 1-D search of the planner and the ramps (plan/ramp.h,
// plan/stop_ramp.h, plan/planner.h), in one place.
//
// Quadrature: the 8-point Gauss–Legendre rule. On one panel [a, b] it is exact for polynomials
// of degree ≤ 15; for the smooth integrands of the ramps (the trolley acceleration of the exact
// model) its error falls like h¹⁶ with the panel length h. Composite rules split [a, b] into
// equal panels; the callers choose the panel count (the planner's 4 panels per ramp give a
// relative error below 1e-9, plan/ramp.h). The integrand is called once per node, in order of
// increasing s, so a caller may record what it computes there.
//
// 1-D search: golden-section minimisation on a bracket, for a fixed number of steps or to a
// relative width (each step shrinks the bracket by 1/φ ≈ 0.618: 16 steps to ~4.6e-4 of it, 25 to
// ~6e-6, 32 to ~2e-7). It finds a local minimum of a function that is unimodal on the bracket;
// the caller finds the bracket (a sampled minimum and its two neighbours, a box around a guess).
// Used by the ramps' sign margins and peaks, the stop ramp's fallbacks and the planner's
// finishing step. Brent's method (golden section with parabolic steps where they are safe)
// needs far fewer evaluations where f is smooth near its minimum and falls back to golden
// steps where it is not (a kink, a wall of +∞): the planner's boundary search.
//
// Root search: regula falsi (Illinois) on a bracket, keeping its feasible end (the planner's
// largest k0 a limit allows, the durations where a bound on k0 changes hands).
//
// Header-only templates: the integrands are lambdas that the compiler inlines.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

namespace crane::numeric {

/// Nodes of the 8-point Gauss–Legendre rule on [−1, 1], increasing.
inline constexpr std::array<double, 8> kGaussNode = {
    -0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
    0.1834346424956498,  0.5255324099163290,  0.7966664774136267,  0.9602898564975363};
/// Weights of the rule, in the order of the nodes (they sum to 2).
inline constexpr std::array<double, 8> kGaussWeight = {
    0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
    0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};
inline constexpr std::size_t kGaussPoints = kGaussNode.size();

/// The nodes of the rule mapped onto [a, b]: (a + b)/2 + (b − a)/2 · kGaussNode[i]. The weight
/// of node i on [a, b] is (b − a)/2 · kGaussWeight[i].
inline std::array<double, kGaussPoints> gauss_nodes(double a, double b) {
  const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
  std::array<double, kGaussPoints> out{};
  for (std::size_t i = 0; i < kGaussPoints; ++i) out[i] = mid + half * kGaussNode[i];
  return out;
}

/// ∫ₐᵇ f(s) ds by the rule on one panel.
template <typename F>
double integrate(F&& f, double a, double b) {
  const auto s = gauss_nodes(a, b);
  double sum = 0.0;
  for (std::size_t i = 0; i < kGaussPoints; ++i) sum += kGaussWeight[i] * f(s[i]);
  return 0.5 * (b - a) * sum;
}

/// ∫ₐᵇ f(s) ds by the rule on `panels` ≥ 1 equal panels.
template <typename F>
double integrate(F&& f, double a, double b, int panels) {
  const double h = (b - a) / panels;
  double sum = 0.0;
  for (int p = 0; p < panels; ++p) sum += integrate(f, a + p * h, p + 1 == panels ? b : a + (p + 1) * h);
  return sum;
}

/// One integral and its moment about the panel's end over [a, b]: for an acceleration f, the
/// speed gained and the displacement beyond v(a)·(b − a).
struct PanelIntegral {
  double once = 0.0;   ///< ∫ₐᵇ f(s) ds
  double twice = 0.0;  ///< ∫ₐᵇ (b − s) f(s) ds = ∫ₐᵇ ∫ₐᵗ f(s) ds dt
};

/// Both integrals of f over [a, b] by the rule on one panel (f called once per node).
template <typename F>
PanelIntegral integrate_twice(F&& f, double a, double b) {
  const auto s = gauss_nodes(a, b);
  PanelIntegral out;
  for (std::size_t i = 0; i < kGaussPoints; ++i) {
    const double v = f(s[i]);
    out.once += kGaussWeight[i] * v;
    out.twice += kGaussWeight[i] * (b - s[i]) * v;
  }
  const double half = 0.5 * (b - a);
  out.once *= half;
  out.twice *= half;
  return out;
}

/// A point found by a search and the function's value there.
struct Minimum {
  double x = 0.0;
  double value = 0.0;
};

/// Golden-section minimisation of f on [lo, hi], a bracket shrinking by 1/φ per step until
/// done(lo, hi, steps taken) (one evaluation of f per step, two to start). Returns the better of
/// the two last interior points (the first on a tie). f should be unimodal on [lo, hi];
/// otherwise the result is some local minimum. f may return +∞ (an infeasible point) but should
/// not return NaN: the comparisons treat NaN arbitrarily.
template <typename F, typename Done>
Minimum golden_section_minimize_until(F&& f, double lo, double hi, Done&& done) {
  constexpr double kInvPhi = 0.6180339887498949;  // 1/φ
  double x1 = hi - kInvPhi * (hi - lo), x2 = lo + kInvPhi * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  for (int it = 0; !done(lo, hi, it); ++it) {
    if (f1 <= f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - kInvPhi * (hi - lo);
      f1 = f(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + kInvPhi * (hi - lo);
      f2 = f(x2);
    }
  }
  return f1 <= f2 ? Minimum{x1, f1} : Minimum{x2, f2};
}

/// Golden-section minimisation in a fixed number of steps (2 + steps evaluations of f).
template <typename F>
Minimum golden_section_minimize(F&& f, double lo, double hi, int steps) {
  return golden_section_minimize_until(f, lo, hi, [steps](double, double, int it) { return it >= steps; });
}

/// Golden-section minimisation until the bracket is at most rel_tol · max(|lo|, |hi|) wide.
template <typename F>
Minimum golden_section_minimize_to(F&& f, double lo, double hi, double rel_tol) {
  return golden_section_minimize_until(f, lo, hi, [rel_tol](double l, double h, int) {
    return !(h - l > rel_tol * std::max(std::abs(l), std::abs(h)));
  });
}

/// A point found by a bracketing root search: the bracket's end where the function is > 0.
struct Crossing {
  double x = 0.0;
  double value = 0.0;
};

/// Regula falsi with the Illinois modification on a bracket whose ends straddle a crossing of f
/// from > 0 to ≤ 0: f(a) = fa, f(b) = fb, exactly one of them > 0 (a slack: the feasible end).
/// Narrows the bracket until it is at most rel_tol · max(|a|, |b|) wide or the feasible end's
/// value is at most value_tol, and returns that end, so the result is always feasible. A
/// non-finite value (an end where f is −∞) takes a bisection step instead. At most 100 steps.
template <typename F>
Crossing regula_falsi_feasible(F&& f, double a, double fa, double b, double fb, double rel_tol,
                               double value_tol) {
  const bool a_feasible = fa > 0.0;
  double wa = fa, wb = fb;  // the values interpolated: halved when the other end stays put
  int side = 0;             // which end moved last: −1 a, +1 b
  for (int it = 0; it < 100; ++it) {
    const double f_feasible = a_feasible ? fa : fb;
    if (!(std::abs(b - a) > rel_tol * std::max(std::abs(a), std::abs(b))) || f_feasible <= value_tol) break;
    double x = std::isfinite(wa) && std::isfinite(wb) ? b - wb * (b - a) / (wb - wa) : 0.5 * (a + b);
    if (!(x > std::min(a, b) && x < std::max(a, b))) x = 0.5 * (a + b);
    const double fx = f(x);
    if ((fx > 0.0) == a_feasible) {
      a = x; fa = wa = fx;
      if (side == -1) wb *= 0.5;
      side = -1;
    } else {
      b = x; fb = wb = fx;
      if (side == 1) wa *= 0.5;
      side = 1;
    }
  }
  return a_feasible ? Crossing{a, fa} : Crossing{b, fb};
}

/// Brent's minimisation of f on [lo, hi] (Brent 1973, "localmin"): golden-section steps, and
/// parabolic steps through the three best points where they stay well inside the bracket. Stops
/// when the bracket is at most about rel_tol · |x| wide around the best point x. Same contract
/// as the golden-section search: f unimodal on [lo, hi]; +∞ allowed (such points only take
/// golden steps), NaN not.
template <typename F>
Minimum brent_minimize_to(F&& f, double lo, double hi, double rel_tol) {
  constexpr double kGoldenStep = 0.3819660112501051;  // 2 − φ
  double a = lo, b = hi;
  double x = a + kGoldenStep * (b - a), w = x, v = x;
  double fx = f(x), fw = fx, fv = fx;
  double d = 0.0, e = 0.0;
  for (int it = 0; it < 500; ++it) {
    const double mid = 0.5 * (a + b);
    const double tol1 = 0.25 * rel_tol * std::abs(x) + 1e-300, tol2 = 2.0 * tol1;
    if (std::abs(x - mid) <= tol2 - 0.5 * (b - a)) break;
    bool golden = true;
    if (std::abs(e) > tol1) {
      // Parabola through (x, fx), (w, fw), (v, fv); its vertex is x + p / q.
      const double r = (x - w) * (fx - fv);
      double q = (x - v) * (fx - fw);
      double p = (x - v) * q - (x - w) * r;
      q = 2.0 * (q - r);
      if (q > 0.0) p = -p;
      q = std::abs(q);
      const double e_before = e;
      e = d;
      if (std::abs(p) < std::abs(0.5 * q * e_before) && p > q * (a - x) && p < q * (b - x)) {
        d = p / q;
        const double u = x + d;
        if (u - a < tol2 || b - u < tol2) d = std::copysign(tol1, mid - x);
        golden = false;
      }
    }
    if (golden) {
      e = (x >= mid) ? a - x : b - x;
      d = kGoldenStep * e;
    }
    const double u = std::abs(d) >= tol1 ? x + d : x + std::copysign(tol1, d);
    const double fu = f(u);
    if (fu <= fx) {
      (u >= x ? a : b) = x;
      v = w; fv = fw;
      w = x; fw = fx;
      x = u; fx = fu;
    } else {
      (u < x ? a : b) = u;
      if (fu <= fw || w == x) {
        v = w; fv = fw;
        w = u; fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = u; fv = fu;
      }
    }
  }
  return Minimum{x, fx};
}

}  // namespace crane::numeric
