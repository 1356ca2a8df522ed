#pragma once
// A lift-and-move task and the crane limits it is planned against.

#include <limits>
#include <optional>

#include "crane/util/expected.h"

namespace crane::plan {

/// One lift-and-move job for one trolley axis. The payload is picked at `cable_start_m`, carried
/// at `cable_travel_m` and set down at `cable_end_m`; the three may all differ.
struct Task {
  double start_m = 0.0;          ///< x0: trolley position at the start
  double target_m = 0.0;         ///< xtot: trolley position at the end
  double cable_start_m = 1.0;    ///< L0: cable length at pick-up
  double cable_travel_m = 1.0;   ///< Lf: cable length while cruising
  double cable_end_m = 1.0;      ///< Le: cable length at set-down (= L0 in the paper's jobs)
  /// The pendulum is longer than the cable by this much (rigging, the load's centre of mass:
  /// the plant model's `pendulum_offset_m`). The swing is designed for the pendulum, the hoist
  /// set-points are cable lengths: ramps work in pendulum lengths, a trajectory's samples and
  /// every cable limit in cable lengths.
  double pendulum_offset_m = 0.0;

  double pendulum(double cable_m) const { return cable_m + pendulum_offset_m; }

  double distance_m() const;     ///< |xtot − x0|
  /// The trolley travels: |xtot − x0| ≥ kMinTravelM. A shorter distance (a subnormal number, a
  /// rounding residue) is a hoist-only move: planning it as travel would take the optimiser to
  /// durations and swing coefficients no arithmetic handles well (seconds of work for nothing).
  bool travels() const;
  double direction() const;      ///< d = sign(xtot − x0), +1 when there is no travel
  /// Drop height equals pick height: stage 3 is the paper's mirror image of stage 1.
  bool symmetric() const { return cable_end_m == cable_start_m; }
};

/// Shortest travel planned as travel [m] (1 nm): see Task::travels().
inline constexpr double kMinTravelM = 1e-9;

/// The crane's own limits. A limit left at infinity is not enforced.
struct CraneLimits {
  static constexpr double kNone = std::numeric_limits<double>::infinity();
  double rail_min_m = -kNone;
  double rail_max_m = kNone;
  double cable_min_m = 0.0;          ///< shortest cable (exclusive of 0: a cable needs length)
  double cable_max_m = kNone;
  double trolley_speed_max_mps = 0.3;
  double hoist_speed_max_mps = 0.5;
  double swing_limit_rad = 0.5;      ///< largest swing a plan may ask for (< π/2)
  double gravity_mps2 = 9.81;
};

/// Checks a task against the limits before any planning: finite numbers, cables positive and in
/// range, positions on the rail, speed limit positive. The error code names the failed check
/// ("not_finite", "cable_out_of_range", "beyond_rail", "bad_speed_limit", ...).
std::optional<Error> validate_task(const Task& task, const CraneLimits& limits);

}  // namespace crane::plan
