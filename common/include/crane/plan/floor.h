#pragma once
// What stands on a crane's floor, and where the load is above it.
//
// Coordinates are the crane's own: x along the trolley's rail, y along the runway (a crane without
// a bridge stands at y = 0), heights above the floor. The hoist sits hoist_height_m above the
// floor; the hook hangs at the cable's end and the load below it, load_height_m from the hook to
// its lowest point. With the payload swinging by θx, θy (Lee's angles, crane_dynamics_3d.h) the
// hook is at
//
//   (x + L·sin θx·cos θy,  y + L·sin θy,  hoist_height − L·cos θx·cos θy)      (L the cable)
//
// and the load's lowest point is taken load_height_m straight below the hook: of the ways a load
// can hang, the lowest (a load hanging along the cable reaches (L + h)·cos φ ≤ L·cos φ + h below
// the hoist).
//
// A blocked region is a box on the floor: x and y ranges, its top. A plan clears the floor when,
// along the whole move, wherever the load's lowest point is above a region (its horizontal position
// within the region's ranges) it is at least clearance_m above the region's top.

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "crane/plan/path_plan.h"

namespace crane::plan {

/// A box on the floor (plant file `blocked_regions:`).
struct BlockedRegion {
  std::string name;
  double x_min_m = 0.0, x_max_m = 0.0;
  double y_min_m = 0.0, y_max_m = 0.0;
  double top_m = 0.0;  ///< height of its top above the floor
};

/// A crane's floor: its hoist's height, the regions and the clearance the load keeps above them.
struct Floor {
  double hoist_height_m = std::numeric_limits<double>::infinity();
  double clearance_m = 0.0;
  std::vector<BlockedRegion> regions;
  /// Nothing to clear: no region (a plant file without a floor).
  bool empty() const { return regions.empty(); }
};

/// Where the load's lowest point is.
struct LoadPoint {
  double x_m = 0.0, y_m = 0.0;  ///< horizontal position (of the hook)
  double bottom_m = 0.0;        ///< height of the load's lowest point above the floor
};

/// The load's lowest point for a planned (or measured) state.
LoadPoint load_point(const PlanarSample& state, double hoist_height_m, double load_height_m);

/// The first place a plan comes too close to a region.
struct ClearanceViolation {
  std::string region;       ///< its name
  double time_s = 0.0;      ///< when, from the start of the move
  double bottom_m = 0.0;    ///< the load's lowest point then
  double needed_m = 0.0;    ///< region top + clearance
  std::string text() const; ///< "load 0.612 m above floor over region 'press' (needs 0.650 m) at t = 1.23 s"
};

/// Checks the states `samples` (in time order) against the floor. Between two consecutive samples
/// the load is taken anywhere in the box they span, at the lower of their two heights, so a region
/// passed between samples is not missed.
std::optional<ClearanceViolation> check_clearance(const Floor& floor, const std::vector<PlanarSample>& samples,
                                                  double load_height_m);

/// The smallest height of the load's lowest point above the top of a region it passes over, taken
/// over the same boxes as check_clearance (so at least clearance_m when that finds nothing) [m];
/// +inf when it passes over none.
double min_clearance_m(const Floor& floor, const std::vector<PlanarSample>& samples, double load_height_m);

}  // namespace crane::plan
