#include "crane/plan/stop_ramp.h"

#include "crane/util/numeric.h"
#include "crane/util/text.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace crane::plan {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Panels per trial duration in the search (as the planner: relative error ~1e-9 or better), of
/// the 8-point Gauss–Legendre rule (util/numeric.h).
constexpr int kSearchPanels = kPlanningPanels;
constexpr int kSearchNodes = kSearchPanels * static_cast<int>(numeric::kGaussPoints);

/// Scan ratio and bisection tolerance of the duration search.
constexpr double kScanRatio = 1.15;
constexpr double kBisectRelTol = 1e-6;
/// Golden-section steps refining a sampled extremum (bracket shrinks to 5e-4 of two gaps).
constexpr int kRefineSteps = 16;
/// Golden-section steps refining the peak swing and hoist speed (cheap polynomials).
constexpr int kPeakSteps = 32;
/// A dip of d·ẍ below zero before the deceleration, relative to max |ẍ|, that is ignored.
constexpr double kDipTolerance = 1e-6;
/// Golden-section steps of the fallbacks (relaxed bounds, best effort) between scan points.
constexpr int kFallbackSteps = 20;

/// Below these the start counts as at rest [m/s, rad, rad/s, rad/s², m/s, m/s²].
constexpr double kRestSpeed = 1e-9;
constexpr double kRestSwing = 1e-9;

// Polynomials in u = τ/Ts on [0, 1], lowest power first.
using Poly = std::array<double, 7>;
constexpr Poly kH0 = {1, 0, 0, -10, 15, -6, 0};        // 1 at 0, θ' θ'' 0, all zero at 1
constexpr Poly kH1 = {0, 1, 0, -6, 8, -3, 0};          // slope 1 at 0
constexpr Poly kH2 = {0, 0, 0.5, -1.5, 1.5, -0.5, 0};  // curvature 1 at 0
constexpr Poly kBump = {0, 0, 0, 1, -3, 3, -1};        // u³ (1 − u)³

struct PolyValue {
  double p = 0.0, dp = 0.0, ddp = 0.0;  // value and first two derivatives in u
};

PolyValue poly_at(const Poly& a, double u) {
  double p = a[6], dp = 0.0, half_ddp = 0.0;
  for (int k = 5; k >= 0; --k) {
    half_ddp = half_ddp * u + dp;
    dp = dp * u + p;
    p = p * u + a[k];
  }
  return {p, dp, 2.0 * half_ddp};
}

double third_derivative_at_one(const Poly& a) {
  double sum = 0.0;
  for (int k = 3; k < 7; ++k) sum += k * (k - 1) * (k - 2) * a[k];
  return sum;
}

/// p0·H0 + v0·H1 + a0·H2 + p1·(1 − H0); v0 and a0 are derivatives in u.
Poly hermite(double p0, double v0, double a0, double p1) {
  Poly out{};
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k] = p0 * kH0[k] + v0 * kH1[k] + a0 * kH2[k] + p1 * ((k == 0 ? 1.0 : 0.0) - kH0[k]);
  }
  return out;
}

bool finite_start(const StopStart& s) {
  for (double v : {s.x_m, s.xd_mps, s.theta_rad, s.thetad_radps, s.thetadd_radps2, s.cable_m, s.cabled_mps,
                   s.cabledd_mps2}) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

/// Edges of `N` Gauss–Legendre panels on [0, ts], one edge at th when 0 < th < ts: the cable
/// profile ends there, so ẍ has a kink (a jump in its second derivative) the rule must not straddle.
template <int N>
std::array<double, N + 1> panel_edges(double ts, double th) {
  std::array<double, N + 1> edges{};
  int first = N;
  if (th > 0.0 && th < ts) first = std::clamp(static_cast<int>(std::lround(N * th / ts)), 1, N - 1);
  const double split = first == N ? ts : th;
  for (int i = 0; i <= first; ++i) edges[i] = split * i / first;
  for (int i = first + 1; i <= N; ++i) edges[i] = split + (ts - split) * (i - first) / (N - first);
  edges[N] = ts;
  return edges;
}

}  // namespace

// ---- Shape -------------------------------------------------------------------------------------

model::Swing StopRamp::Shape::swing(double tau) const {
  const double inv = 1.0 / duration_s;
  const double u = tau * inv;
  const PolyValue b = poly_at(swing_base, u), k = poly_at(kBump, u);
  return {b.p + swing_free * k.p, (b.dp + swing_free * k.dp) * inv, (b.ddp + swing_free * k.ddp) * inv * inv};
}

model::Cable StopRamp::Shape::cable_at(double tau) const {
  if (tau >= cable_duration_s)
    return {cable[0] + cable[1] + cable[2] + cable[3] + cable[4] + cable[5] + cable[6], 0.0, 0.0};
  const double inv = 1.0 / cable_duration_s;
  const PolyValue c = poly_at(cable, tau * inv);
  return {c.p, c.dp * inv, c.ddp * inv * inv};
}

