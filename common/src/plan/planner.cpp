#include "crane/plan/planner.h"

#include "crane/util/numeric.h"
#include "crane/util/text.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

namespace crane::plan {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

RampShape accel_shape(const Task& task, double gravity, double duration_s, double k) {
  return RampShape{duration_s, k, task.direction(), task.pendulum(task.cable_start_m), task.pendulum(task.cable_travel_m),
                   gravity};
}

RampShape decel_shape(const Task& task, double gravity, double duration_s, double k) {
  return RampShape{duration_s, k, task.direction(), task.pendulum(task.cable_end_m), task.pendulum(task.cable_travel_m),
                   gravity};
}

/// Small-angle estimate of the k that gives cruise speed |v| with a constant cable:
/// v = g k T⁷ / 140.
double k_for_speed_estimate(double speed_mps, double duration_s, double gravity) {
  return 140.0 * speed_mps / (gravity * std::pow(duration_s, 7));
}

/// Largest cruise speed the limits leave for ramps of duration T (small-angle): the speed limit,
/// and v·T ≤ distance for a non-negative cruise.
double speed_room(const Task& task, const CraneLimits& limits, double duration_s) {
  return std::min(limits.trolley_speed_max_mps, task.distance_m() / duration_s);
}

/// Finds k so that the ramp `shape` (its k ignored) reaches |v| = speed_mps, starting from
/// `guess` times the small-angle estimate. v is close to linear in k, so secant steps (the
/// first through k = 0) converge in a handful of integrations, fewer from a good guess.
std::pair<double, RampSummary> solve_k_for_speed(RampShape shape, double speed_mps, double guess) {
  shape.k = guess * k_for_speed_estimate(speed_mps, shape.duration_s, shape.gravity_mps2);
  RampSummary sum = summarize_ramp(shape);
  double k_prev = 0.0, f_prev = -speed_mps;  // v(0) = 0
  for (int it = 0; it < 30; ++it) {
    const double f = std::abs(sum.end_speed_mps) - speed_mps;
    if (std::abs(f) <= 1e-12 * speed_mps) break;
    double k_next = (f != f_prev) ? shape.k - f * (shape.k - k_prev) / (f - f_prev) : shape.k;
    if (!(k_next > 0.0) || !std::isfinite(k_next)) k_next = 0.5 * shape.k;
    k_prev = shape.k;
    f_prev = f;
    shape.k = k_next;
    sum = summarize_ramp(shape);
  }
  return {shape.k, sum};
}

/// One candidate evaluated with every constraint; see evaluate_candidate().
class Evaluator {
 public:
  Evaluator(const Task& task, const CraneLimits& limits, double alpha, double margin)
      : task_(task), limits_(limits), alpha_(alpha), margin_(margin) {}

  Candidate operator()(double tf1, double k0, std::optional<double> tf3, bool precise) const {
    return judge(measure(tf1, k0, tf3, precise));
  }

  /// Slack of the constraints that tighten smoothly as k0 grows — speed, swing, cruise —
  /// normalised (> 0: all satisfied); −inf when the durations themselves are not allowed.
  /// Over the speed limit it is the speed's slack alone (< 0 as the full one; the stage-3 ramp
  /// of an asymmetric job, solved for that speed, is then not needed).
  double motion_slack(double tf1, double k0, std::optional<double> tf3) const {
    const Metrics m = measure(tf1, k0, tf3, false, true);
    if (m.failed_early) return -kInf;
    double slack = 1.0 - margin_ - m.speed / limits_.trolley_speed_max_mps;
    if (m.over_speed) return slack;
    slack = std::min(slack, 1.0 - margin_ - m.peak_swing / limits_.swing_limit_rad);
    return std::min(slack, m.cruise_m / task_.distance_m());
  }

  /// Precise sign-condition slack over both ramps (> 0: satisfied).
  double sign_slack(double tf1, double k0, std::optional<double> tf3) const {
    const Metrics m = measure(tf1, k0, tf3, true);
    if (m.failed_early) return -kInf;
    return std::min(m.sign_a, m.sign_b) - margin_;
  }

  int evaluations() const { return evaluations_; }

 private:
  struct Metrics {
    Candidate c;
    bool failed_early = false;
    bool over_speed = false;  // measured no further than stage 1's speed
    double speed = 0.0, peak_swing = 0.0, cruise_m = 0.0;
    double sign_a = kInf, sign_b = kInf;
  };

