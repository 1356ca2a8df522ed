#pragma once
// One acceleration ramp of the direct swing-constraint method: the trolley starts at rest and
// reaches its cruise speed while the swing follows
//
//     θ(τ) = −d · k · τ³ (T − τ)³,   τ ∈ [0, T],  d = ±1 the direction of travel,
//
// and the cable follows the quintic smoothstep from `cable_from_m` (τ = 0) to `cable_to_m`
// (τ = T). The trolley acceleration comes from the exact model (model/kinematics.h) and is
// integrated twice numerically (composite 8-point Gauss–Legendre, panel by panel), giving the
// trolley speed and the displacement from the ramp's start at any τ.
//
// Stage 1 of a plan is such a ramp run forwards; stage 3 is a ramp run backwards in time
// (see plan/trajectory.h). A ramp is an immutable value: cheap to copy, safe to share.

#include <array>
#include <vector>

#include "crane/model/kinematics.h"

namespace crane::plan {

/// The shape of one ramp. All values SI.
struct RampShape {
  double duration_s = 0.0;     ///< T: ramp duration
  double k = 0.0;              ///< swing amplitude coefficient k ≥ 0 [rad/s⁶]
  double direction = 1.0;      ///< d: +1 travel towards +x, −1 towards −x
  double cable_from_m = 1.0;   ///< cable length at τ = 0
  double cable_to_m = 1.0;     ///< cable length at τ = T
  double gravity_mps2 = 9.81;  ///< g

  /// |θ|max = k T⁶ / 64, reached at τ = T/2.
  double peak_swing_rad() const;
  /// Hoist speed peak |L̇|max = 15/8 · |ΔL| / T.
  double peak_hoist_speed_mps() const;
  model::Swing swing(double tau_s) const;
  model::Cable cable(double tau_s) const;
  /// ẍ(τ) from the exact model.
  double trolley_accel(double tau_s) const;
};

/// What the planner needs from a ramp without building it in full: the end speed and
/// displacement and how well the sign condition holds.
struct RampSummary {
  double end_speed_mps = 0.0;       ///< ẋ(T), signed
  double displacement_m = 0.0;      ///< x(T) − x(0), signed
  double sign_margin = 0.0;         ///< min over sampled τ of d·ẍ / ẍ_ref (> 0: condition holds)
};

/// Number of Gauss–Legendre panels the planner uses per ramp; tested to give a relative
/// error below 1e-9 in speed and displacement against a 100× finer integration.
inline constexpr int kPlanningPanels = 4;
/// Panels used by a full Ramp (used for sampled trajectories).
inline constexpr int kTrajectoryPanels = 32;

/// Integrates the ramp with `panels` panels and returns its summary. The sign margin is sampled
/// at the quadrature nodes only (cheap; good enough for the optimiser's screening).
RampSummary summarize_ramp(const RampShape& shape, int panels = kPlanningPanels);

/// The sign condition d·ẍ > 0 on (0, T) measured precisely: the minimum over τ of
/// d·ẍ(τ) / (6 k T² L̄ τ (T − τ)), found by dense sampling and golden-section refinement.
/// Dimensionless; for a constant cable it is g T² / (96 L) − 1/4 at τ = T/2.
double sign_margin(const RampShape& shape);

/// A fully integrated ramp that can be evaluated at any τ.
class Ramp {
 public:
  Ramp() = default;
  explicit Ramp(const RampShape& shape, int panels = kTrajectoryPanels);

  const RampShape& shape() const { return shape_; }
  double duration_s() const { return shape_.duration_s; }
  double end_speed_mps() const { return end_speed_; }
  double displacement_m() const { return end_displacement_; }

  /// Trolley state at local time τ (clamped to [0, T]): displacement from the ramp start [m],
  /// speed [m/s], acceleration [m/s²].
  struct Trolley {
    double displacement_m = 0.0;
    double speed_mps = 0.0;
    double accel_mps2 = 0.0;
  };
  Trolley trolley(double tau_s) const;

 private:
  RampShape shape_;
  double panel_s_ = 0.0;
  std::vector<double> node_speed_;         // ẋ at each panel start, size panels + 1
  std::vector<double> node_displacement_;  // x − x(0) at each panel start
  double end_speed_ = 0.0;
  double end_displacement_ = 0.0;
};

}  // namespace crane::plan
