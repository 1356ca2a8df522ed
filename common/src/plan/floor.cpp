#include "crane/plan/floor.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "crane/util/text.h"

namespace crane::plan {

LoadPoint load_point(const PlanarSample& state, double hoist_height_m, double load_height_m) {
  const double L = state.cable_m;
  const double sx = std::sin(state.theta_x_rad), cx = std::cos(state.theta_x_rad);
  const double sy = std::sin(state.theta_y_rad), cy = std::cos(state.theta_y_rad);
  LoadPoint out;
  out.x_m = state.x_m + L * sx * cy;
  out.y_m = state.y_m + L * sy;
  out.bottom_m = hoist_height_m - L * cx * cy - load_height_m;
  return out;
}

std::string ClearanceViolation::text() const {
  using text::Notation;
  return "load " + text::number(bottom_m, 3, Notation::kFixed) + " m above floor over region '" + region +
         "' (needs " + text::number(needed_m, 3, Notation::kFixed) +
         " m) at t = " + text::number(time_s, 2, Notation::kFixed) + " s";
}

std::optional<ClearanceViolation> check_clearance(const Floor& floor,
                                                  const std::vector<PlanarSample>& samples,
                                                  double load_height_m) {
  if (floor.empty() || samples.empty()) return std::nullopt;
  // Each step from sample i − 1 to sample i (the first sample alone as a step of its own) spans a
  // box: the load anywhere in its horizontal extent, at the lower of the two heights.
  LoadPoint previous = load_point(samples.front(), floor.hoist_height_m, load_height_m);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const LoadPoint here = load_point(samples[i], floor.hoist_height_m, load_height_m);
    const double x_lo = std::min(previous.x_m, here.x_m), x_hi = std::max(previous.x_m, here.x_m);
    const double y_lo = std::min(previous.y_m, here.y_m), y_hi = std::max(previous.y_m, here.y_m);
    const double bottom = std::min(previous.bottom_m, here.bottom_m);
    const bool lower_is_here = here.bottom_m <= previous.bottom_m || i == 0;
    for (const BlockedRegion& region : floor.regions) {
      const bool over = x_hi >= region.x_min_m && x_lo <= region.x_max_m && y_hi >= region.y_min_m &&
                        y_lo <= region.y_max_m;
      const double needed = region.top_m + floor.clearance_m;
      if (over && bottom < needed) {
        return ClearanceViolation{region.name, samples[lower_is_here ? i : i - 1].time_s, bottom, needed};
      }
    }
    previous = here;
  }
  return std::nullopt;
}

double min_clearance_m(const Floor& floor, const std::vector<PlanarSample>& samples, double load_height_m) {
  double lowest = std::numeric_limits<double>::infinity();
  if (samples.empty()) return lowest;
  LoadPoint previous = load_point(samples.front(), floor.hoist_height_m, load_height_m);
  for (const PlanarSample& sample : samples) {
    const LoadPoint here = load_point(sample, floor.hoist_height_m, load_height_m);
    const double x_lo = std::min(previous.x_m, here.x_m), x_hi = std::max(previous.x_m, here.x_m);
    const double y_lo = std::min(previous.y_m, here.y_m), y_hi = std::max(previous.y_m, here.y_m);
    const double bottom = std::min(previous.bottom_m, here.bottom_m);
    for (const BlockedRegion& region : floor.regions) {
      if (x_hi >= region.x_min_m && x_lo <= region.x_max_m && y_hi >= region.y_min_m &&
          y_lo <= region.y_max_m) {
        lowest = std::min(lowest, bottom - region.top_m);
      }
    }
    previous = here;
  }
  return lowest;
}

}  // namespace crane::plan