double StopRamp::Shape::trolley_accel(double tau) const {
  return model::trolley_acceleration(swing(tau), cable_at(tau), gravity_mps2);
}

StopStart stop_start(const TrajectorySample& r) {
  return StopStart{r.x_m,     r.xd_mps,     r.theta_rad,   r.thetad_radps, r.thetadd_radps2,
                   r.cable_m, r.cabled_mps, r.cabledd_mps2};
}

// ---- Planning ------------------------------------------------------------------------------------

/// The duration search for one direction of travel, and the assembly of the final ramp.
class StopRampBuilder {
 public:
  StopRampBuilder(const StopStart& start, const CraneLimits& limits, double direction)
      : s_(start), limits_(limits), d_(direction), g_(limits.gravity_mps2) {
    cable_lo_ = std::max(limits.cable_min_m, 0.25 * start.cable_m);
    cable_hi_ = std::max(limits.cable_max_m, cable_lo_);
    hoisting_ = std::abs(start.cabled_mps) > kRestSpeed || std::abs(start.cabledd_mps2) > kRestSpeed;
  }

  /// What one trial duration gives.
  struct Trial {
    double duration_s = 0.0;
    bool valid = false;          // the exact model could be solved along the whole ramp
    double swing_free = 0.0;     // C
    double sign_margin = -kInf;  // ≥ 0: ẍ changes sign at most once, from +d to −d
    double peak_speed = kInf, peak_swing = kInf, peak_hoist = 0.0;
    double cable_min = 0.0, cable_max = 0.0;
    bool sign_ok() const { return valid && sign_margin >= 0.0; }
  };

  double excess(const Trial& t) const {
    double e = std::max(t.peak_speed / limits_.trolley_speed_max_mps, t.peak_swing / limits_.swing_limit_rad);
    if (hoisting_) e = std::max(e, t.peak_hoist / limits_.hoist_speed_max_mps);
    return std::isnan(e) ? kInf : e;
  }
  bool cable_ok(const Trial& t) const {
    return t.valid && t.cable_min >= std::max(limits_.cable_min_m, 0.0) && t.cable_max <= limits_.cable_max_m;
  }
  bool sign_ok(const Trial& t) const { return t.sign_ok(); }
  bool bounds_ok(const Trial& t) const { return t.valid && excess(t) <= 1.0; }
  bool strict(const Trial& t) const { return sign_ok(t) && bounds_ok(t) && cable_ok(t); }

