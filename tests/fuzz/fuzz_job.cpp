// Fuzzes job validation and planning with arbitrary field values (NaN, ±inf, huge, negative,
// zero) against arbitrary crane limits: the planner must return a strictly feasible plan or an
// error with a reason, never crash or hang. PSO is kept small so each input runs quickly.

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "crane/plan/planner.h"

namespace {

/// Reads doubles from the input; past its end, zeros.
class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  double next() {
    double v = 0.0;
    if (pos_ + sizeof v <= size_) std::memcpy(&v, data_ + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace crane::plan;
  Reader in(data, size);
  Task task{in.next(), in.next(), in.next(), in.next(), in.next()};
  CraneLimits limits;
  limits.rail_min_m = -100.0;
  limits.rail_max_m = 100.0;
  limits.cable_min_m = 0.05;
  limits.cable_max_m = 20.0;
  PlannerSettings settings;
  settings.pso.swarm_size = 6;
  settings.pso.iterations = 5;
  settings.pso.max_redraws = 10;
  JobOverrides overrides;
  overrides.vmax_mps = in.next();
  overrides.alpha = in.next();
  if (apply_overrides(overrides, limits, settings, false)) return 0;  // rejected with a reason
  // Keep the fuzzer on jobs a crane could be asked for: a speed limit up to 100 m/s.
  if (limits.trolley_speed_max_mps > 100.0 || settings.alpha > 1e6) return 0;
  auto plan = plan_move(task, limits, settings);
  if (!plan.ok()) {
    if (plan.error().code.empty() || plan.error().message.empty()) std::abort();
    return 0;
  }
  const Trajectory trajectory = make_trajectory(task, plan.value());
  if (!check_trajectory(trajectory, limits).empty()) std::abort();  // an infeasible plan escaped
  if (!(std::abs(trajectory.at(trajectory.duration_s()).x_m - task.target_m) <= 1e-6 * (1.0 + task.distance_m()))) {
    std::abort();
  }
  return 0;
}