  /// `stop_over_speed`: return once stage 1 is over the speed limit (Metrics::over_speed).
  Metrics measure(double tf1, double k0, std::optional<double> tf3, bool precise,
                  bool stop_over_speed = false) const {
    ++evaluations_;
    Metrics m;
    Candidate& c = m.c;
    const double g = limits_.gravity_mps2;
    c.accel = accel_shape(task_, g, tf1, k0);
    c.decel = c.accel;
    const auto early = [&](const char* why) {
      m.failed_early = true;
      c.violated = why;
      return m;
    };
    if (!(tf1 > 0.0) || !(k0 > 0.0) || (tf3 && !(*tf3 > 0.0))) return early("bounds");
    if (c.accel.peak_hoist_speed_mps() > limits_.hoist_speed_max_mps) return early("hoist_speed_limit");
    const RampSummary a = summarize_ramp(c.accel);
    m.speed = std::abs(a.end_speed_mps);
    if (!(m.speed > 0.0)) return early("no_motion");
    if (stop_over_speed && m.speed > limits_.trolley_speed_max_mps * (1.0 - margin_)) {
      m.over_speed = true;
      return m;
    }
    RampSummary b = a;
    if (tf3) {
      c.decel = decel_shape(task_, g, *tf3, 0.0);
      if (c.decel.peak_hoist_speed_mps() > limits_.hoist_speed_max_mps) return early("hoist_speed_limit");
      std::tie(c.decel.k, b) = solve_k_for_speed(c.decel, m.speed, k3_guess_);
      // The next candidate is most likely a neighbour: start it where this one ended.
      k3_guess_ = c.decel.k / k_for_speed_estimate(m.speed, *tf3, g);
    }
    m.peak_swing = std::max(c.accel.peak_swing_rad(), c.decel.peak_swing_rad());
    m.cruise_m = task_.distance_m() - std::abs(a.displacement_m) - std::abs(b.displacement_m);
    m.sign_a = precise ? sign_margin(c.accel) : a.sign_margin;
    if (tf3) m.sign_b = precise ? sign_margin(c.decel) : b.sign_margin;
    c.cruise_speed_mps = m.speed;
    c.peak_swing_rad = m.peak_swing;
    c.duration_s = c.accel.duration_s + c.decel.duration_s + std::max(0.0, m.cruise_m) / m.speed;
    c.objective = c.duration_s + alpha_ * m.peak_swing;
    return m;
  }

  Candidate judge(Metrics m) const {
    Candidate& c = m.c;
    if (m.failed_early) return c;
    if (m.speed > limits_.trolley_speed_max_mps * (1.0 - margin_)) c.violated = "speed_limit";
    else if (m.peak_swing > limits_.swing_limit_rad * (1.0 - margin_)) c.violated = "swing_limit";
    else if (m.cruise_m < 0.0) c.violated = "cruise_length";
    else if (!(m.sign_a > margin_)) c.violated = "sign_condition_stage1";
    else if (!(m.sign_b > margin_)) c.violated = "sign_condition_stage3";
    else c.feasible = true;
    return c;
  }

  Task task_;
  CraneLimits limits_;
  double alpha_;
  double margin_;
  mutable int evaluations_ = 0;
  mutable double k3_guess_ = 1.0;  // k3 / its small-angle estimate, last asymmetric candidate
};

/// The finishing step. For fixed ramp durations the constraints that bind as k0 grows (speed,
/// swing, cruise, sign) are monotone in k0, so the best k0 is either the largest feasible one —
/// found by a bracketing root search on the combined slack — or an interior minimum of F.
/// The durations are then improved by golden-section search on this reduced objective.
class Finisher {
 public:
  Finisher(const Evaluator& eval, const Task& task, const CraneLimits& limits)
      : eval_(eval), task_(task), limits_(limits) {}

  /// Which limit set k0 in the last best_for call.
  enum class Bound { kNone, kMotion, kSign, kInterior };