  /// The duration search: the chosen trial and how completely it meets the conditions.
  struct Choice {
    Trial trial;
    StopFit fit = StopFit::kBestEffort;
  };
  std::optional<Choice> search() {
    const double t_sign = std::sqrt(24.0 * s_.cable_m / g_);  // stage-3 sign bound, cruise start
    const double t_min = 1e-6 * t_sign;
    const double t_max = 8.0 * t_sign;
    const auto is_strict = [this](const Trial& t) { return strict(t); };
    // From a strictly feasible trial, walk down to the first infeasible duration, then bisect.
    const auto walk_down = [&](Trial feasible) {
      while (feasible.duration_s > t_min) {
        const Trial next = evaluate(std::max(feasible.duration_s / kScanRatio, t_min));
        if (!strict(next)) return Choice{boundary(next, feasible, is_strict), StopFit::kStrict};
        feasible = next;
      }
      return Choice{feasible, StopFit::kStrict};
    };
    // A start that already decelerates (a cancel in stage 3) lies on a swing of the form
    // θ = c·u³(T − u)³, u the time left to its end. With A = −θ̇/θ = 3/u − 3/(T − u) and
    // B = θ̈/θ = A² − 3/u² − 3/(T − u)², 1/u = (A ± √(5A² − 6B)) / 6: the time the plan itself
    // would take to stop. Try that first (the feasible durations can be a short interval far
    // below the scan), then walk down from it. If the hoist follows the plan's smoothstep, the
    // stop lowers to the plan's set-down cable rather than coasting: with both, the trial at
    // Ts = u is the rest of the plan itself.
    const double accel0 = d_ * model::trolley_acceleration({s_.theta_rad, s_.thetad_radps, s_.thetadd_radps2},
                                                           {s_.cable_m, s_.cabled_mps, s_.cabledd_mps2}, g_);
    if (accel0 < 0.0 && s_.theta_rad != 0.0) {
      const double a = -s_.thetad_radps / s_.theta_rad, b = s_.thetadd_radps2 / s_.theta_rad;
      const double root = std::sqrt(5.0 * a * a - 6.0 * b);
      for (double p : {(a + root) / 6.0, (a - root) / 6.0}) {
        const double u = 1.0 / p, q = p - a / 3.0;  // q = 1/(T − u)
        if (!(p > 0.0 && q > 0.0 && u >= t_min && u <= t_max)) continue;
        cable_end_m_ = planned_cable_end(u, u + 1.0 / q);
        const Trial trial = evaluate(u);
        if (strict(trial)) return walk_down(trial);
        cable_end_m_.reset();
      }
    }

    Trial prev = evaluate(std::max(0.3 * t_sign, t_min));
    if (strict(prev)) return walk_down(prev);
    // Scan upwards. The feasible set can be a window narrower than a scan step (a cancel near
    // the end of stage 1: the sign condition needs Ts above some value, the speed bound below a
    // value not much larger), so whenever one condition turns from failing to holding between
    // two scan points, its boundary is found by bisection and tried.
    const std::array<bool (StopRampBuilder::*)(const Trial&) const, 3> conditions = {
        &StopRampBuilder::sign_ok, &StopRampBuilder::bounds_ok, &StopRampBuilder::cable_ok};
    while (prev.duration_s < t_max) {
      const Trial next = evaluate(prev.duration_s * kScanRatio);
      if (strict(next)) return Choice{boundary(prev, next, is_strict), StopFit::kStrict};
      // A window needs every condition to hold at one end at least.
      bool window = true;
      for (const auto condition : conditions)
        window = window && ((this->*condition)(prev) || (this->*condition)(next));
      for (const auto condition : conditions) {
        if (window && !(this->*condition)(prev) && (this->*condition)(next)) {
          boundary(prev, next, [&](const Trial& t) { return (this->*condition)(t); });
        }
      }
      if (shortest_strict_) return Choice{*shortest_strict_, StopFit::kStrict};
      prev = next;
    }

    // No duration meets every condition. Relax the bounds (trolley speed, hoist speed, swing)
    // minimally: among the durations that keep the sign condition (and so never reverse), the
    // one with the smallest excess, refined by golden section between its neighbours.
    std::vector<Trial> tried = trials_;
    std::sort(tried.begin(), tried.end(),
              [](const Trial& a, const Trial& b) { return a.duration_s < b.duration_s; });
    const auto neighbours = [&](std::size_t i) {
      return std::pair{tried[i == 0 ? 0 : i - 1].duration_s,
                       tried[std::min(i + 1, tried.size() - 1)].duration_s};
    };
    std::optional<std::size_t> best;
    for (std::size_t i = 0; i < tried.size(); ++i) {
      if (tried[i].sign_ok() && (!best || excess(tried[i]) < excess(tried[*best]))) best = i;
    }
    if (best) {
      Trial chosen = tried[*best];
      const auto [lo, hi] = neighbours(*best);
      numeric::golden_section_minimize(
          [&](double ts) {
            const Trial trial = evaluate(ts);
            if (!trial.sign_ok()) return kInf;
            if (excess(trial) < excess(chosen)) chosen = trial;
            return excess(trial);
          },
          lo, hi, kFallbackSteps);
      if (shortest_strict_) return Choice{*shortest_strict_, StopFit::kStrict};
      return Choice{chosen, StopFit::kRelaxedBounds};
    }

    // Best effort: not even the sign condition can be met; the least violation of it.
    for (std::size_t i = 0; i < tried.size(); ++i) {
      if (tried[i].valid && (!best || tried[i].sign_margin > tried[*best].sign_margin)) best = i;
    }
    if (!best) return std::nullopt;
    Trial chosen = tried[*best];
    const auto [lo, hi] = neighbours(*best);
    numeric::golden_section_minimize(
        [&](double ts) {
          const Trial trial = evaluate(ts);
          if (!trial.valid) return kInf;
          if (trial.sign_margin > chosen.sign_margin) chosen = trial;
          return -trial.sign_margin;
        },
        lo, hi, kFallbackSteps);
    return Choice{chosen, StopFit::kBestEffort};
  }

  /// The final ramp for the chosen trial: C refined with the trajectory's finer panels, the
  /// trolley tables filled, the peaks recorded.
  StopRamp build(const Choice& choice) const {
    StopRamp out;
    out.start_ = s_;
    out.direction_ = d_;
    out.fit_ = choice.fit;
    out.duration_s_ = choice.trial.duration_s;
    out.shape_ = shape(choice.trial.duration_s);
    out.shape_.swing_free = choice.trial.swing_free;
    solve_free<kTrajectoryPanels>(out.shape_, nullptr);
    out.node_time_ = panel_edges<kTrajectoryPanels>(out.duration_s_, out.shape_.cable_duration_s);
    out.node_speed_[0] = s_.xd_mps;
    const auto accel = [&](double tau) { return out.shape_.trolley_accel(tau); };
    for (int p = 0; p < kTrajectoryPanels; ++p) {
      const double a = out.node_time_[p], b = out.node_time_[p + 1];
      const numeric::PanelIntegral gain = numeric::integrate_twice(accel, a, b);
      out.node_speed_[p + 1] = out.node_speed_[p] + gain.once;
      out.node_displacement_[p + 1] = out.node_displacement_[p] + out.node_speed_[p] * (b - a) + gain.twice;
    }
    out.stop_position_m_ = s_.x_m + out.node_displacement_.back();
    out.end_cable_m_ = out.shape_.cable_at(out.duration_s_).length_m;
    out.peak_swing_rad_ = choice.trial.peak_swing;
    out.peak_speed_mps_ = choice.trial.peak_speed;
    out.peak_hoist_speed_mps_ = choice.trial.peak_hoist;
    out.bound_excess_ = excess(choice.trial);
    out.evaluations_ = evaluations_;
    return out;
  }

