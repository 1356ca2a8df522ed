#include "crane/control/closed_loop.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace crane::control {

ClosedLoopResult run_closed_loop(const plan::Trajectory& trajectory, const PdController& controller,
                                 const sim::CraneParams& crane, const ClosedLoopSettings& settings,
                                 const std::function<void(const ClosedLoopRecord&)>& log) {
  const auto& task = trajectory.task();
  sim::CraneState initial;
  initial.x_m = task.start_m;
  initial.cable_m = task.cable_start_m;
  sim::CraneSimulator simulator(crane, initial);

  constexpr double kDeg = 180.0 / std::numbers::pi;
  const double period = 1.0 / settings.control_rate_hz;
  const double end = trajectory.duration_s();
  const long ticks = std::lround(std::ceil((end + settings.settle_s) / period));
  ClosedLoopResult result;
  result.duration_s = end;
  double sum_sq = 0.0;
  long tracked = 0;
  for (long i = 0; i < ticks; ++i) {
    const double t = i * period;
    const auto ref = trajectory.at(t);
    const auto& state = simulator.state();
    const double force = controller.update(ref, state.x_m, state.xd_mps);
    if (t <= end) {
      const double e = ref.x_m - state.x_m;
      sum_sq += e * e;
      ++tracked;
    }
    if (log) log({t, ref, state, force});
    result.max_force_n = std::max(result.max_force_n, std::abs(force));
    simulator.advance(force, {ref.cable_m, ref.cabled_mps, ref.cabledd_mps2}, period, settings.sim_step_s);
    const auto& next = simulator.state();
    const double swing_deg = std::abs(next.theta_rad) * kDeg;
    result.max_swing_deg = std::max(result.max_swing_deg, swing_deg);
    result.max_speed_mps = std::max(result.max_speed_mps, std::abs(next.xd_mps));
    if (t + period >= end) result.residual_swing_deg = std::max(result.residual_swing_deg, swing_deg);
  }
  result.final_position_error_mm = std::abs(simulator.state().x_m - task.target_m) * 1e3;
  result.rms_tracking_error_mm = tracked > 0 ? std::sqrt(sum_sq / tracked) * 1e3 : 0.0;
  return result;
}

}  // namespace crane::control
