#pragma once
// The swing-free stop ramp: how a running move is brought to rest early (a cancel) without
// leaving the payload swinging (common/METHOD.md, "Stopping early").
//
// In:  the reference state at the instant the stop begins (StopStart) and the crane's limits.
// Out: a reference over τ ∈ [0, Ts], τ the time since the stop began, that continues the running
//      reference with x, ẋ, θ, θ̇, θ̈, L, L̇, L̈ all continuous at τ = 0 (so ẍ is continuous too,
//      by the exact model) and ends at rest: ẋ = ẍ = 0, θ = θ̇ = θ̈ = 0, L̇ = L̈ = 0 at τ = Ts.
// State: none. A StopRamp is an immutable value without heap storage, cheap to copy.
//
// Construction, with u = τ / Ts and H0, H1, H2 the quintic Hermite basis on [0, 1]:
//
//   swing   θs(τ) = θc H0(u) + θ̇c Ts H1(u) + θ̈c Ts² H2(u) + C · u³ (1 − u)³
//           a polynomial of degree 6 that meets the six boundary conditions whatever C is; the free
//           coefficient C is set so the trolley ends at rest, ẋ(Ts) = 0. Its first guess is the
//           constant-cable closed form ẋc + L θ̇c − g ∫θs = 0; Newton steps on the exact integral
//           (∂ẋ(Ts)/∂C is integrated alongside ẋ(Ts)) finish it to ~1e-13 relative.
//   hoist   L(τ) = L0 H0(v) + L̇0 Th H1(v) + L̈0 Th² H2(v) + Le (1 − H0(v)), v = τ / Th, and L = Le
//           for τ ≥ Th: the hoist is at rest by Ts. Le is where the hoist coasts, the minimum-jerk
//           stop with a free end, Le = L0 + L̇0 Th / 2 + L̈0 Th² / 12 (the profile is then a
//           quartic), clamped to [max(cable_min_m, L0 / 4), cable_max_m]; but when the start lies
//           on a plan's stage 3 (below), Le is the plan's own set-down cable. Th = Ts unless
//           coasting that long would overrun hoist_speed_max_mps (a cancel while the hoist still
//           accelerates): then the longest Th that keeps within it, not below
//           1.5 |L̇0| / kHoistStopDecelMps2.
//   trolley ẍ from the exact model (model/kinematics.h), 2·L̇·θ̇ term included, integrated twice
//           with the 8-point Gauss–Legendre panels of plan/ramp.h.
//
// Duration: the shortest Ts such that
//   - d·ẍ changes sign at most once on [0, Ts], from ≥ 0 to ≤ 0, d = sign(ẋc): when the stop
//     begins in an acceleration ramp ẍ(0) still points along the travel, so the speed may rise
//     briefly and then falls monotonically to zero. With ẋ(Ts) = 0 this also means the trolley
//     never reverses (d·ẋ ≥ 0 throughout). (A dip below zero of less than 1e-6 of max |ẍ| before
//     the deceleration does not count: see stop_ramp.cpp.)
//   - |ẋ| ≤ trolley_speed_max_mps, |θ| ≤ swing_limit_rad, |L̇| ≤ hoist_speed_max_mps and L within
//     [cable_min_m, cable_max_m] along the ramp.
// Search: a start that already decelerates (a cancel in stage 3) first tries the time its own
// swing polynomial has left (recovered from θ, θ̇, θ̈), which reproduces the rest of the plan;
// otherwise a scan from 0.3·√(24 L / g) in steps of 15 %, with bisection (to 1e-6 relative) at
// the first feasible step and at every condition that turns from failing to holding between two
// steps (the feasible durations can be a window narrower than a step: a cancel just before tf1).
// If a trial is feasible at once, the search walks down from it to the first infeasible one.
// Sampled conditions (sign, peaks) are refined by golden section around every sampled extremum.
//
// When no Ts meets all of these, the speed bounds are relaxed minimally rather than fail: the ramp
// is the Ts, among those that keep the sign condition (and so never reverse), with the smallest
// common excess over the trolley speed, hoist speed and swing bounds (fit() == kRelaxedBounds;
// e.g. a start at Vmax that still accelerates, or a swing already beyond the swing limit). If not
// even the sign condition can be met (states no plan produces, e.g. a payload swinging hard
// against the travel), the ramp with the least violation of it is returned (kBestEffort): it
// still ends at rest without swing, but the trolley may reverse.
//
// Cost: 25–35 trial durations of ~200 model evaluations each, about 0.15–0.25 ms per plan() on the
// development machine (up to ~0.8 ms when the bounds must be relaxed); at() costs 9 model
// evaluations. A start at (almost) zero trolley speed tries both directions and costs twice that.

#include <array>

#include "crane/plan/ramp.h"
#include "crane/plan/task.h"
#include "crane/plan/trajectory.h"
#include "crane/util/expected.h"

