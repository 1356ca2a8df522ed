#pragma once
// Particle swarm optimisation as the paper describes it (eqs. 31–32):
//
//     v_id ← w·v_id + c1·r1·(p_id − x_id) + c2·r2·(p_gd − x_id),   x_id ← x_id + v_id
//
// with r1, r2 ~ U(0, 1). A particle that leaves the bounds or lands on an infeasible point is
// removed and a new one drawn in its place (Step 2 of the paper). Seeded: a run is reproducible.

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

namespace crane::plan {

struct PsoSettings {
  int swarm_size = 20;
  int iterations = 30;
  double inertia_w = 0.7;
  double c1 = 1.5;
  double c2 = 1.5;
  std::uint64_t seed = 1;
  int max_redraws = 40;  ///< draws tried to replace one infeasible particle before giving up
};

struct PsoProblem {
  int dimensions = 2;
  std::vector<double> lower;  ///< box bounds
  std::vector<double> upper;
  /// Objective at a point, or nullopt when the point is infeasible.
  std::function<std::optional<double>(const std::vector<double>&)> objective;
  /// Draws a fresh candidate from uniform numbers u ∈ [0, 1)^dimensions (lets the caller shape
  /// the draw to where feasible points are likely). Defaults to a uniform draw in the box.
  std::function<std::vector<double>(const std::vector<double>&)> draw;
};

struct PsoResult {
  bool found = false;
  std::vector<double> best;
  double best_value = 0.0;
  int evaluations = 0;
};

PsoResult run_pso(const PsoProblem& problem, const PsoSettings& settings);

}  // namespace crane::plan
