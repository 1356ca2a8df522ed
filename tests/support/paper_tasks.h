#pragma once
// The paper's two tasks as planner inputs, shared by the unit tests and the benchmarks.

#include "crane/plan/planner.h"

namespace crane::test {

struct PaperTask {
  plan::Task task;
  plan::CraneLimits limits;
  plan::PlannerSettings settings;
};

/// Experiment: 0 → 0.6 m, cable 0.4 m, Vmax 0.3 m/s, α = 5.
inline PaperTask experiment() {
  PaperTask p;
  p.task = {0.0, 0.6, 0.4, 0.4, 0.4};
  p.limits.trolley_speed_max_mps = 0.3;
  p.settings.alpha = 5.0;
  return p;
}

/// Simulation: 0 → 10 m, lifting 3 → 1.5 m in stage 1 and, mirrored, lowering back to 3 m in
/// stage 3; Vmax 1.5 m/s, α = 25.
inline PaperTask simulation() {
  PaperTask p;
  p.task = {0.0, 10.0, 3.0, 1.5, 3.0};
  p.limits.trolley_speed_max_mps = 1.5;
  p.limits.hoist_speed_max_mps = 2.0;
  p.settings.alpha = 25.0;
  return p;
}

}  // namespace crane::test