  /// Best k0 for the given durations and its candidate (infeasible if none).
  Candidate best_for(double tf1, std::optional<double> tf3) {
    ++inner_calls_;
    last_bound_ = Bound::kNone;
    const auto motion = [&](double k) { return eval_.motion_slack(tf1, k, tf3); };
    const auto sign = [&](double k) { return eval_.sign_slack(tf1, k, tf3); };
    // Largest k0 the speed, swing and cruise limits allow, then the sign condition on top.
    const double k_est = k_for_speed_estimate(speed_room(task_, limits_, tf1), tf1, limits_.gravity_mps2);
    double k_up = largest_feasible(motion, 1e-6 * k_est, k_est);
    if (!(k_up > 0.0)) return Candidate{};
    Candidate at_bound = eval_(tf1, k_up, tf3, true);
    if (!at_bound.feasible && at_bound.violated.rfind("sign_condition", 0) == 0) {
      const double k_motion = k_up;
      k_up = largest_feasible(sign, 1e-6 * k_motion, k_motion);
      if (!(k_up > 0.0)) return Candidate{};
      at_bound = eval_(tf1, k_up, tf3, true);
      if (!at_bound.feasible) return at_bound;
      last_bound_ = Bound::kSign;
    }
    if (!at_bound.feasible) return at_bound;
    if (last_bound_ == Bound::kNone) last_bound_ = Bound::kMotion;
    // If F still falls towards the bound, the bound is the optimum (F is convex in k0 here).
    // The probe's sign margin is the sampled one; whatever it leads to is judged precisely below.
    const Candidate inside = eval_(tf1, k_up * (1.0 - 1e-5), tf3, false);
    if (!inside.feasible || inside.objective >= at_bound.objective) return at_bound;
    const auto objective = [&](double k) {
      const Candidate c = eval_(tf1, k, tf3, false);
      return c.feasible ? c.objective : kInf;
    };
    const double k_best = numeric::golden_section_minimize_to(objective, 1e-6 * k_up, k_up, 1e-9).x;
    const Candidate c = eval_(tf1, k_best, tf3, true);
    if (!(c.feasible && c.objective < at_bound.objective)) return at_bound;
    last_bound_ = Bound::kInterior;
    return c;
  }

  Bound last_bound() const { return last_bound_; }
  const Evaluator& evaluator() const { return eval_; }

  /// The precise sign slack at the largest k0 the speed, swing and cruise limits allow (−∞ when
  /// none): where it crosses zero in T, the bound on k0 passes from those limits to the sign
  /// condition.
  double sign_slack_at_motion_bound(double tf1, std::optional<double> tf3) {
    const auto motion = [&](double k) { return eval_.motion_slack(tf1, k, tf3); };
    const double k_est = k_for_speed_estimate(speed_room(task_, limits_, tf1), tf1, limits_.gravity_mps2);
    const double k_up = largest_feasible(motion, 1e-6 * k_est, k_est);
    return k_up > 0.0 ? eval_.sign_slack(tf1, k_up, tf3) : -kInf;
  }

  int inner_calls() const { return inner_calls_; }

 private:
  Bound last_bound_ = Bound::kNone;

  /// For a slack decreasing in k: the largest k with slack(k) > 0, starting from a bracket
  /// guess [k_lo, k_hi] (widened upwards as needed). 0 when even k_lo fails. Illinois regula
  /// falsi, which keeps the returned end feasible; it stops when the bracket is 1e-12 of k wide
  /// or the feasible end's slack is below 1e-12 (the slacks are relative).
  template <typename Slack>
  static double largest_feasible(Slack&& slack, double k_lo, double k_hi) {
    double s_lo = slack(k_lo);
    if (!(s_lo > 0.0)) return 0.0;
    double s_hi = slack(k_hi);
    for (int i = 0; i < 60 && s_hi > 0.0; ++i) {
      k_lo = k_hi; s_lo = s_hi;
      k_hi *= 2.0;
      s_hi = slack(k_hi);
    }
    if (s_hi > 0.0) return k_hi;
    return numeric::regula_falsi_feasible(slack, k_lo, s_lo, k_hi, s_hi, 1e-12, 1e-12).x;
  }