  int evaluations() const { return evaluations_; }

 private:
  /// Bisection between `bad` (ok(bad) false) and `good` (ok(good) true), shorter first, to
  /// kBisectRelTol; returns the trial on the good side.
  template <typename Ok>
  Trial boundary(Trial bad, Trial good, Ok&& ok) {
    while (good.duration_s - bad.duration_s > kBisectRelTol * good.duration_s) {
      const Trial mid = evaluate(0.5 * (bad.duration_s + good.duration_s));
      (ok(mid) ? good : bad) = mid;
    }
    return good;
  }

  /// If the hoist follows a smoothstep L = Le + ΔL·S(u/T), S(σ) = 10σ³ − 15σ⁴ + 6σ⁵, that ends
  /// in u seconds (stage 3 of a plan, ramp duration T), its end Le; nothing otherwise.
  std::optional<double> planned_cable_end(double u, double ramp_s) const {
    if (!hoisting_) return std::nullopt;
    const double sigma = u / ramp_s;
    const double slope = 30.0 * sigma * sigma * (1.0 - sigma) * (1.0 - sigma);      // S'(σ)
    const double curve = 60.0 * sigma * (1.0 - 3.0 * sigma + 2.0 * sigma * sigma);  // S''(σ)
    if (!(slope > 1e-9)) return std::nullopt;
    const double delta = -s_.cabled_mps * ramp_s / slope;  // L̇ = −ΔL S'(σ)/T (u runs backwards)
    const double predicted_accel = delta * curve / (ramp_s * ramp_s);
    if (!(std::abs(predicted_accel - s_.cabledd_mps2) <=
          1e-6 * (std::abs(s_.cabledd_mps2) + std::abs(delta) / (ramp_s * ramp_s)))) {
      return std::nullopt;  // not a smoothstep
    }
    return s_.cable_m - delta * sigma * sigma * sigma * (10.0 - 15.0 * sigma + 6.0 * sigma * sigma);
  }

  /// How long the hoist takes to stop in a stop of duration ts: ts itself, unless coasting that
  /// long would overrun the hoist speed limit (the hoist still accelerating when the stop
  /// begins). Then the longest duration that keeps within it, but no shorter than
  /// 1.5 |L̇0| / kHoistStopDecelMps2; the hoist then waits at rest for the trolley.
  double hoist_stop_s(double ts) const {
    const double v0 = s_.cabled_mps, a0 = s_.cabledd_mps2, limit = limits_.hoist_speed_max_mps;
    if (!hoisting_ || cable_end_m_ || !(std::abs(v0) < limit)) return ts;
    if (coast_peak_speed(v0, a0, ts) <= limit) return ts;
    double ok = 1.5 * std::abs(v0) / kHoistStopDecelMps2, over = ts;
    if (ok >= ts || coast_peak_speed(v0, a0, ok) > limit) return std::min(ok, ts);
    for (int it = 0; it < 40 && over - ok > 1e-9 * ts; ++it) {
      const double mid = 0.5 * (ok + over);
      (coast_peak_speed(v0, a0, mid) <= limit ? ok : over) = mid;
    }
    return ok;
  }

