#pragma once
// The 3-D lab crane (configs/lab-crane-3d.yaml) and its hall (configs/lab-hall.yaml) as plain
// values, shared by the unit tests of the bridge axis, the controller's routes and the route
// planner.

#include "crane/plan/floor.h"
#include "crane/plan/path_plan.h"
#include "crane/plan/task.h"
#include "crane/sim/crane_dynamics_3d.h"

namespace crane::test {

/// The lab crane's trolley: rail 0–1 m, Vmax 0.3 m/s, cable 0.2–0.8 m, hoist 0.3 m/s, swing 0.2 rad.
inline plan::CraneLimits lab_rail() {
  plan::CraneLimits l;
  l.rail_min_m = 0.0;
  l.rail_max_m = 1.0;
  l.cable_min_m = 0.2;
  l.cable_max_m = 0.8;
  l.trolley_speed_max_mps = 0.3;
  l.hoist_speed_max_mps = 0.3;
  l.swing_limit_rad = 0.2;
  return l;
}

/// Its bridge: runway 0–1.5 m, Vmax 0.2 m/s.
inline plan::RunwayLimits lab_runway(double speed_max_mps = 0.2) { return {0.0, 1.5, speed_max_mps}; }

/// A 20 kg bridge with the rail's friction law.
inline sim::BridgeParams lab_bridge() { return sim::BridgeParams{20.0, 4.4, 0.01, -0.5}; }

/// The lab hall's floor: the hoist 1.2 m up, 0.05 m clearance, and `regions` (none: nothing on it).
inline plan::Floor lab_hall(std::vector<plan::BlockedRegion> regions = {}) {
  plan::Floor floor;
  floor.hoist_height_m = 1.2;
  floor.clearance_m = 0.05;
  floor.regions = std::move(regions);
  return floor;
}

}  // namespace crane::test