  const Evaluator& eval_;
  Task task_;
  CraneLimits limits_;
  int inner_calls_ = 0;
};

struct SearchBox {
  double t_lo, t_hi, k_hi;
};

SearchBox search_box(const Task& task, const CraneLimits& limits, const PlannerSettings& settings) {
  const double g = limits.gravity_mps2;
  const double l_min = task.pendulum(std::min({task.cable_start_m, task.cable_travel_m, task.cable_end_m}));
  const double l_max = task.pendulum(std::max({task.cable_start_m, task.cable_travel_m, task.cable_end_m}));
  const double t_hoist = 1.875 *
                         std::max(std::abs(task.cable_travel_m - task.cable_start_m),
                                  std::abs(task.cable_travel_m - task.cable_end_m)) /
                         limits.hoist_speed_max_mps;
  const double t_sign = std::sqrt(24.0 * l_max / g);
  // Where F balances time against swing (small-angle, constant cable): T² = α·140·Vmax/(64 g)
  // when the speed limit binds, T³ = α·140·D/(64 g) when the cruise length does; the smaller
  // one is the regime the job is in.
  const double weight = settings.alpha * 140.0 / (64.0 * g);
  const double t_balance = std::min(std::sqrt(weight * limits.trolley_speed_max_mps),
                                    std::cbrt(weight * task.distance_m()));
  SearchBox box;
  box.t_lo = settings.tf1_min_s.value_or(0.3 * std::sqrt(24.0 * l_min / g));
  box.t_hi = settings.tf1_max_s.value_or(4.0 * std::max({t_sign, t_hoist, t_balance}));
  box.k_hi = settings.k0_max.value_or(64.0 * limits.swing_limit_rad / std::pow(box.t_lo, 6));
  return box;
}

Expected<Plan> plan_hoist_only(const Task& task, const CraneLimits& limits,
                               const PlannerSettings& settings) {
  Plan plan;
  const double lift = std::abs(task.cable_end_m - task.cable_start_m);
  const double duration = 1.875 * lift / limits.hoist_speed_max_mps * (1.0 + settings.strict_margin);
  const double from = task.pendulum(task.cable_start_m), to = task.pendulum(task.cable_end_m);
  plan.accel = RampShape{duration, 0.0, 1.0, from, to, limits.gravity_mps2};
  plan.decel = RampShape{0.0, 0.0, 1.0, to, to, limits.gravity_mps2};
  plan.duration_s = duration;
  plan.objective = duration;
  plan.pso_objective = duration;
  return plan;
}

/// Where stage3_for's searches start: what the previous call found (successive calls ask for
/// nearby stage-1 durations).
struct Stage3Hint {
  double crossing_ratio = 1.0;  ///< T3 / T where the two ramps swing alike
  double wall_s = 0.0;          ///< stage 3's shortest feasible T3 (0: not known)
};

/// For an asymmetric job and stage-1 duration t1: the best candidate over T3 (best_for(t1, T3)
/// for each T3), found where it usually is: at the shortest T3 whose ramp is feasible and swings
/// no more than stage 1. Past that T3 the swing term of F no longer falls, and the time grows;
/// before it, stage 3 sets the swing, and F usually falls with T3 — where it does not, the
/// search continues below (see the end). search_boundary checks the result's neighbours.
/// The crossing is bracketed, then narrowed by regula falsi (Illinois) on θ3 − θ1 where both
/// ends are feasible and by bisection where one end is not (the sign condition or the hoist).
Candidate stage3_for(Finisher& finisher, double t1, const SearchBox& box, Stage3Hint& hint) {
  const auto ok = [](const Candidate& c) {
    return c.feasible && c.decel.peak_swing_rad() <= c.accel.peak_swing_rad();
  };
  const auto excess = [](const Candidate& c) { return c.decel.peak_swing_rad() - c.accel.peak_swing_rad(); };
  const auto in_box = [&](double t) { return std::clamp(t, box.t_lo, box.t_hi); };
  // Bracket: 1e-3 either side of where the last search ended, widened eightfold as needed.
  const double guess = t1 * hint.crossing_ratio;
  double width = 1e-3;
  double b = in_box(guess * (1.0 + width));
  Candidate cb = finisher.best_for(t1, b);
  if (!ok(cb) && b < box.t_hi) {
    Candidate longest = finisher.best_for(t1, box.t_hi);
    if (!ok(longest)) return longest;  // no T3 will do (stage 1 itself fails, mostly)
  }
  for (int i = 0; i < 40 && !ok(cb) && b < box.t_hi; ++i) {
    width *= 8.0;
    b = in_box(guess * (1.0 + width));
    cb = finisher.best_for(t1, b);
  }
  if (!ok(cb)) return cb;
  width = 1e-3;
  double a = in_box(std::min(b, guess) / (1.0 + width));
  Candidate ca = finisher.best_for(t1, a);
  for (int i = 0; i < 40 && ok(ca); ++i) {
    if (a <= box.t_lo) {
      hint.crossing_ratio = a / t1;
      return ca;
    }
    b = a;
    cb = ca;
    width *= 8.0;
    a = in_box(guess / (1.0 + width));
    ca = finisher.best_for(t1, a);
  }
  int side = 0;
  double ea = excess(ca), eb = excess(cb);
  for (int it = 0; it < 100 && b - a > 1e-7 * b; ++it) {
    double x = 0.5 * (a + b);
    if (ca.feasible && eb < ea) {
      x = b - eb * (b - a) / (eb - ea);
      if (!(x > a && x < b)) x = 0.5 * (a + b);
    }
    const Candidate cx = finisher.best_for(t1, x);
    if (ok(cx)) {
      b = x;
      cb = cx;
      eb = excess(cx);
      if (side == 1) ea *= 0.5;
      side = 1;
      if (-eb <= 1e-12 * cx.accel.peak_swing_rad()) break;  // on the crossing
    } else {
      a = x;
      ca = cx;
      ea = excess(cx);
      if (side == -1) eb *= 0.5;
      side = -1;
    }
  }
  // Before the crossing stage 3 sets the swing, and with a light α F may rise towards the
  // crossing instead of falling: then the best T3 lies below it, down to stage 3's own shortest
  // feasible ramp (Brent's method; +∞ below that wall).
  hint.crossing_ratio = b / t1;
  // One candidate just below, with the crossing's k0 (the speed limit's k0 does not depend on
  // T3; where k0 does, the result's local check still has the last word).
  const Candidate before = finisher.evaluator()(t1, cb.accel.k, b * (1.0 - 1e-4), false);
  if (!(before.feasible && before.objective < cb.objective)) return cb;
  // Stage 3's shortest feasible ramp: regula falsi (Illinois) on the precise sign slack at the
  // crossing's k0, bisection where the hoist's limit leaves no slack to interpolate.
  const double k1 = cb.accel.k;
  const auto wall_slack = [&](double t3) { return finisher.evaluator().sign_slack(t1, k1, t3); };
  double lo = a, hi = b;
  if (hint.wall_s > 0.0 && hint.wall_s * (1.0 + 1e-4) < b) {  // near the last wall: it moves little
    lo = hint.wall_s * (1.0 - 1e-4);
    hi = hint.wall_s * (1.0 + 1e-4);
  }
  double s_lo = wall_slack(lo), s_hi = wall_slack(hi);
  if (hi < b && !(s_hi > 0.0)) {
    lo = hi;
    s_lo = s_hi;
    hi = b;
    s_hi = wall_slack(hi);
  }
  width = 1e-3;
  for (int i = 0; i < 40 && s_lo > 0.0 && lo > box.t_lo; ++i) {
    width *= 8.0;
    hi = lo;
    s_hi = s_lo;
    lo = in_box(hi / (1.0 + width));
    s_lo = wall_slack(lo);
  }
  double wall = s_lo > 0.0 ? lo : hi;
  if (!(s_lo > 0.0) && s_hi > 0.0) {
    wall = numeric::regula_falsi_feasible(wall_slack, lo, s_lo, hi, s_hi, 1e-7, 1e-9).x;
  }
  hint.wall_s = wall;
  const auto objective = [&](double t3) {
    const Candidate c = finisher.best_for(t1, t3);
    return c.feasible ? c.objective : kInf;
  };
  // At the wall when F rises from it, else Brent's method between the wall and the crossing.
  Candidate below = finisher.best_for(t1, wall);
  double t3 = wall;
  if (!below.feasible || objective(wall * (1.0 + 1e-4)) < below.objective) {
    t3 = numeric::brent_minimize_to(objective, wall, b, 1e-6).x;
    below = finisher.best_for(t1, t3);
  }
  return below.feasible && below.objective < cb.objective ? below : cb;
}

/// The smallest T in [lo, hi] at which the largest k0 the speed, swing and cruise limits allow
/// also meets the sign condition (a T a little above the crossing, within rel_tol · T), for a
/// symmetric job whose sign slack there is < 0 at lo and > 0 at hi; regula falsi (Illinois) on
/// that slack. Returns hi when the slack does not change sign.
double sign_switch(Finisher& finisher, double lo, double hi, double rel_tol) {
  const auto slack = [&](double t) { return finisher.sign_slack_at_motion_bound(t, std::nullopt); };
  const double s_lo = slack(lo), s_hi = slack(hi);
  if (!(s_hi > 0.0) || s_lo > 0.0) return hi;
  return numeric::regula_falsi_feasible(slack, lo, s_lo, hi, s_hi, rel_tol, 1e-9).x;  // relative slack
}

/// What a search found: the best candidate and F before any finishing step.
struct Found {
  Candidate best;
  double unfinished_objective = 0.0;
  PlannerMethod method = PlannerMethod::kBoundary;
};

/// The paper's PSO over (T, k0) or (T, k0, T3), then (settings.finish) the finishing step:
/// golden-section search on the reduced problem around the swarm's best.
Expected<Found> search_pso(const Evaluator& eval, const Task& task, const CraneLimits& limits,
                           const PlannerSettings& settings, const SearchBox& box) {
  const bool symmetric = task.symmetric();
  const double g = limits.gravity_mps2;
  std::map<std::string, int> rejected;
  PsoProblem problem;
  problem.dimensions = symmetric ? 2 : 3;
  problem.lower = {box.t_lo, 0.0};
  problem.upper = {box.t_hi, box.k_hi};
  if (!symmetric) {
    problem.lower.push_back(box.t_lo);
    problem.upper.push_back(box.t_hi);
  }
  problem.objective = [&](const std::vector<double>& p) -> std::optional<double> {
    const auto c = eval(p[0], p[1], symmetric ? std::nullopt : std::optional(p[2]), false);
    if (!c.feasible) {
      ++rejected[c.violated];
      return std::nullopt;
    }
    return c.objective;
  };
  // Draw k0 where the limits leave room: k0 = u · k(v, T), the small-angle k that reaches the
  // largest admissible speed v. Keeps re-drawn particles mostly feasible across the range of T.
  problem.draw = [&](const std::vector<double>& u) {
    std::vector<double> p(u.size());
    p[0] = box.t_lo + u[0] * (box.t_hi - box.t_lo);
    p[1] = u[1] * std::min(box.k_hi, 1.2 * k_for_speed_estimate(speed_room(task, limits, p[0]), p[0], g));
    if (!symmetric) p[2] = box.t_lo + u[2] * (box.t_hi - box.t_lo);
    return p;
  };
  const PsoResult pso = run_pso(problem, settings.pso);
  if (!pso.found) {
    std::string worst = "none";
    int count = -1;
    for (const auto& [name, n] : rejected) {
      if (n > count) { worst = name; count = n; }
    }
    return Error{"infeasible", "no feasible plan in the search box (tf1 in [" + text::number(box.t_lo) +
                                   ", " + text::number(box.t_hi) + "] s): most candidates violate " + worst};
  }
  const std::optional<double> pso_t3 = symmetric ? std::nullopt : std::optional(pso.best[2]);
  Found found{eval(pso.best[0], pso.best[1], pso_t3, true), pso.best_value, PlannerMethod::kPso};

  if (settings.finish) {
    Finisher finisher(eval, task, limits);
    const auto reduced = [&](double t1, std::optional<double> t3) {
      const Candidate c = finisher.best_for(t1, t3);
      return c.feasible ? c.objective : kInf;
    };
    // Symmetric: one golden-section search over T. Asymmetric: nested searches, T3 inside T,
    // because F holds max(|θ1|, |θ3|) and a coordinate-wise search stalls on its kink.
    double t1 = pso.best[0];
    std::optional<double> t3 = pso_t3;
    const auto clamp_box = [&](double t, double f) {
      return std::pair{std::max(box.t_lo, t * (1.0 - f)), std::min(box.t_hi, t * (1.0 + f))};
    };
    if (symmetric) {
      const auto [lo, hi] = clamp_box(t1, 0.25);
      const auto along_t = [&](double t) { return reduced(t, std::nullopt); };
      t1 = numeric::golden_section_minimize_to(along_t, lo, hi, 1e-6).x;
    } else {
      const auto best_t3 = [&](double t) {
        const auto [lo, hi] = clamp_box(*pso_t3, 0.5);
        return numeric::golden_section_minimize_to([&](double u) { return reduced(t, u); }, lo, hi, 1e-5);
      };
      const auto [lo, hi] = clamp_box(t1, 0.5);
      t1 = numeric::golden_section_minimize_to([&](double t) { return best_t3(t).value; }, lo, hi, 1e-6).x;
      t3 = best_t3(t1).x;
    }
    const Candidate finished = finisher.best_for(t1, t3);
    if (finished.feasible && (!found.best.feasible || finished.objective < found.best.objective)) {
      found.best = finished;
    }
  }
  return found;
}

/// The boundary search: the reduced problem R(T) = F(T, best k0 for T) (Finisher::best_for)
/// sampled at kScanPoints durations spaced evenly in log T across the box (an asymmetric job's
/// samples with T3 = T), then, between the best sample's neighbours, either the kink where the
/// sign condition takes over the bound on k0 (sign_switch) or Brent's method. For an asymmetric
/// job R(T) then takes, for each T, the T3 of stage3_for. nullopt when the structure this
/// relies on does not hold — no feasible sample, samples that are not unimodal, or a result one
/// of whose neighbours is better — and the caller then runs the PSO.
std::optional<Found> search_boundary(const Evaluator& eval, const Task& task, const CraneLimits& limits,
                                     const SearchBox& box) {
  constexpr int kScanPoints = 8;
  constexpr double kTolerance = 1e-5;  // relative width of the final bracket in T
  const bool symmetric = task.symmetric();
  Finisher finisher(eval, task, limits);
  Stage3Hint hint;
  // While scanning, the samples only choose the bracket: an asymmetric job's take T3 = T.
  bool scanning = true;
  const auto at = [&](double t1) -> Candidate {
    if (symmetric) return finisher.best_for(t1, std::nullopt);
    if (scanning) return finisher.best_for(t1, t1);
    return stage3_for(finisher, t1, box, hint);
  };
  const auto value = [](const Candidate& c) { return c.feasible ? c.objective : kInf; };

  using Bound = Finisher::Bound;
  std::array<double, kScanPoints> t{}, f{};
  std::array<Bound, kScanPoints> bound{};
  int best = -1;
  for (int i = 0; i < kScanPoints; ++i) {
    t[i] = box.t_lo * std::pow(box.t_hi / box.t_lo, static_cast<double>(i) / (kScanPoints - 1));
    f[i] = value(at(t[i]));
    bound[i] = finisher.last_bound();
    if (f[i] < kInf && (best < 0 || f[i] < f[best])) best = i;
  }
  if (best < 0) return std::nullopt;
  // Unimodal: falling (or infeasible) up to the best sample, rising (or infeasible) after it.
  for (int i = 1; i <= best; ++i) {
    if (f[i - 1] < kInf && f[i] > f[i - 1]) return std::nullopt;
  }
  for (int i = best + 1; i < kScanPoints; ++i) {
    if (f[i] < kInf && f[i] < f[i - 1]) return std::nullopt;
  }
  scanning = false;
  double lo = t[std::max(best - 1, 0)];
  const double hi = t[std::min(best + 1, kScanPoints - 1)];
  const auto objective = [&](double t1) { return value(at(t1)); };
  // Local check: neither neighbour at a few times the tolerance is better.
  const auto is_local_minimum = [&](double t_best, double f_best) {
    for (const double step : {4.0 * kTolerance, -4.0 * kTolerance}) {
      const double neighbour = std::clamp(t_best * (1.0 + step), box.t_lo, box.t_hi);
      if (value(at(neighbour)) < f_best * (1.0 - 1e-9)) return false;
    }
    return true;
  };
  Found found;
  // Where the bound on k0 passes from the speed, swing and cruise limits to the sign condition
  // between the best sample and a neighbour, R(T) has a kink that is often the minimum (the
  // paper's experiment): find that T by regula falsi and take it if it is a local minimum.
  if (symmetric) {
    int a = -1;
    if (bound[best] == Bound::kMotion && best > 0 && bound[best - 1] != Bound::kMotion) a = best - 1;
    if (bound[best] == Bound::kSign && best + 1 < kScanPoints && bound[best + 1] == Bound::kMotion) a = best;
    if (a >= 0) {
      const double t_wall = sign_switch(finisher, t[a], t[a + 1], kTolerance);
      found.best = at(t_wall);
      if (found.best.feasible && found.best.objective <= f[best] &&
          is_local_minimum(t_wall, found.best.objective)) {
        found.unfinished_objective = found.best.objective;
        return found;
      }
      if (a == best - 1) lo = std::max(lo, t_wall);  // R falls to the right of the kink
    }
  }
  const double t_best = numeric::brent_minimize_to(objective, lo, hi, kTolerance).x;
  found.best = at(t_best);
  if (!found.best.feasible) return std::nullopt;
  if (!is_local_minimum(t_best, found.best.objective)) return std::nullopt;
  if (!symmetric) {
    const double t1 = found.best.accel.duration_s, t3 = found.best.decel.duration_s;
    for (const double step : {-4.0 * kTolerance, 4.0 * kTolerance}) {
      const double neighbour = std::clamp(t3 * (1.0 + step), box.t_lo, box.t_hi);
      if (value(finisher.best_for(t1, neighbour)) < found.best.objective * (1.0 - 1e-9)) return std::nullopt;
    }
  }
  found.unfinished_objective = found.best.objective;
  return found;
}

}  // namespace

