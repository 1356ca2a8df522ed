#include "crane/plan/pso.h"

#include <algorithm>
#include <limits>
#include <random>

namespace crane::plan {
namespace {

struct Particle {
  std::vector<double> position, velocity, best;
  double best_value = std::numeric_limits<double>::infinity();
  double value = std::numeric_limits<double>::infinity();
};

}  // namespace

PsoResult run_pso(const PsoProblem& problem, const PsoSettings& settings) {
  const int dims = problem.dimensions;
  std::mt19937_64 rng(settings.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  PsoResult result;
  result.best_value = std::numeric_limits<double>::infinity();

  const auto draw_point = [&] {
    std::vector<double> u(dims);
    for (auto& x : u) x = unit(rng);
    if (problem.draw) return problem.draw(u);
    std::vector<double> p(dims);
    for (int d = 0; d < dims; ++d) p[d] = problem.lower[d] + u[d] * (problem.upper[d] - problem.lower[d]);
    return p;
  };
  const auto in_box = [&](const std::vector<double>& p) {
    for (int d = 0; d < dims; ++d) {
      if (!(p[d] >= problem.lower[d] && p[d] <= problem.upper[d])) return false;
    }
    return true;
  };
  const auto evaluate = [&](const std::vector<double>& p) -> std::optional<double> {
    if (!in_box(p)) return std::nullopt;
    ++result.evaluations;
    return problem.objective(p);
  };
  const auto consider_global = [&](const Particle& particle) {
    if (particle.best_value < result.best_value) {
      result.best_value = particle.best_value;
      result.best = particle.best;
      result.found = true;
    }
  };
  // Draws feasible replacement positions; false when none was found in max_redraws tries.
  const auto redraw = [&](Particle& particle) {
    for (int attempt = 0; attempt < settings.max_redraws; ++attempt) {
      auto p = draw_point();
      if (const auto value = evaluate(p)) {
        particle.position = std::move(p);
        particle.value = *value;
        std::fill(particle.velocity.begin(), particle.velocity.end(), 0.0);
        return true;
      }
    }
    return false;
  };

  std::vector<Particle> swarm(settings.swarm_size);
  for (auto& particle : swarm) {
    particle.velocity.assign(dims, 0.0);
    if (!redraw(particle)) continue;
    particle.best = particle.position;
    particle.best_value = particle.value;
    consider_global(particle);
  }
  if (!result.found) return result;

  std::vector<double> span(dims);
  for (int d = 0; d < dims; ++d) span[d] = problem.upper[d] - problem.lower[d];

  for (int it = 0; it < settings.iterations; ++it) {
    for (auto& particle : swarm) {
      if (particle.best.empty()) {  // never had a feasible point: try again
        if (redraw(particle)) {
          particle.best = particle.position;
          particle.best_value = particle.value;
          consider_global(particle);
        }
        continue;
      }
      std::vector<double> next(dims);
      for (int d = 0; d < dims; ++d) {
        const double r1 = unit(rng), r2 = unit(rng);
        double v = settings.inertia_w * particle.velocity[d] +
                   settings.c1 * r1 * (particle.best[d] - particle.position[d]) +
                   settings.c2 * r2 * (result.best[d] - particle.position[d]);
        v = std::clamp(v, -0.5 * span[d], 0.5 * span[d]);
        particle.velocity[d] = v;
        next[d] = particle.position[d] + v;
      }
      if (const auto value = evaluate(next)) {
        particle.position = std::move(next);
        particle.value = *value;
      } else if (!redraw(particle)) {
        continue;
      }
      if (particle.value < particle.best_value) {
        particle.best_value = particle.value;
        particle.best = particle.position;
        consider_global(particle);
      }
    }
  }
  return result;
}

}  // namespace crane::plan
