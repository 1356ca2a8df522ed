#pragma once
// The constraint checker: every condition of the method (eqs. 5, 6, 8, 9, 10–12, cruise length)
// plus the crane's limits, checked on a built trajectory by dense evaluation. Each violation is
// returned by name with the offending value, so a person (or an MES) can see what went wrong.

#include <string>
#include <vector>

#include "crane/plan/task.h"
#include "crane/plan/trajectory.h"

namespace crane::plan {

struct Violation {
  std::string name;     ///< e.g. "speed_limit", "sign_condition_stage1", "boundary_position_end"
  double value = 0.0;   ///< the measured quantity
  double limit = 0.0;   ///< the bound it broke
  std::string message;  ///< one line for people
};

struct CheckSettings {
  int samples_per_stage = 400;       ///< dense evaluation points per stage
  double boundary_tolerance = 1e-9;  ///< for x, ẋ, ẍ, θ, θ̇, θ̈ at the stage joints
};

/// Returns every violated condition; an empty list means the trajectory is feasible. A tabulated
/// trajectory (another method's reference) is checked against the boundary positions and speeds
/// and the crane's limits only, at every millisecond.
std::vector<Violation> check_trajectory(const Trajectory& trajectory, const CraneLimits& limits,
                                        const CheckSettings& settings = {});

}  // namespace crane::plan