Candidate evaluate_candidate(const Task& task, const CraneLimits& limits, double alpha,
                             double strict_margin, double tf1_s, double k0,
                             std::optional<double> tf3_s, bool precise) {
  return Evaluator(task, limits, alpha, strict_margin)(tf1_s, k0, tf3_s, precise);
}

std::optional<Error> apply_overrides(const JobOverrides& overrides, CraneLimits& limits,
                                     PlannerSettings& settings, bool cap_at_crane_limit) {
  if (overrides.vmax_mps) {
    const double v = *overrides.vmax_mps;
    if (!std::isfinite(v) || !(v > 0.0)) {
      return Error{"bad_speed_limit",
                   "job speed limit must be a finite number > 0 m/s, got " + text::number(v)};
    }
    if (cap_at_crane_limit && v > limits.trolley_speed_max_mps) {
      return Error{"bad_speed_limit", "job speed limit " + text::number(v) +
                                          " m/s exceeds the crane's limit " +
                                          text::number(limits.trolley_speed_max_mps) + " m/s"};
    }
    limits.trolley_speed_max_mps = v;
  }
  if (overrides.alpha) {
    if (!std::isfinite(*overrides.alpha) || !(*overrides.alpha > 0.0)) {
      return Error{"bad_alpha", "alpha must be a finite number > 0, got " + text::number(*overrides.alpha)};
    }
    if (*overrides.alpha > settings.alpha_max) {
      return Error{"bad_alpha", "alpha " + text::number(*overrides.alpha) +
                                    " s/rad exceeds the plant's planner.alpha_max " +
                                    text::number(settings.alpha_max) + " s/rad"};
    }
    settings.alpha = *overrides.alpha;
  }
  if (overrides.seed) settings.pso.seed = *overrides.seed;
  return std::nullopt;
}

