#pragma once
// Baseline reference trajectories to compare the direct swing-constraint plan against: a plain
// trapezoidal speed profile and that trapezoid input-shaped (ZV, ZVD, EI).
//
// What goes in: the task, the direct plan's trajectory (its hoist profile is reused, so every
// method lifts and lowers exactly like the direct plan) and a BaselineSpec.
// What comes out: a tabulated Trajectory (plan/trajectory.h) sampled every ≤ sample_dt_s from
// t = 0 to the end of the move:
//
//   trolley   trapezoid from task.start_m to task.target_m: accelerate at accel_mps2 to
//             vmax_mps, cruise, decelerate at accel_mps2 (a triangle when the travel is too short
//             to reach vmax_mps). Shaped methods convolve position, speed and acceleration with
//             the shaper's impulses (positive amplitudes summing to 1, so the speed stays
//             ≤ vmax_mps and |ẍ| ≤ accel_mps2). No travel (!task.travels()): the trolley stays put.
//   cable     the direct plan's stage-1 cable on [0, direct.tf1_s()], then task.cable_travel_m,
//             then the direct plan's stage-3 cable in the last T3 = direct.duration_s() −
//             direct.tf2_s() seconds of the trolley's motion; when the motion is shorter than
//             tf1 + T3 the lowering starts as soon as the lift ends (the trolley waits at target).
//   swing     not planned: the exact model's response (model/kinematics.h) to that trolley
//             acceleration and cable motion from rest, integrated with RK4 (step ≤ dt/4); θ̈ from
//             the model equation. After the trolley stops the payload may keep swinging.
//   duration  max(end of the trolley motion, end of the lowering).
//   tf1/tf2   end of the trapezoid's acceleration (shaped: plus the shaper's last impulse time) /
//             start of its deceleration; both 0 when the trolley does not travel. For a shaped
//             profile with a cruise shorter than the shaper's length tf1 > tf2.
//
// The shapers are tuned to an undamped pendulum of length pendulum_length_m, period
// T = 2π·sqrt(L/g): ZV {1/2, 1/2} at {0, T/2}; ZVD {1/4, 1/2, 1/4} at {0, T/2, T};
// EI {(1+V)/4, (1−V)/2, (1+V)/4} at {0, T/2, T} with V = vibration_tolerance.
// Pure functions, no state.

#include <optional>
#include <string_view>
#include <vector>

#include "crane/plan/task.h"
#include "crane/plan/trajectory.h"
#include "crane/util/expected.h"

namespace crane::plan {

enum class Baseline { kTrapezoid, kZv, kZvd, kEi };

const char* to_string(Baseline method);  ///< "trapezoid", "zv", "zvd", "ei"
/// The method named `name` (exactly as to_string spells it), or nullopt.
std::optional<Baseline> baseline_from_string(std::string_view name);

struct BaselineSpec {
  Baseline method = Baseline::kTrapezoid;
  double vmax_mps = 0.3;              ///< cruise speed limit (> 0)
  double accel_mps2 = 0.5;            ///< trapezoid acceleration, e.g. the direct plan's peak |ẍ| (> 0)
  double pendulum_length_m = 0.4;     ///< the shaper is tuned to this length (the travel cable)
  double gravity_mps2 = 9.81;         ///< g (> 0)
  double vibration_tolerance = 0.05;  ///< EI shaper's V, in [0, 1)
  double sample_dt_s = 1e-3;          ///< largest spacing of the table's samples (> 0)
};

/// Longest table a baseline may have (samples); a longer one is refused ("move_too_long").
inline constexpr double kMaxBaselineSamples = 2e6;

/// One impulse of an input shaper.
struct ShaperImpulse {
  double time_s = 0.0;
  double amplitude = 0.0;
};

/// The impulses of `method` for an undamped pendulum of period `period_s`; the trapezoid is the
/// single impulse {0, 1}. Amplitudes sum to 1; times ascend from 0.
std::vector<ShaperImpulse> shaper_impulses(Baseline method, double period_s, double vibration_tolerance);

/// The baseline trajectory of `task` (see the top of this file). Errors: "bad_baseline" when a
/// field of `spec` is non-finite or out of range (the message names it), the code of
/// validate_task for a bad task, "move_too_long" beyond kMaxBaselineSamples samples.
Expected<Trajectory> baseline_trajectory(const Task& task, const Trajectory& direct,
                                         const BaselineSpec& spec);

/// Peak |ẍ| [m/s²] of `trajectory`, sampled every `sample_dt_s` (and at tf1, tf2 and the end):
/// the acceleration to give the trapezoid for a like-for-like comparison with a direct plan.
double peak_trolley_accel_mps2(const Trajectory& trajectory, double sample_dt_s = 1e-3);

/// Swing amplitude [rad] of a free pendulum in state `sample` (small-angle energy measure):
/// sqrt(θ² + θ̇²·L/g), L = sample.cable_m. Constant while the trolley and the cable rest.
double swing_amplitude_rad(const TrajectorySample& sample, double gravity_mps2);

}  // namespace crane::plan
