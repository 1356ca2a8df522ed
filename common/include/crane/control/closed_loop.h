#pragma once
// Offline closed loop: a controller tracking a trajectory on the simulated crane, faster than
// real time in one process. Used by `cranectl simulate` and by tests.

#include <functional>

#include "crane/control/pd_controller.h"
#include "crane/plan/trajectory.h"
#include "crane/sim/crane_dynamics.h"

namespace crane::control {

struct ClosedLoopSettings {
  double control_rate_hz = 1000.0;  ///< controller update rate (zero-order hold between)
  double sim_step_s = 2.5e-4;       ///< integrator step (≤ one control period)
  double settle_s = 5.0;            ///< time simulated after the planned end
};

struct ClosedLoopResult {
  double duration_s = 0.0;              ///< planned move duration
  double max_swing_deg = 0.0;           ///< max |θ| over the whole run
  double residual_swing_deg = 0.0;      ///< max |θ| in the settle window after the planned end
  double final_position_error_mm = 0.0; ///< |x − xtot| at the end of the settle window
  double max_speed_mps = 0.0;           ///< max |ẋ|
  double rms_tracking_error_mm = 0.0;   ///< RMS of x_ref − x over the planned move
  double max_force_n = 0.0;             ///< max |F|
};

/// One logged control tick.
struct ClosedLoopRecord {
  double time_s;
  plan::TrajectorySample ref;
  sim::CraneState state;
  double force_n;
};

ClosedLoopResult run_closed_loop(const plan::Trajectory& trajectory, const PdController& controller,
                                 const sim::CraneParams& crane, const ClosedLoopSettings& settings,
                                 const std::function<void(const ClosedLoopRecord&)>& log = {});

}  // namespace crane::control