Trajectory make_trajectory(const Task& task, const Plan& plan) {
  if (!task.travels()) {
    return Trajectory::hoist_only(task, plan.accel.duration_s, plan.accel.gravity_mps2);
  }
  return Trajectory(task, plan.accel, plan.decel);
}

Expected<Plan> plan_move(const Task& task, const CraneLimits& limits,
                         const PlannerSettings& settings) {
  if (auto error = validate_task(task, limits)) return *error;
  if (!(settings.alpha > 0.0) || !std::isfinite(settings.alpha)) {
    return Error{"bad_alpha", "alpha must be a finite number > 0, got " + text::number(settings.alpha)};
  }
  if (!task.travels()) return plan_hoist_only(task, limits, settings);
  if (const double at_speed_s = task.distance_m() / limits.trolley_speed_max_mps; !(at_speed_s <= settings.max_duration_s)) {
    return Error{"move_too_long", "the travel of " + text::number(task.distance_m()) + " m takes " +
                                      text::number(at_speed_s) +
                                      " s at the speed limit alone, more than the " +
                                      text::number(settings.max_duration_s) + " s a move may last"};
  }

  const Evaluator eval(task, limits, settings.alpha, settings.strict_margin);
  const SearchBox box = search_box(task, limits, settings);
  if (!(box.t_lo > 0.0 && box.t_hi > box.t_lo && box.k_hi > 0.0)) {
    return Error{"bad_bounds", "planner search box is empty: tf1 in [" + text::number(box.t_lo) + ", " +
                                   text::number(box.t_hi) + "] s, k0 up to " + text::number(box.k_hi)};
  }
  std::optional<Found> found;
  if (settings.method == PlannerMethod::kBoundary) found = search_boundary(eval, task, limits, box);
  if (!found) {
    auto swarm = search_pso(eval, task, limits, settings, box);
    if (!swarm) return swarm.error();
    found = swarm.value();
  }
  const Candidate& best = found->best;
  if (!best.feasible) {
    return Error{"infeasible", "best candidate violates " + best.violated};
  }

  Plan plan;
  plan.accel = best.accel;
  plan.decel = best.decel;
  plan.objective = best.objective;
  plan.duration_s = best.duration_s;
  plan.peak_swing_rad = best.peak_swing_rad;
  plan.cruise_speed_mps = best.cruise_speed_mps;
  plan.evaluations = eval.evaluations();
  plan.pso_objective = found->unfinished_objective;
  plan.method = found->method;

  // Final word: the dense checker on the built trajectory (200 samples per stage on top of the
  // precise sign margins; tests run it at the default density).
  CheckSettings check;
  check.samples_per_stage = 200;
  const auto violations = check_trajectory(make_trajectory(task, plan), limits, check);
  if (!violations.empty()) {
    return Error{"infeasible", "planned trajectory fails " + violations.front().name + ": " +
                                   violations.front().message};
  }
  return plan;
}

}  // namespace crane::plan