  /// Peak |L̇| of the minimum-jerk hoist stop (the quartic) from (L̇0, L̈0) in t seconds:
  /// L̇(u) = v0 + a0 t u − (3 v0 + 2 a0 t) u² + (2 v0 + a0 t) u³, u ∈ [0, 1].
  static double coast_peak_speed(double v0, double a0, double t) {
    const double b = a0 * t;
    const auto v = [&](double u) { return v0 + u * (b - u * (3.0 * v0 + 2.0 * b - u * (2.0 * v0 + b))); };
    double peak = std::abs(v0);
    // v'(u) = b − 2 (3 v0 + 2 b) u + 3 (2 v0 + b) u²
    const double qa = 3.0 * (2.0 * v0 + b), qb = -2.0 * (3.0 * v0 + 2.0 * b), qc = b;
    if (std::abs(qa) < 1e-12 * (std::abs(qb) + std::abs(qc))) {
      if (qb != 0.0) peak = std::max(peak, std::abs(v(std::clamp(-qc / qb, 0.0, 1.0))));
      return peak;
    }
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc < 0.0) return peak;
    for (double u : {(-qb + std::sqrt(disc)) / (2.0 * qa), (-qb - std::sqrt(disc)) / (2.0 * qa)}) {
      if (u > 0.0 && u < 1.0) peak = std::max(peak, std::abs(v(u)));
    }
    return peak;
  }

  /// The swing (free coefficient at its constant-cable first guess) and hoist for duration ts.
  StopRamp::Shape shape(double ts) const {
    StopRamp::Shape sh;
    sh.duration_s = ts;
    sh.gravity_mps2 = g_;
    sh.swing_base = hermite(s_.theta_rad, s_.thetad_radps * ts, s_.thetadd_radps2 * ts * ts, 0.0);
    // ẋ(Ts) = ẋc + L θ̇c − g Ts ∫₀¹ Θ du, ∫H0 = 1/2, ∫H1 = 1/10, ∫H2 = 1/120, ∫u³(1 − u)³ = 1/140.
    const double base_integral =
        s_.theta_rad / 2.0 + s_.thetad_radps * ts / 10.0 + s_.thetadd_radps2 * ts * ts / 120.0;
    sh.swing_free = 140.0 * ((s_.xd_mps + s_.cable_m * s_.thetad_radps) / (g_ * ts) - base_integral);
    const double th = hoist_stop_s(ts);
    const double coast = s_.cable_m + s_.cabled_mps * th / 2.0 + s_.cabledd_mps2 * th * th / 12.0;
    const double end =
        hoisting_ ? std::clamp(cable_end_m_.value_or(coast), cable_lo_, cable_hi_) : s_.cable_m;
    sh.cable_duration_s = th;
    sh.cable = hermite(s_.cable_m, s_.cabled_mps * th, s_.cabledd_mps2 * th * th, end);
    return sh;
  }

  /// Newton on C for ẋ(Ts) = 0 with the exact model; ∂ẍ/∂C is integrated alongside ẍ.
  /// Writes the nodes and ẍ of the last pass (at the returned C) to `nodes` when given.
  template <int Panels>
  bool solve_free(StopRamp::Shape& sh, std::array<std::pair<double, double>, kSearchNodes>* nodes) const {
    const double ts = sh.duration_s, inv = 1.0 / ts;
    const auto edges = panel_edges<Panels>(ts, sh.cable_duration_s);
    const double scale = std::abs(s_.xd_mps) + s_.cable_m * std::abs(s_.thetad_radps) +
                         g_ * ts * (std::abs(s_.theta_rad) + std::abs(sh.swing_free) / 140.0) + 1e-12;
    bool refresh = false;  // the last step was at rounding level: one more pass for the nodes
    double speed = kInf;
    for (int it = 0; it < 12; ++it) {
      speed = s_.xd_mps;
      double slope = 0.0;
      int n = 0;
      for (int p = 0; p < Panels; ++p) {
        const double half = 0.5 * (edges[p + 1] - edges[p]);
        const auto taus = numeric::gauss_nodes(edges[p], edges[p + 1]);
        for (std::size_t i = 0; i < numeric::kGaussPoints; ++i) {
          const double tau = taus[i];
          const double u = tau * inv;
          const PolyValue b = poly_at(sh.swing_base, u), k = poly_at(kBump, u);
          const model::Cable cable = sh.cable_at(tau);
          const double theta = b.p + sh.swing_free * k.p;
          const double rate = (b.dp + sh.swing_free * k.dp) * inv;
          const double accel = (b.ddp + sh.swing_free * k.ddp) * inv * inv;
          const double sn = std::sin(theta), cs = std::cos(theta);
          const double num = cable.length_m * accel + 2.0 * cable.speed_mps * rate + g_ * sn;
          const double xdd = -num / cs;
          // ∂ẍ/∂C = −(L k'' + 2 L̇ k' + g cos θ k) / cos θ − num · sin θ · k / cos² θ
          const double dnum =
              cable.length_m * k.ddp * inv * inv + 2.0 * cable.speed_mps * k.dp * inv + g_ * cs * k.p;
          const double dxdd = -dnum / cs - num * sn * k.p / (cs * cs);
          speed += half * numeric::kGaussWeight[i] * xdd;
          slope += half * numeric::kGaussWeight[i] * dxdd;
          if (nodes && n < kSearchNodes) (*nodes)[n++] = {tau, xdd};
        }
      }
      if (!std::isfinite(speed) || !std::isfinite(slope)) return false;
      if (refresh || std::abs(speed) <= 1e-13 * scale) return true;
      if (slope == 0.0) return false;
      const double step = speed / slope;
      sh.swing_free -= step;
      if (std::abs(step) <= 1e-15 * std::abs(sh.swing_free)) {
        if (!nodes) return true;
        refresh = true;
      }
    }
    return std::abs(speed) <= 1e-9 * scale;
  }

  /// Evaluates one trial duration: solves C, then measures the sign condition and the peaks.
  Trial evaluate(double ts) {
    Trial trial = measure(ts);
    trials_.push_back(trial);
    if (strict(trial) && (!shortest_strict_ || ts < shortest_strict_->duration_s)) shortest_strict_ = trial;
    return trial;
  }

  Trial measure(double ts) {
    ++evaluations_;
    Trial trial;
    trial.duration_s = ts;
    StopRamp::Shape sh = shape(ts);
    std::array<std::pair<double, double>, kSearchNodes> nodes;
    if (!solve_free<kSearchPanels>(sh, &nodes)) return trial;
    trial.swing_free = sh.swing_free;

    // Samples (τ, d·ẍ) at τ = 0, the quadrature nodes and τ = Ts (where ẍ = 0 exactly).
    std::array<std::pair<double, double>, kSearchNodes + 2> samples;
    samples[0] = {0.0, d_ * sh.trolley_accel(0.0)};
    for (int i = 0; i < kSearchNodes; ++i) samples[i + 1] = {nodes[i].first, d_ * nodes[i].second};
    samples.back() = {ts, 0.0};

    // Swing, hoist and cable along the ramp; a swing near π/2 or a cable near 0 is invalid.
    trial.peak_swing = std::abs(s_.theta_rad);
    trial.peak_hoist = std::abs(s_.cabled_mps);
    trial.cable_min = std::min(s_.cable_m, sh.cable_at(ts).length_m);
    trial.cable_max = std::max(s_.cable_m, sh.cable_at(ts).length_m);
    std::size_t swing_at = 0, hoist_at = 0;
    for (std::size_t i = 1; i + 1 < samples.size(); ++i) {
      const double tau = samples[i].first;
      const double theta = std::abs(sh.swing(tau).theta_rad);
      const model::Cable c = sh.cable_at(tau);
      if (theta > trial.peak_swing) {
        trial.peak_swing = theta;
        swing_at = i;
      }
      if (std::abs(c.speed_mps) > trial.peak_hoist) {
        trial.peak_hoist = std::abs(c.speed_mps);
        hoist_at = i;
      }
      trial.cable_min = std::min(trial.cable_min, c.length_m);
      trial.cable_max = std::max(trial.cable_max, c.length_m);
    }
    if (!(trial.peak_swing < 1.5) || !(trial.cable_min > 0.0)) return trial;
    const auto around = [&](std::size_t i) { return std::pair{samples[i - 1].first, samples[i + 1].first}; };
    if (swing_at > 0) {
      const auto [lo, hi] = around(swing_at);
      const auto swing = [&](double tau) { return -std::abs(sh.swing(tau).theta_rad); };
      const double v = -numeric::golden_section_minimize(swing, lo, hi, kPeakSteps).value;
      trial.peak_swing = std::max(trial.peak_swing, v);
    }
    if (hoisting_ && hoist_at > 0) {
      const auto [lo, hi] = around(hoist_at);
      const auto hoist = [&](double tau) { return -std::abs(sh.cable_at(tau).speed_mps); };
      const double v = -numeric::golden_section_minimize(hoist, lo, hi, kPeakSteps).value;
      trial.peak_hoist = std::max(trial.peak_hoist, v);
    }
    trial.valid = true;

    // Sign condition. τ* is where d·ẍ first turns negative (0 if it starts negative). Before τ*
    // d·ẍ must not dip below zero; after it, d·ẍ must stay ≤ 0, measured as
    // r(τ) = −d·ẍ / ((τ − τ*)(Ts − τ)), finite where ẍ crosses zero at τ* and at Ts. A violation
    // is born as a tangency between samples, so every sampled local minimum (of d·ẍ before τ*,
    // of r after it) is refined by golden section. The margin is the smaller of the deepest dip
    // over max |ẍ| and min r over max r: ≥ 0 when the condition holds. A dip before τ* of less
    // than kDipTolerance · max |ẍ| below zero is not a sign change: a cancel at the instant the
    // plan's own ẍ touches zero (the middle of a stage 1 on the sign condition) starts with
    // ẍ(0) ≈ 0⁺, and the stop's jerk, which is not continuous, may take it a hair below zero.
    const auto dxdd = [&](double tau) { return d_ * sh.trolley_accel(tau); };
    const std::size_t last = samples.size() - 1;  // τ = Ts
    double accel_scale = 0.0;
    for (const auto& sample : samples) accel_scale = std::max(accel_scale, std::abs(sample.second));
    const double negligible = kDipTolerance * accel_scale;
    std::size_t first_negative = 0;
    while (first_negative < last && !(samples[first_negative].second < -negligible)) ++first_negative;
    if (first_negative == last) {
      trial.sign_margin = -1.0;  // never decelerates against the travel: cannot come to rest
      return trial;
    }
    double dip_margin = kInf;
    for (std::size_t i = 0; i + 1 < first_negative; ++i) {
      const bool below_left = i == 0 || samples[i].second <= samples[i - 1].second;
      if (below_left && samples[i].second <= samples[i + 1].second) {
        const double lo = samples[i == 0 ? 0 : i - 1].first, hi = samples[i + 1].first;
        const double dip =
            std::min(samples[i].second, numeric::golden_section_minimize(dxdd, lo, hi, kRefineSteps).value);
        dip_margin = std::min(dip_margin, (dip + negligible) / accel_scale);
      }
    }
    double tau_star = 0.0;
    if (first_negative > 0) {
      // Illinois regula falsi on [a, b] with d·ẍ(a) ≥ 0 > d·ẍ(b).
      double a = samples[first_negative - 1].first, fa = samples[first_negative - 1].second;
      double b = samples[first_negative].first, fb = samples[first_negative].second;
      int side = 0;
      for (int it = 0; it < 60 && b - a > 1e-13 * ts && fa > 0.0; ++it) {
        const double c = b - fb * (b - a) / (fb - fa);
        const double fc = dxdd(c);
        if (fc < 0.0) {
          b = c;
          fb = fc;
          if (side == -1) fa *= 0.5;
          side = -1;
        } else {
          a = c;
          fa = fc;
          if (side == 1) fb *= 0.5;
          side = 1;
        }
      }
      tau_star = fa > 0.0 ? b : a;  // fa ≤ 0: the sample at a is (negligibly below) zero
    }
    const double tau_lo = tau_star + 1e-9 * ts, tau_hi = ts * (1.0 - 1e-9);
    const auto ratio = [&](double tau) { return -dxdd(tau) / ((tau - tau_star) * (ts - tau)); };
    // At Ts: ẍ ≈ L θ'''(Ts) (Ts − τ), so r → −d L θ'''(Ts) / (Ts − τ*).
    Poly swing_poly = sh.swing_base;
    for (std::size_t k = 0; k < swing_poly.size(); ++k) swing_poly[k] += sh.swing_free * kBump[k];
    const double jerk_end = third_derivative_at_one(swing_poly) / (ts * ts * ts);
    const double r_end = -d_ * sh.cable_at(ts).length_m * jerk_end / (ts - tau_star);
    // r at the samples after τ*, with r_end in the place of τ = Ts.
    std::array<double, kSearchNodes + 2> r{};
    const std::size_t begin = std::max<std::size_t>(first_negative, 1);
    double r_min = r_end, r_max = r_end;
    for (std::size_t i = begin; i <= last; ++i) {
      const double tau = samples[i].first;
      r[i] = i == last ? r_end : (tau > tau_lo ? -samples[i].second / ((tau - tau_star) * (ts - tau)) : kInf);
      r_min = std::min(r_min, r[i]);
      if (std::isfinite(r[i])) r_max = std::max(r_max, r[i]);
    }
    for (std::size_t i = begin; i < last; ++i) {
      if (!std::isfinite(r[i])) continue;
      const bool below_left = i == begin || !(r[i - 1] < r[i]);
      if (below_left && r[i] <= r[i + 1]) {
        const double lo = std::max(i == begin ? tau_star : samples[i - 1].first, tau_lo);
        const double hi = std::min(samples[i + 1].first, tau_hi);
        if (hi > lo)
          r_min = std::min(r_min, numeric::golden_section_minimize(ratio, lo, hi, kRefineSteps).value);
      }
    }
    trial.sign_margin = std::min(dip_margin, r_max > 0.0 ? r_min / r_max : -1.0);

    // Peak speed: d·ẋ rises until τ*, then falls to zero.
    trial.peak_speed = std::abs(s_.xd_mps);
    if (tau_star > 0.0) {
      // ∫₀^τ* ẍ with panels as long as the search's, split at Th.
      const double th = sh.cable_duration_s;
      const double ends[] = {0.0, th > 0.0 && th < tau_star ? th : tau_star, tau_star};
      double gain = 0.0;
      for (int piece = 0; piece < 2; ++piece) {
        const double a = ends[piece], b = ends[piece + 1];
        if (!(b > a)) continue;
        const int panels = std::max(1, static_cast<int>(std::ceil(kSearchPanels * (b - a) / ts - 1e-9)));
        gain += numeric::integrate([&](double tau) { return sh.trolley_accel(tau); }, a, b, panels);
      }
      trial.peak_speed = std::max(trial.peak_speed, std::abs(s_.xd_mps + gain));
    }
    return trial;
  }

  StopStart s_;
  CraneLimits limits_;
  double d_;
  double g_;
  double cable_lo_ = 0.0, cable_hi_ = kInf;
  bool hoisting_ = false;
  int evaluations_ = 0;
  std::optional<double> cable_end_m_;     // Le when set; otherwise where the hoist coasts
  std::vector<Trial> trials_;             // every trial evaluated
  std::optional<Trial> shortest_strict_;  // the shortest strictly feasible of them
};

