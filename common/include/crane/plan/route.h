#pragma once
// A move over a floor with blocked regions (plan/floor.h): the load lifted high enough to clear
// what it can clear, and led around what it cannot, as a route of straight legs, each planned
// swing-free with the direct swing-constraint method (plan_path; on a crane without a bridge
// plan_path on a runway of one point, y = 0, which is plan_move along the rail exactly).
//
// plan_route, for a move from (x0, y0) at cable L0 to (x1, y1) at cable L1:
//   1. the travel cable Lf: the requested one, or (task.travel_cable_m = 0) the longest cable,
//      up to the longer of the start and target cables (nothing in the way: no hoisting beyond
//      the ends'), whose load clears every region the route comes near (its straight legs
//      widened as in 2); never shorter than the crane's shortest cable. The swing only lifts the
//      load (the hook is L·cos φ below the hoist), so it needs no height of its own. A region the
//      load cannot clear at the crane's shortest cable (at the requested travel cable, when one
//      is given) is too tall: the route goes around it;
//   2. the route: the shortest path from start to target through the corners of the too-tall
//      regions, each widened by the load's largest horizontal swing excursion, (L + load height)
//      ·sin φb, plus settings.margin_m, within the crane's reach (rail and runway); none:
//      "no_route" naming the region in the way. φb is first the straight move's peak swing with a
//      reserve (1.5·φ + 0.005 rad), then, when a leg swings more or the route does not clear, the
//      crane's swing limit. A start or target within a region's widening narrows that region's
//      widening to leave it out (a location beside a machine; the check in 5 decides);
//   3. the legs: each corner-to-corner segment is one leg, from rest to rest. The first leg lifts
//      from L0 to Lf while it travels and the last lowers from Lf to L1 while it travels, where
//      that clears; where it does not, the lift (or the lowering) is a leg of its own, hoist only,
//      at the start (or the target);
//   4. corners: the legs run one after the other, each starting when the previous is at rest
//      (stop at every corner), or, with settings.blend_corners, the next leg starts before the
//      previous ends, by the largest overlap (at most the previous leg's deceleration and the
//      next one's acceleration; bisection, corner by corner) at which the route still clears the
//      floor, keeps each axis's speed limit and the swing limit and ends with the exact 3-D
//      model's residual swing below kBlendResidualRad (each leg is swing-free; two overlapping
//      legs superpose; a corner at a hoist-only leg is not blended). The route's
//      samples then carry the swing of the exact 3-D model (integrated under the route's axis
//      accelerations), not the sum of the legs';
//   5. the whole route is checked against the floor (check_clearance) on its samples (10 ms
//      apart; blended: the exact model's, 1 ms apart). A blended route that fails it, or ends
//      with more residual swing than kBlendResidualRad, has its overlaps halved (twice at
//      most), and is returned stopping at its corners when that does not help.
//
// A move with nothing on the floor in the way is one leg: the plan a plain plan_path gives.

#include <optional>
#include <string>
#include <vector>

#include "crane/plan/floor.h"
#include "crane/plan/path_plan.h"
#include "crane/plan/planner.h"
#include "crane/util/expected.h"

namespace crane::plan {

/// A move between two points of the floor.
struct RouteTask {
  double start_x_m = 0.0, start_y_m = 0.0, start_cable_m = 1.0;
  double target_x_m = 0.0, target_y_m = 0.0, target_cable_m = 1.0;
  /// Cable while travelling; 0: the planner chooses (step 1 above).
  double travel_cable_m = 0.0;
  double load_height_m = 0.0;      ///< from the hook to the load's lowest point
  double pendulum_offset_m = 0.0;  ///< as Task::pendulum_offset_m (the hook's, or the load's)
};

struct RouteSettings {
  bool blend_corners = false;  ///< planner.blend_corners: pass corners without stopping
  int max_legs = 12;           ///< a route needing more legs is "no_route"
  /// Horizontal margin kept from a too-tall region beyond the load's swing excursion [m].
  double margin_m = 0.02;
};

/// Residual swing a blended route may end with in the exact 3-D model [rad] (0.002°).
inline constexpr double kBlendResidualRad = 3.5e-5;

/// One straight leg of a route: from rest to rest, swing-free on its own.
struct RouteLeg {
  PlanarTask task;    ///< its ends and its cables (start, travel, end), the pendulum offset
  Plan plan;          ///< planned along its path (plan_path's plan; for a leg without travel, hoist only)
  Trajectory trajectory;  ///< make_trajectory of the leg's task along its path
  PathFrame frame;    ///< its path
  double start_s = 0.0;   ///< when it starts, from the start of the route
  double duration_s() const { return trajectory.duration_s(); }
};

class RoutePlan {
 public:
  const std::vector<RouteLeg>& legs() const { return legs_; }
  double travel_cable_m() const { return travel_cable_m_; }
  double duration_s() const { return duration_s_; }
  /// The route's duration with every corner a stop (equal to duration_s() unless blended).
  double stop_at_corners_duration_s() const { return stop_duration_s_; }
  bool blended() const { return blended_; }
  /// The route's state at `time_s` (clamped): the legs superposed (a finished leg contributes its
  /// whole displacement, a running one its part of it; the cable that of the latest leg started);
  /// the swing that of the exact 3-D model when blended (interpolated from samples 1 ms apart;
  /// swing_rad is then the total swing, ≥ 0, as there is no one path plane), else the running
  /// leg's (swing_rad signed in its path's plane).
  PlanarSample at(double time_s) const;
  /// at() every period_s from 0 to the end inclusive.
  std::vector<PlanarSample> samples(double period_s) const;
  /// The corners: start, the waypoints, target.
  std::vector<std::pair<double, double>> waypoints() const;
  /// The lowest the load's lowest point comes above any region it passes over, minus that
  /// region's top (the route's smallest clearance) [m]; +inf when it passes over none.
  double min_clearance_m() const { return min_clearance_m_; }

 private:
  friend Expected<RoutePlan> plan_route(const RouteTask&, const Floor&, const CraneLimits&,
                                        const std::optional<RunwayLimits>&, const PlannerSettings&,
                                        const RouteSettings&);
  std::vector<RouteLeg> legs_;
  double travel_cable_m_ = 0.0, duration_s_ = 0.0, stop_duration_s_ = 0.0;
  bool blended_ = false;
  double min_clearance_m_ = 0.0;
  std::vector<PlanarSample> exact_;  ///< blended: the route sampled with the exact 3-D swing
  double exact_dt_s_ = 0.0;
};

/// Plans the route (see the header). `runway`: none for a crane without a bridge (the whole route
/// then lies on y = 0; a region it cannot clear there is "no_route"). Errors: those of plan_path /
/// plan_move for a leg, "beyond_rail" / "beyond_runway" for an end off the crane's reach,
/// "cable_out_of_range", and "no_route" naming the region in the way (the text says why: too tall
/// at the crane's shortest cable, and no way round it within reach).
Expected<RoutePlan> plan_route(const RouteTask& task, const Floor& floor, const CraneLimits& limits,
                               const std::optional<RunwayLimits>& runway, const PlannerSettings& planner,
                               const RouteSettings& settings = {});

}  // namespace crane::plan
