#pragma once
// The direct swing-constraint planner: chooses the stage-1 duration T = tf1 and swing
// coefficient k0 (and, when the set-down cable differs from the travel cable, the stage-3
// duration T3 with its k3) minimising
//
//     F = Δt + α · |θ|max
//
// subject to every constraint of plan/constraints.h. Both searches work on the reduced problem —
// for each T the largest k0 the constraints allow, or the interior optimum in k0 if that is
// smaller — so the result lands on the active constraint (speed limit, sign condition, ...)
// instead of near it:
//   - `boundary` (the default) samples the reduced problem at 8 durations across the search box
//     and refines the best by Brent's method, or lands directly on the T where the bound on k0
//     passes to the sign condition when that kink is the minimum; for an asymmetric job, T3 is
//     where the stage-3 ramp swings as much as stage 1, or between there and its own shortest
//     feasible ramp. A few hundred evaluations. A result that fails its local check (a
//     neighbour is better) or samples that are not unimodal hand the job to:
//   - `pso`, the paper's particle swarm over (T, k0[, T3]) followed by the finishing step
//     (golden-section search on the reduced problem around the swarm's best).
// A returned plan has passed the dense constraint checker; otherwise the result says which
// constraint failed.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "crane/plan/constraints.h"
#include "crane/plan/pso.h"
#include "crane/plan/task.h"
#include "crane/plan/trajectory.h"
#include "crane/util/expected.h"

namespace crane::plan {

/// How plan_move searches (planner.method in the plant file); see the header comment.
enum class PlannerMethod {
  kBoundary,  ///< scan and refine the reduced problem on the constraint boundary (fast)
  kPso,       ///< the paper's PSO, then the finishing step
};

struct PlannerSettings {
  PlannerMethod method = PlannerMethod::kBoundary;
  double alpha = 5.0;  ///< weight of |θ|max in F [s/rad]
  /// Largest α a job may ask for [s/rad]: a huge α makes a move of minutes for a swing saving of
  /// micro-radians (planner.alpha_max in the plant file).
  double alpha_max = 1000.0;
  /// Longest move planned [s]: a travel that takes longer than this at the speed limit alone is
  /// refused before any search ("move_too_long"); a speed limit of 1e-300 m/s would otherwise
  /// send the optimiser through durations of 1e300 s. The planner service sets it to the plant's
  /// dispatcher.max_move_s.
  double max_duration_s = 1e6;
  PsoSettings pso;
  /// Search box for T (and T3) [s] and k0 [rad/s⁶]; left empty, it is derived from the task.
  std::optional<double> tf1_min_s, tf1_max_s, k0_max;
  /// Relative safety margin kept from the speed limit, the swing limit and the sign condition,
  /// so that a plan is strictly feasible and not just on the boundary.
  double strict_margin = 1e-6;
  bool finish = true;  ///< run the finishing step after PSO (method pso only)
  /// The planner service's plans computed at once (planner.workers; 0: one per processor core).
  /// Not used by plan_move itself.
  int workers = 0;
};

struct Plan {
  RampShape accel;             ///< stage 1 (T = tf1, k0)
  RampShape decel;             ///< stage 3 ramp (T3, k3); equal to `accel` for symmetric jobs
  double objective = 0.0;      ///< F
  double duration_s = 0.0;     ///< Δt
  double peak_swing_rad = 0.0; ///< |θ|max over both ramps
  double cruise_speed_mps = 0.0;  ///< |v|
  int evaluations = 0;         ///< objective evaluations of the whole search (and its fallback)
  /// F of the PSO result before finishing (method pso, or the boundary search's fallback);
  /// equal to `objective` when the boundary search alone planned the job.
  double pso_objective = 0.0;
  PlannerMethod method = PlannerMethod::kBoundary;  ///< the search that found the plan
};

/// Plans `task`. Errors: a task that fails validate_task (its code), "move_too_long" when the
/// travel at the speed limit alone exceeds settings.max_duration_s, "infeasible" with the
/// constraint that cannot be met (also when the search box holds no feasible candidate), or
/// "bad_bounds" when the search box is empty. The codes: idl/README.md, "Reason codes".
Expected<Plan> plan_move(const Task& task, const CraneLimits& limits,
                         const PlannerSettings& settings);

/// The objective and the feasibility verdict of one candidate, as the planner sees it.
/// Exposed so that tests (e.g. a brute-force grid search) judge candidates the same way.
struct Candidate {
  bool feasible = false;
  std::string violated;  ///< first constraint that failed, when infeasible
  double objective = 0.0;
  double duration_s = 0.0;
  double peak_swing_rad = 0.0;
  double cruise_speed_mps = 0.0;
  RampShape accel, decel;
};
/// Evaluates (T, k0[, T3]) for `task`. `precise` uses the refined sign margin instead of the
/// node-sampled one.
Candidate evaluate_candidate(const Task& task, const CraneLimits& limits, double alpha,
                             double strict_margin, double tf1_s, double k0,
                             std::optional<double> tf3_s, bool precise);

/// Per-job overrides of a plant's speed limit and planner settings.
struct JobOverrides {
  std::optional<double> vmax_mps;  ///< trolley speed limit for this job
  std::optional<double> alpha;     ///< weight of |θ|max
  std::optional<std::uint64_t> seed;
};
/// Applies `overrides` to `limits` and `settings`. A job speed limit that is not a finite
/// positive number, or (when `cap_at_crane_limit`) exceeds the crane's own limit, is refused
/// with code "bad_speed_limit"; a bad α with "bad_alpha".
std::optional<Error> apply_overrides(const JobOverrides& overrides, CraneLimits& limits,
                                     PlannerSettings& settings, bool cap_at_crane_limit);

/// Builds the trajectory of a plan.
Trajectory make_trajectory(const Task& task, const Plan& plan);

}  // namespace crane::plan