Expected<StopRamp> StopRamp::plan(const StopStart& start, const CraneLimits& limits) {
  if (!finite_start(start)) return Error{"bad_stop_start", "stop start has a non-finite value"};
  if (!(start.cable_m > 0.0)) {
    return Error{"bad_stop_start", "stop start cable must be > 0 m, got " + text::number(start.cable_m)};
  }
  if (!(std::abs(start.theta_rad) < std::numbers::pi / 2.0)) {
    return Error{"bad_stop_start",
                 "stop start swing must be within ±π/2 rad, got " + text::number(start.theta_rad)};
  }
  const double g = limits.gravity_mps2;
  const bool trolley_rest = std::abs(start.xd_mps) <= kRestSpeed && std::abs(start.theta_rad) <= kRestSwing &&
                            std::abs(start.thetad_radps) <= kRestSwing &&
                            std::abs(start.thetadd_radps2) <= kRestSwing;
  const bool hoist_rest =
      std::abs(start.cabled_mps) <= kRestSpeed && std::abs(start.cabledd_mps2) <= kRestSpeed;

  if (trolley_rest) {
    StopRamp out;
    out.start_ = start;
    out.stop_position_m_ = start.x_m;
    out.end_cable_m_ = start.cable_m;
    out.peak_swing_rad_ = std::abs(start.theta_rad);
    out.peak_speed_mps_ = std::abs(start.xd_mps);
    if (hoist_rest) return out;  // duration 0
    // Only the hoist moves: θ ≡ 0 and ẍ ≡ 0; bring the hoist to rest where it coasts.
    const double ts = std::max(1.5 * std::abs(start.cabled_mps) / kHoistStopDecelMps2, 0.1);
    const double coast = start.cable_m + start.cabled_mps * ts / 2.0 + start.cabledd_mps2 * ts * ts / 12.0;
    const double lo = std::max(limits.cable_min_m, 0.25 * start.cable_m);
    out.fit_ = StopFit::kStrict;
    out.duration_s_ = ts;
    out.node_time_ = panel_edges<kTrajectoryPanels>(ts, ts);
    out.shape_.duration_s = ts;
    out.shape_.gravity_mps2 = g;
    out.shape_.cable_duration_s = ts;
    out.shape_.cable = hermite(start.cable_m, start.cabled_mps * ts, start.cabledd_mps2 * ts * ts,
                               std::clamp(coast, lo, std::max(limits.cable_max_m, lo)));
    out.end_cable_m_ = out.shape_.cable_at(ts).length_m;
    for (int i = 0; i <= 64; ++i) {
      out.peak_hoist_speed_mps_ =
          std::max(out.peak_hoist_speed_mps_, std::abs(out.shape_.cable_at(ts * i / 64).speed_mps));
    }
    out.bound_excess_ = out.peak_hoist_speed_mps_ / limits.hoist_speed_max_mps;
    if (out.bound_excess_ > 1.0) out.fit_ = StopFit::kRelaxedBounds;
    return out;
  }

  // Direction: the sign of the speed. From (near) rest with a swinging payload either way may
  // be the one that catches it; the sign condition rejects the wrong one, so try both.
  std::vector<double> directions;
  if (std::abs(start.xd_mps) > kRestSpeed)
    directions = {start.xd_mps > 0.0 ? 1.0 : -1.0};
  else
    directions = {1.0, -1.0};
  std::optional<StopRamp> best;
  int evaluations = 0;
  const auto rank = [](StopFit f) { return static_cast<int>(f); };
  for (double d : directions) {
    StopRampBuilder builder(start, limits, d);
    const auto choice = builder.search();
    evaluations += builder.evaluations();
    if (!choice) continue;
    StopRamp ramp = builder.build(*choice);
    if (!best || rank(ramp.fit()) < rank(best->fit()) ||
        (ramp.fit() == best->fit() && ramp.duration_s() < best->duration_s())) {
      best = ramp;
    }
  }
  if (!best) {
    // No duration gave a solvable exact model (a swing driven to π/2 at every trial): unreachable
    // for starts within the swing limit; hold the start rather than fail.
    StopRamp out;
    out.start_ = start;
    out.fit_ = StopFit::kBestEffort;
    out.stop_position_m_ = start.x_m;
    out.end_cable_m_ = start.cable_m;
    out.evaluations_ = evaluations;
    return out;
  }
  best->evaluations_ = evaluations;
  return *best;
}

