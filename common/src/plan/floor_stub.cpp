// TEMPORARY stand-in for plan/floor.h until helper A's common/src/plan/floor.cpp is merged: the
// lead drops this file (and its line in common/CMakeLists.txt) at the merge. It implements the
// header's contract plainly so that the controller's floor check links and can be tested.

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "crane/plan/floor.h"

namespace crane::plan {

LoadPoint load_point(const PlanarSample& state, double hoist_height_m, double load_height_m) {
  const double cable = state.cable_m;
  const double cx = std::cos(state.theta_x_rad), cy = std::cos(state.theta_y_rad);
  return {state.x_m + cable * std::sin(state.theta_x_rad) * cy, state.y_m + cable * std::sin(state.theta_y_rad),
          hoist_height_m - cable * cx * cy - load_height_m};
}

std::string ClearanceViolation::text() const {
  char line[256];
  std::snprintf(line, sizeof line, "load %.3f m above floor over region '%s' (needs %.3f m) at t = %.2f s", bottom_m,
                region.c_str(), needed_m, time_s);
  return line;
}

std::optional<ClearanceViolation> check_clearance(const Floor& floor, const std::vector<PlanarSample>& samples,
                                                  double load_height_m) {
  if (floor.empty() || samples.empty()) return std::nullopt;
  LoadPoint previous = load_point(samples.front(), floor.hoist_height_m, load_height_m);
  for (const PlanarSample& sample : samples) {
    const LoadPoint here = load_point(sample, floor.hoist_height_m, load_height_m);
    const double bottom = std::min(previous.bottom_m, here.bottom_m);
    for (const BlockedRegion& region : floor.regions) {
      const bool over = std::max(previous.x_m, here.x_m) >= region.x_min_m &&
                        std::min(previous.x_m, here.x_m) <= region.x_max_m &&
                        std::max(previous.y_m, here.y_m) >= region.y_min_m &&
                        std::min(previous.y_m, here.y_m) <= region.y_max_m;
      if (over && bottom < region.top_m + floor.clearance_m) {
        return ClearanceViolation{region.name, sample.time_s, bottom, region.top_m + floor.clearance_m};
      }
    }
    previous = here;
  }
  return std::nullopt;
}

}  // namespace crane::plan