namespace crane::plan {

/// The reference state at the instant a stop begins (a cancel of a running move). SI units.
struct StopStart {
  double x_m = 0, xd_mps = 0;                                  ///< trolley position, speed
  double theta_rad = 0, thetad_radps = 0, thetadd_radps2 = 0;  ///< swing and its first two derivatives
  double cable_m = 1, cabled_mps = 0, cabledd_mps2 = 0;        ///< hoist
};

/// The stop start of a running reference (e.g. Trajectory::at(t) at the cancel time).
StopStart stop_start(const TrajectorySample& reference);

/// How completely a stop ramp meets the conditions (see the file comment).
enum class StopFit {
  kAtRest,         ///< the start was already at rest: duration 0, the reference stays put
  kStrict,         ///< every condition with the crane's own bounds
  kRelaxedBounds,  ///< sign condition kept; speed/hoist/swing bounds exceeded by bound_excess()
  kBestEffort,     ///< no duration meets the sign condition; the least violation is returned
};

/// Hoist deceleration a stop keeps to when it must stop the hoist early to respect the hoist speed
/// limit, and of a hoist-only stop [m/s²] (about 0.1 g; the crane has no hoist acceleration limit).
inline constexpr double kHoistStopDecelMps2 = 0.981;

class StopRamp {
 public:
  /// The shortest swing-free stop from `start`. Error (code "bad_stop_start") only for non-finite
  /// input, a cable <= 0 or |theta| >= pi/2. `limits` gives trolley_speed_max_mps (the bound the
  /// stop must respect), swing_limit_rad, cable_min/max_m, hoist_speed_max_mps, gravity_mps2.
  static Expected<StopRamp> plan(const StopStart& start, const CraneLimits& limits);

  /// Reference at tau seconds after the stop began, clamped to [0, duration]; time_s = tau. Fills
  /// every field of TrajectorySample (x, xd, xdd, theta, thetad, thetadd, cable, cabled, cabledd).
  TrajectorySample at(double tau_s) const;

  double duration_s() const { return duration_s_; }                      ///< Ts
  double stop_position_m() const { return stop_position_m_; }            ///< x(Ts)
  double peak_swing_rad() const { return peak_swing_rad_; }              ///< max |θ| on [0, Ts]
  double peak_speed_mps() const { return peak_speed_mps_; }              ///< max |ẋ| on [0, Ts]
  double peak_hoist_speed_mps() const { return peak_hoist_speed_mps_; }  ///< max |L̇| on [0, Ts]
  double end_cable_m() const { return end_cable_m_; }                    ///< Le = L(Ts)
  double hoist_stop_s() const { return shape_.cable_duration_s; }        ///< Th: hoist at rest from then on
  double direction() const { return direction_; }                        ///< d: +1 or −1
  StopFit fit() const { return fit_; }
  /// Largest ratio of peak speed, peak hoist speed or peak swing to its bound (≤ 1 when strict).
  double bound_excess() const { return bound_excess_; }
  /// Trial durations the search evaluated (for tests and benchmarks).
  int evaluations() const { return evaluations_; }
  const StopStart& start() const { return start_; }

  /// The polynomials and constants of one ramp (SI; public so that the planning helpers in the
  /// .cpp can build them; treat as read-only).
  struct Shape {
    double duration_s = 0.0;
    double gravity_mps2 = 9.81;
    std::array<double, 7> swing_base{};  ///< Θ(u) without the free term, lowest power first [rad]
    double swing_free = 0.0;             ///< C: coefficient of u³(1 − u)³ [rad]
    double cable_duration_s = 0.0;       ///< Th ≤ Ts: the hoist is at rest from Th on
    std::array<double, 7> cable{};       ///< Λ(v), v = τ / Th [m]
    model::Swing swing(double tau_s) const;
    model::Cable cable_at(double tau_s) const;
    double trolley_accel(double tau_s) const;  ///< ẍ from the exact model
  };

 private:
  StopStart start_;
  Shape shape_;
  StopFit fit_ = StopFit::kAtRest;
  double direction_ = 1.0;
  double duration_s_ = 0.0;
  double stop_position_m_ = 0.0;
  double peak_swing_rad_ = 0.0;
  double peak_speed_mps_ = 0.0;
  double peak_hoist_speed_mps_ = 0.0;
  double end_cable_m_ = 1.0;
  double bound_excess_ = 0.0;
  int evaluations_ = 0;
  std::array<double, kTrajectoryPanels + 1> node_time_{};          // panel edges (one at Th)
  std::array<double, kTrajectoryPanels + 1> node_speed_{};         // ẋ at each panel start
  std::array<double, kTrajectoryPanels + 1> node_displacement_{};  // x − xc at each panel start

  friend class StopRampBuilder;
};

}  // namespace crane::plan