// ---- Evaluation ----------------------------------------------------------------------------------

TrajectorySample StopRamp::at(double tau) const {
  TrajectorySample out;
  if (!(duration_s_ > 0.0)) {
    out.time_s = 0.0;
    out.x_m = start_.x_m;
    out.cable_m = start_.cable_m;
    return out;
  }
  tau = std::clamp(tau, 0.0, duration_s_);
  out.time_s = tau;
  const model::Swing swing = shape_.swing(tau);
  const model::Cable cable = shape_.cable_at(tau);
  out.theta_rad = swing.theta_rad;
  out.thetad_radps = swing.rate_radps;
  out.thetadd_radps2 = swing.accel_radps2;
  out.cable_m = cable.length_m;
  out.cabled_mps = cable.speed_mps;
  out.cabledd_mps2 = cable.accel_mps2;
  out.xdd_mps2 = model::trolley_acceleration(swing, cable, shape_.gravity_mps2);
  const auto edge = std::upper_bound(node_time_.begin(), node_time_.end(), tau);
  const int p = std::clamp(static_cast<int>(edge - node_time_.begin()) - 1, 0, kTrajectoryPanels - 1);
  const double a = node_time_[p];
  numeric::PanelIntegral gain;
  if (tau > a) gain = numeric::integrate_twice([&](double s) { return shape_.trolley_accel(s); }, a, tau);
  out.xd_mps = node_speed_[p] + gain.once;
  out.x_m = start_.x_m + node_displacement_[p] + node_speed_[p] * (tau - a) + gain.twice;
  return out;
}

}  // namespace crane::plan
