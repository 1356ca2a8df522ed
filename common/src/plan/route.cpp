#include "crane/plan/route.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <utility>

#include "crane/model/kinematics.h"
#include "crane/sim/crane_dynamics_3d.h"
#include "crane/util/text.h"

namespace crane::plan {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Period of the samples a route (or a leg) is checked against the floor on [s].
constexpr double kCheckPeriodS = 0.01;
/// RK4 step of the exact 3-D swing while searching a corner's overlap, and of the stored samples [s].
constexpr double kSearchStepS = 0.004;
constexpr double kExactStepS = 0.001;
/// Bisection steps on one corner's overlap.
constexpr int kOverlapSteps = 8;
/// Times the overlaps of a blended route that fails its final check are halved before it stops
/// at its corners.
constexpr int kOverlapHalvings = 2;
/// The travel cable stays this much shorter than the longest that clears [m] (rounding).
constexpr double kCableRoundingM = 1e-6;
/// The swing bound φb of the widening: a peak swing φ taken as kSwingReserve·φ + kSwingReserveRad;
/// so many routes tried with a wider bound before the last, at the crane's swing limit.
constexpr double kSwingReserve = 1.25;
constexpr double kSwingReserveRad = 0.005;
constexpr int kSwingBoundAttempts = 4;
/// A region's widening stops this short of a start or target beside it [m].
constexpr double kEndRoomM = 1e-6;

struct Point {
  double x = 0.0, y = 0.0;
};

/// A region grown by w on every side.
struct Box {
  double x0, x1, y0, y1;
};

Box widened(const BlockedRegion& r, double w) {
  return {r.x_min_m - w, r.x_max_m + w, r.y_min_m - w, r.y_max_m + w};
}

/// The part [t0, t1] of the segment a + t·(b − a), t in [0, 1], within `box` (Liang–Barsky);
/// t0 > t1 when it misses the box.
std::pair<double, double> clip(const Box& box, Point a, Point b) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  double t0 = 0.0, t1 = 1.0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {a.x - box.x0, box.x1 - a.x, a.y - box.y0, box.y1 - a.y};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return {1.0, 0.0};
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0.0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
  }
  return {t0, t1};
}

/// The segment passes through the box's interior (running along its edge or touching a corner
/// does not count).
bool crosses_interior(const Box& box, Point a, Point b) {
  constexpr double kEdgeM = 1e-9;
  const Box inner{box.x0 + kEdgeM, box.x1 - kEdgeM, box.y0 + kEdgeM, box.y1 - kEdgeM};
  const auto [t0, t1] = clip(inner, a, b);
  return t1 - t0 > 1e-12;
}

/// The segment meets the (closed) box.
bool meets(const Box& box, Point a, Point b) {
  const auto [t0, t1] = clip(box, a, b);
  return t0 <= t1;
}

bool inside(const Box& box, Point p) { return p.x > box.x0 && p.x < box.x1 && p.y > box.y0 && p.y < box.y1; }

/// The crane's reach: rail × runway.
struct Reach {
  double x0, x1, y0, y1;
  bool holds(Point p) const { return p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1; }
};

/// What stands in the way of a straight move, and how the load must keep off it.
struct Obstacles {
  std::vector<const BlockedRegion*> regions;  ///< too tall to clear
  double widening_m = 0.0;                    ///< swing excursion + margin
};

/// The shortest path start → target around the widened obstacles within reach (a visibility
/// graph on their corners, Dijkstra by length), or the error naming the region in the way.
Expected<std::vector<Point>> find_path(Point start, Point target, const Obstacles& obstacles,
                                       const Reach& reach, bool one_axis, int max_legs,
                                       const std::function<std::string(const BlockedRegion&)>& why_tall) {
  // A region's widening shrinks to leave out a start or target that lies within it (a location
  // beside a machine): the whole route's clearance check then tells whether the swing fits.
  std::vector<Box> boxes;
  for (const BlockedRegion* r : obstacles.regions) {
    double w = obstacles.widening_m;
    for (Point p : {start, target}) {
      const double outside =
          std::max({r->x_min_m - p.x, p.x - r->x_max_m, r->y_min_m - p.y, p.y - r->y_max_m});
      if (outside < w) w = std::max(0.0, outside - kEndRoomM);
    }
    boxes.push_back(widened(*r, w));
  }
  const auto blocked = [&](Point a, Point b) {
    for (const Box& box : boxes) {
      if (crosses_interior(box, a, b)) return true;
    }
    return false;
  };
  // The region named when no path exists: the first the straight move runs into.
  const auto in_the_way = [&]() -> const BlockedRegion* {
    const BlockedRegion* first = nullptr;
    double first_t = kInf;
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      const auto [t0, t1] = clip(boxes[i], start, target);
      if (t0 <= t1 && t0 < first_t && crosses_interior(boxes[i], start, target)) {
        first_t = t0;
        first = obstacles.regions[i];
      }
    }
    return first ? first : obstacles.regions.front();
  };
  const auto no_route = [&](const BlockedRegion& r, const std::string& detail) {
    return Error{"no_route", "region '" + r.name + "' is in the way: " + why_tall(r) + detail};
  };
  if (!blocked(start, target)) return std::vector<Point>{start, target};
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    for (Point p : {start, target}) {
      if (inside(boxes[i], p)) {
        return no_route(
            *obstacles.regions[i],
            "; the " + std::string(p.x == start.x && p.y == start.y ? "start" : "target") + " lies over it");
      }
    }
  }
  if (one_axis) return no_route(*in_the_way(), "; a crane without a bridge cannot go round it");

  std::vector<Point> nodes{start, target};
  for (const Box& box : boxes) {
    for (Point c :
         {Point{box.x0, box.y0}, Point{box.x1, box.y0}, Point{box.x0, box.y1}, Point{box.x1, box.y1}}) {
      bool free = reach.holds(c);
      for (const Box& other : boxes) free = free && !inside(other, c);
      if (free) nodes.push_back(c);
    }
  }
  const std::size_t n = nodes.size();
  std::vector<double> distance(n, kInf);
  std::vector<std::size_t> previous(n, n);
  std::vector<bool> done(n, false);
  distance[0] = 0.0;
  for (;;) {
    std::size_t u = n;
    for (std::size_t i = 0; i < n; ++i) {
      if (!done[i] && distance[i] < kInf && (u == n || distance[i] < distance[u])) u = i;
    }
    if (u == n || u == 1) break;
    done[u] = true;
    for (std::size_t v = 0; v < n; ++v) {
      if (done[v] || v == u) continue;
      const double d = distance[u] + std::hypot(nodes[v].x - nodes[u].x, nodes[v].y - nodes[u].y);
      if (d < distance[v] && !blocked(nodes[u], nodes[v])) {
        distance[v] = d;
        previous[v] = u;
      }
    }
  }
  if (!(distance[1] < kInf))
    return no_route(*in_the_way(), "; there is no way round it within the crane's reach");
  std::vector<Point> path;
  for (std::size_t v = 1; v != n; v = previous[v]) path.push_back(nodes[v]);
  std::reverse(path.begin(), path.end());
  if (static_cast<int>(path.size()) - 1 > max_legs) {
    return no_route(*in_the_way(), "; the way round it takes " + std::to_string(path.size() - 1) +
                                       " legs, more than the " + std::to_string(max_legs) +
                                       " a route may have");
  }
  return path;
}

double end_of(const RouteLeg& leg) { return leg.start_s + leg.duration_s(); }

/// The route's axes and cable at `t` from its legs (each at its start_s): positions, speeds,
/// accelerations superposed, the cable of the latest leg started; no swing (what the exact
/// model is driven by, without the legs' own swing mapped to the plane).
PlanarSample drive(const std::vector<RouteLeg>& legs, double t) {
  PlanarSample out;
  out.time_s = t;
  out.x_m = legs.front().task.start_x_m;
  out.y_m = legs.front().task.start_y_m;
  for (std::size_t i = 0; i < legs.size(); ++i) {
    const RouteLeg& leg = legs[i];
    if (i > 0 && leg.start_s > t) break;
    const double c = leg.frame.cos_psi, sn = leg.frame.sin_psi;
    if (t >= end_of(leg)) {  // done: its whole displacement
      out.x_m += leg.task.target_x_m - leg.task.start_x_m;
      out.y_m += leg.task.target_y_m - leg.task.start_y_m;
      out.cable_m = leg.task.cable_end_m;
      out.cabled_mps = out.cabledd_mps2 = 0.0;
      continue;
    }
    const TrajectorySample p = leg.trajectory.at(t - leg.start_s);
    out.x_m += p.x_m * c;
    out.y_m += p.x_m * sn;
    out.xd_mps += p.xd_mps * c;
    out.yd_mps += p.xd_mps * sn;
    out.xdd_mps2 += p.xdd_mps2 * c;
    out.ydd_mps2 += p.xdd_mps2 * sn;
    out.cable_m = p.cable_m;
    out.cabled_mps = p.cabled_mps;
    out.cabledd_mps2 = p.cabledd_mps2;
  }
  return out;
}

/// drive() and the swing of the latest leg started, mapped to the plane.
PlanarSample superpose(const std::vector<RouteLeg>& legs, double t) {
  PlanarSample out;
  out.time_s = t;
  out.x_m = legs.front().task.start_x_m;
  out.y_m = legs.front().task.start_y_m;
  for (std::size_t i = 0; i < legs.size(); ++i) {
    const RouteLeg& leg = legs[i];
    if (i > 0 && leg.start_s > t) break;
    const PlanarSample s = leg.frame.map(leg.trajectory.at(t - leg.start_s));
    out.x_m += s.x_m - leg.task.start_x_m;
    out.y_m += s.y_m - leg.task.start_y_m;
    out.xd_mps += s.xd_mps;
    out.yd_mps += s.yd_mps;
    out.xdd_mps2 += s.xdd_mps2;
    out.ydd_mps2 += s.ydd_mps2;
    out.theta_x_rad = s.theta_x_rad;
    out.theta_y_rad = s.theta_y_rad;
    out.theta_xd_radps = s.theta_xd_radps;
    out.theta_yd_radps = s.theta_yd_radps;
    out.swing_rad = s.swing_rad;
    out.swing_rate_radps = s.swing_rate_radps;
    out.cable_m = s.cable_m;
    out.cabled_mps = s.cabled_mps;
    out.cabledd_mps2 = s.cabledd_mps2;
  }
  return out;
}

/// The exact 3-D swing (θx, θ̇x, θy, θ̇y) under the route's axis accelerations and cable.
struct Swing3D {
  double tx = 0.0, txd = 0.0, ty = 0.0, tyd = 0.0;
};

class ExactSwing {
 public:
  ExactSwing(const std::vector<RouteLeg>& legs, double pendulum_offset_m, double gravity_mps2)
      : legs_(legs), offset_(pendulum_offset_m), g_(gravity_mps2) {}

  /// One RK4 step from (t, s) with the route's state `at_t` at t; returns the state at t + h
  /// and leaves the route's kinematics there in `at_t`.
  Swing3D step(double t, const Swing3D& s, double h, PlanarSample& at_t) const {
    const PlanarSample mid = drive(legs_, t + 0.5 * h);
    const PlanarSample end = drive(legs_, t + h);
    const Swing3D k1 = rate(s, at_t);
    const Swing3D k2 = rate(add(s, k1, 0.5 * h), mid);
    const Swing3D k3 = rate(add(s, k2, 0.5 * h), mid);
    const Swing3D k4 = rate(add(s, k3, h), end);
    at_t = end;
    return {s.tx + h / 6.0 * (k1.tx + 2.0 * k2.tx + 2.0 * k3.tx + k4.tx),
            s.txd + h / 6.0 * (k1.txd + 2.0 * k2.txd + 2.0 * k3.txd + k4.txd),
            s.ty + h / 6.0 * (k1.ty + 2.0 * k2.ty + 2.0 * k3.ty + k4.ty),
            s.tyd + h / 6.0 * (k1.tyd + 2.0 * k2.tyd + 2.0 * k3.tyd + k4.tyd)};
  }

  /// The amplitude of the free swing the state `s` would leave at the route's state `at_t`, about
  /// the swing `planned` (at rest: none): hypot over both planes of √(Δθ² + (Δθ̇/ω)²),
  /// ω = √(g / pendulum).
  double residual(const Swing3D& s, const PlanarSample& at_t, const Swing3D& planned = {}) const {
    const double omega = std::sqrt(g_ / (at_t.cable_m + offset_));
    return std::hypot(std::hypot(s.tx - planned.tx, (s.txd - planned.txd) / omega),
                      std::hypot(s.ty - planned.ty, (s.tyd - planned.tyd) / omega));
  }

 private:
  Swing3D rate(const Swing3D& s, const PlanarSample& k) const {
    const model::Cable pendulum{k.cable_m + offset_, k.cabled_mps, k.cabledd_mps2};
    const auto [txdd, tydd] =
        sim::swing_accelerations(s.tx, s.txd, s.ty, s.tyd, k.xdd_mps2, k.ydd_mps2, pendulum, g_);
    return {s.txd, txdd, s.tyd, tydd};
  }
  static Swing3D add(const Swing3D& s, const Swing3D& k, double h) {
    return {s.tx + h * k.tx, s.txd + h * k.txd, s.ty + h * k.ty, s.tyd + h * k.tyd};
  }

  const std::vector<RouteLeg>& legs_;
  double offset_, g_;
};

/// φ̇ of the total swing φ = acos(cos θx·cos θy): (sin θx·cos θy·θ̇x + cos θx·sin θy·θ̇y) / sin φ
/// (0 hanging straight down).
double total_swing_rate(const PlanarSample& k) {
  const double sin_phi = std::sin(k.swing_rad);
  if (!(sin_phi > 0.0)) return 0.0;
  return (std::sin(k.theta_x_rad) * std::cos(k.theta_y_rad) * k.theta_xd_radps +
          std::cos(k.theta_x_rad) * std::sin(k.theta_y_rad) * k.theta_yd_radps) /
         sin_phi;
}

PlanarSample with_swing(PlanarSample k, const Swing3D& s) {
  k.theta_x_rad = s.tx;
  k.theta_xd_radps = s.txd;
  k.theta_y_rad = s.ty;
  k.theta_yd_radps = s.tyd;
  k.swing_rad = sim::total_swing(s.tx, s.ty);
  k.swing_rate_radps = total_swing_rate(k);
  return k;
}

/// The samples of one leg alone, from its start (every kCheckPeriodS and its end).
std::vector<PlanarSample> leg_samples(const RouteLeg& leg) {
  std::vector<PlanarSample> out;
  const double d = leg.duration_s();
  for (double t = 0.0; t < d; t += kCheckPeriodS) out.push_back(leg.frame.map(leg.trajectory.at(t)));
  out.push_back(leg.frame.map(leg.trajectory.at(d)));
  return out;
}

bool hoist_only(const RouteLeg& leg) { return !leg.trajectory.task().travels(); }

}  // namespace

Expected<RoutePlan> plan_route(const RouteTask& task, const Floor& floor, const CraneLimits& limits,
                               const std::optional<RunwayLimits>& runway, const PlannerSettings& planner,
                               const RouteSettings& settings) {
  for (double v : {task.start_x_m, task.start_y_m, task.target_x_m, task.target_y_m, task.start_cable_m,
                   task.target_cable_m, task.travel_cable_m, task.load_height_m, task.pendulum_offset_m}) {
    if (!std::isfinite(v))
      return Error{"not_finite", "route values must be finite numbers, got " + text::number(v)};
  }
  for (double x : {task.start_x_m, task.target_x_m}) {
    if (x < limits.rail_min_m || x > limits.rail_max_m) {
      return Error{"beyond_rail", "trolley position " + text::number(x) + " m is outside the rail [" +
                                      text::number(limits.rail_min_m) + ", " +
                                      text::number(limits.rail_max_m) + "] m"};
    }
  }
  // A crane without a bridge plans on a runway of one point, y = 0 (plan_path then is plan_move
  // along the rail exactly: the path's heading is ±x).
  const RunwayLimits reach_y = runway.value_or(RunwayLimits{0.0, 0.0, 1.0});
  for (double y : {task.start_y_m, task.target_y_m}) {
    if (y < reach_y.runway_min_m || y > reach_y.runway_max_m) {
      return Error{"beyond_runway",
                   runway ? "bridge position " + text::number(y) + " m is outside the runway [" +
                                text::number(reach_y.runway_min_m) + ", " +
                                text::number(reach_y.runway_max_m) + "] m"
                          : "a crane without a bridge stands at y = 0 m, got " + text::number(y)};
    }
  }
  for (double cable : {task.start_cable_m, task.target_cable_m, task.travel_cable_m}) {
    if (cable == task.travel_cable_m && cable == 0.0) continue;  // 0: the planner chooses
    if (!(cable > 0.0) || cable < limits.cable_min_m || cable > limits.cable_max_m) {
      return Error{"cable_out_of_range", "cable length " + text::number(cable) + " m is outside [" +
                                             text::number(limits.cable_min_m) + ", " +
                                             text::number(limits.cable_max_m) + "] m"};
    }
  }
  if (!(task.load_height_m >= 0.0)) {
    return Error{"bad_load_height",
                 "the load's height must be >= 0 m, got " + text::number(task.load_height_m)};
  }

  const Point start{task.start_x_m, task.start_y_m}, target{task.target_x_m, task.target_y_m};
  const double L0 = task.start_cable_m, L1 = task.target_cable_m, h = task.load_height_m;
  const double H = floor.hoist_height_m;
  const bool chosen = task.travel_cable_m == 0.0;
  // The cable a region must be cleared at, or it is too tall; the longest travel cable considered.
  const double cable_tall = chosen ? std::max(limits.cable_min_m, 0.0) : task.travel_cable_m;
  // (A chosen travel cable stays kCableRoundingM short of the crane's longest: a ramp that ends
  // exactly there can round past it, and the plan's check refuses it.)
  const double cable_cap =
      chosen ? std::max(limits.cable_min_m, std::min(limits.cable_max_m - kCableRoundingM, std::max(L0, L1)))
             : task.travel_cable_m;
  const auto needed = [&](const BlockedRegion& r) { return r.top_m + floor.clearance_m; };
  const auto too_tall = [&](const BlockedRegion& r) { return H - cable_tall - h < needed(r); };
  const auto why_tall = [&](const BlockedRegion& r) {
    return "at the " + std::string(chosen ? "crane's shortest" : "travel") + " cable of " +
           text::number(cable_tall, 3) + " m the load's lowest point is " +
           text::number(H - cable_tall - h, 3) + " m above the floor, and the region needs " +
           text::number(needed(r), 3) + " m (its top " + text::number(r.top_m, 3) + " m plus the clearance)";
  };
  // Each leg planned once: a retry with a hoist-only end, or with a wider swing bound, takes the
  // legs it shares with an earlier attempt from here (an asymmetric leg takes milliseconds).
  std::vector<std::pair<PlanarTask, Expected<PathPlan>>> planned_legs;
  const auto plan_leg = [&](const PlanarTask& leg) -> const Expected<PathPlan>& {
    const auto same = [&](const auto& entry) {
      const PlanarTask& a = entry.first;
      return a.start_x_m == leg.start_x_m && a.start_y_m == leg.start_y_m && a.target_x_m == leg.target_x_m &&
             a.target_y_m == leg.target_y_m && a.cable_start_m == leg.cable_start_m &&
             a.cable_travel_m == leg.cable_travel_m && a.cable_end_m == leg.cable_end_m &&
             a.pendulum_offset_m == leg.pendulum_offset_m;
    };
    if (const auto hit = std::find_if(planned_legs.begin(), planned_legs.end(), same);
        hit != planned_legs.end()) {
      return hit->second;
    }
    planned_legs.emplace_back(leg, plan_path(leg, limits, reach_y, planner));
    return planned_legs.back().second;
  };

  // The swing the widening allows for, φb: first the peak swing of a move as long as the straight
  // one at the fastest heading (both axes at their limits, √(Vx² + Vy²): a leg of the route may
  // run diagonally) at the longest cable considered, without hoisting (a quick symmetric plan),
  // with a reserve; when a leg swings more, that leg's peak with a reserve; when the route does
  // not clear, twice as much; never more than the crane's swing limit, where the search ends.
  const auto with_reserve = [&](double peak) {
    return std::min(limits.swing_limit_rad, kSwingReserve * peak + kSwingReserveRad);
  };
  double swing_bound = limits.swing_limit_rad;
  if (const double length = std::hypot(target.x - start.x, target.y - start.y); length >= kMinTravelM) {
    CraneLimits fastest = limits;
    fastest.rail_min_m = -CraneLimits::kNone;
    fastest.rail_max_m = CraneLimits::kNone;
    if (runway)
      fastest.trolley_speed_max_mps = std::hypot(limits.trolley_speed_max_mps, runway->bridge_speed_max_mps);
    const auto probe = plan_move(Task{0.0, length, cable_cap, cable_cap, cable_cap, task.pendulum_offset_m},
                                 fastest, planner);
    if (probe) swing_bound = with_reserve(probe->peak_swing_rad);
  }

  Error last_error{"no_route", "no route clears the floor"};
  for (int bound_attempt = 0; bound_attempt < kSwingBoundAttempts; ++bound_attempt) {
    if (bound_attempt > 0 && swing_bound >= limits.swing_limit_rad) break;  // the widest tried
    if (bound_attempt + 1 == kSwingBoundAttempts) swing_bound = limits.swing_limit_rad;
    const double excursion_cable = std::max({L0, L1, cable_cap});
    Obstacles obstacles;
    obstacles.widening_m = (excursion_cable + h) * std::sin(swing_bound) + settings.margin_m;
    for (const BlockedRegion& r : floor.regions) {
      if (too_tall(r)) obstacles.regions.push_back(&r);
    }
    const Reach reach{limits.rail_min_m, limits.rail_max_m, reach_y.runway_min_m, reach_y.runway_max_m};
    auto path = find_path(start, target, obstacles, reach, !runway, settings.max_legs, why_tall);
    if (!path) return path.error();
    const std::vector<Point>& points = path.value();

    // 1. The travel cable: the longest (up to the cap) whose load clears every region the load
    //    comes near along the route.
    double Lf = cable_cap;
    if (chosen) {
      for (const BlockedRegion& r : floor.regions) {
        if (too_tall(r)) continue;
        const Box near = widened(r, obstacles.widening_m);
        bool on_the_way = false;
        for (std::size_t i = 0; i + 1 < points.size(); ++i)
          on_the_way = on_the_way || meets(near, points[i], points[i + 1]);
        if (on_the_way) Lf = std::min(Lf, H - h - needed(r) - kCableRoundingM);
      }
      Lf = std::max(Lf, limits.cable_min_m);
    }

    // 2. The legs; the lift (lowering) of the first (last) travel leg becomes a hoist-only leg of
    //    its own where lifting while travelling would clip a region.
    bool hoist_first = false, hoist_last = false;
    std::vector<RouteLeg> legs;
    std::optional<Error> failed;
    for (int attempt = 0; attempt < 3; ++attempt) {
      legs.clear();
      failed.reset();
      std::vector<PlanarTask> tasks;
      const std::size_t n = points.size() - 1;
      const auto leg_task = [&](Point a, Point b, double from, double to) {
        return PlanarTask{a.x, a.y, b.x, b.y, from, Lf, to, task.pendulum_offset_m};
      };
      if (hoist_first && L0 != Lf) tasks.push_back(leg_task(start, start, L0, Lf));
      for (std::size_t i = 0; i < n; ++i) {
        tasks.push_back(leg_task(points[i], points[i + 1], i == 0 && !hoist_first ? L0 : Lf,
                                 i + 1 == n && !hoist_last ? L1 : Lf));
      }
      if (hoist_last && L1 != Lf) tasks.push_back(leg_task(target, target, Lf, L1));
      if (tasks.empty()) tasks.push_back(leg_task(start, target, L0, L1));  // no travel: hoist only
      double t = 0.0;
      for (const PlanarTask& leg_spec : tasks) {
        const Expected<PathPlan>& planned = plan_leg(leg_spec);
        if (!planned) return planned.error();
        RouteLeg leg{leg_spec, planned->plan(), planned->trajectory(), planned->frame(), t};
        t += leg.duration_s();
        legs.push_back(std::move(leg));
      }
      // Which end clips a region (a leg that travels and hoists)?
      bool retry = false;
      const auto first_travel =
          std::find_if(legs.begin(), legs.end(), [](const RouteLeg& l) { return !hoist_only(l); });
      const auto last_travel =
          std::find_if(legs.rbegin(), legs.rend(), [](const RouteLeg& l) { return !hoist_only(l); });
      if (first_travel != legs.end()) {
        std::vector<const RouteLeg*> ends{&*first_travel};
        if (&*last_travel != &*first_travel) ends.push_back(&*last_travel);
        for (const RouteLeg* leg : ends) {
          const auto v = check_clearance(floor, leg_samples(*leg), h);
          if (!v) continue;
          // The first violation: in the lift (stage 1 of the first travel leg) or the lowering
          // (stage 3 of the last); anywhere else the hoist is not to blame.
          const bool lifting = leg == &*first_travel && !hoist_first && v->time_s <= leg->trajectory.tf1_s();
          const bool lowering = leg == &*last_travel && !hoist_last && v->time_s >= leg->trajectory.tf2_s();
          if (lifting) {
            hoist_first = retry = true;
          } else if (lowering) {
            hoist_last = retry = true;
          } else {
            failed = Error{"no_route", "the route does not clear the floor: " + v->text()};
          }
        }
      }
      if (!retry) break;
    }
    if (failed) {
      last_error = *failed;
      swing_bound = std::min(limits.swing_limit_rad, 2.0 * swing_bound);
      continue;
    }
    double peak = 0.0;
    for (const RouteLeg& leg : legs) peak = std::max(peak, leg.plan.peak_swing_rad);
    if (peak > swing_bound * (1.0 + 1e-9) && swing_bound < limits.swing_limit_rad) {
      swing_bound = with_reserve(peak);
      continue;
    }

    RoutePlan route;
    route.legs_ = std::move(legs);
    route.travel_cable_m_ = Lf;
    route.duration_s_ = route.stop_duration_s_ = end_of(route.legs_.back());
    // 3. The whole route against the floor.
    {
      const auto samples = route.samples(kCheckPeriodS);
      if (const auto v = check_clearance(floor, samples, h)) {
        last_error = Error{"no_route", "the route does not clear the floor: " + v->text()};
        swing_bound = std::min(limits.swing_limit_rad, 2.0 * swing_bound);
        continue;
      }
      route.min_clearance_m_ = min_clearance_m(floor, samples, h);
    }
    if (!settings.blend_corners || route.legs_.size() < 2) return route;

    // 4. Blending: each corner between two travel legs in turn, the next leg started earlier by
    //    the largest overlap (bisection) at which the route so far keeps each axis's speed limit
    //    and the swing limit, clears the floor and leaves a residual swing within its share of
    //    kBlendResidualRad, in the exact 3-D model.
    std::vector<RouteLeg> blended = route.legs_;
    const ExactSwing exact(blended, task.pendulum_offset_m, limits.gravity_mps2);
    std::vector<std::size_t> corners;
    for (std::size_t k = 0; k + 1 < blended.size(); ++k) {
      if (!hoist_only(blended[k]) && !hoist_only(blended[k + 1])) corners.push_back(k);
    }
    const double budget =
        corners.empty() ? 0.0 : 0.5 * kBlendResidualRad / static_cast<double>(corners.size());
    const double vx_max = limits.trolley_speed_max_mps * (1.0 + 1e-9);
    const double vy_max = runway ? runway->bridge_speed_max_mps * (1.0 + 1e-9) : kInf;
    double t_now = 0.0;
    Swing3D s_now;
    PlanarSample k_now = drive(blended, 0.0);
    const auto shift_after = [&](std::size_t k) {
      for (std::size_t j = k + 1; j < blended.size(); ++j) blended[j].start_s = end_of(blended[j - 1]);
    };
    for (std::size_t c = 0; c < corners.size(); ++c) {
      const std::size_t k = corners[c];
      const RouteLeg& before = blended[k];
      const RouteLeg& after = blended[k + 1];
      const double overlap_max =
          std::min(before.duration_s() - before.trajectory.tf2_s(), after.trajectory.tf1_s());
      const double window_s = end_of(before) - overlap_max;
      // The exact swing up to where this corner's overlap can begin (the route before it fixed).
      while (t_now < window_s) {
        const double step = std::min(kSearchStepS, window_s - t_now);
        s_now = exact.step(t_now, s_now, step, k_now);
        t_now += step;
      }
      const double allowed = budget * static_cast<double>(c + 1);
      const double end_before = end_of(before);
      // An overlap is judged over the overlap itself: the speeds, the swing and the floor while
      // both legs run, and at its end the deviation of the exact swing from the next leg's own
      // (exact on its own, so what is left of the deviation then swings on freely).
      const auto feasible = [&](double overlap) {
        blended[k + 1].start_s = end_before - overlap;
        shift_after(k + 1);
        const double until = end_before;
        double t = t_now;
        Swing3D s = s_now;
        PlanarSample kin = k_now;
        std::vector<PlanarSample> window{with_swing(kin, s)};
        while (t < until) {
          const double step = std::min(kSearchStepS, until - t);
          s = exact.step(t, s, step, kin);
          t += step;
          if (std::abs(kin.xd_mps) > vx_max || std::abs(kin.yd_mps) > vy_max ||
              sim::total_swing(s.tx, s.ty) > limits.swing_limit_rad) {
            return false;
          }
          window.push_back(with_swing(kin, s));
        }
        const RouteLeg& next = blended[k + 1];
        const PlanarSample own = next.frame.map(next.trajectory.at(until - next.start_s));
        const Swing3D planned{own.theta_x_rad, own.theta_xd_radps, own.theta_y_rad, own.theta_yd_radps};
        return exact.residual(s, kin, planned) <= allowed && !check_clearance(floor, window, h);
      };
      double lo = 0.0, hi = overlap_max;
      if (overlap_max > 0.0 && !feasible(hi)) {
        for (int i = 0; i < kOverlapSteps; ++i) {
          const double mid = 0.5 * (lo + hi);
          (feasible(mid) ? lo : hi) = mid;
        }
      } else {
        lo = hi;
      }
      blended[k + 1].start_s = end_before - lo;
      shift_after(k + 1);
    }

    // 5. The blended route sampled in the exact model; kept when it still clears and ends within
    //    kBlendResidualRad. Else the overlaps are halved, and halved again, before the route
    //    stops at its corners.
    std::vector<double> overlaps(blended.size(), 0.0);  // leg j starts overlaps[j] before leg j − 1 ends
    for (std::size_t j = 1; j < blended.size(); ++j)
      overlaps[j] = end_of(blended[j - 1]) - blended[j].start_s;
    for (int halving = 0; halving <= kOverlapHalvings; ++halving) {
      for (std::size_t j = 1; j < blended.size(); ++j) {
        blended[j].start_s = end_of(blended[j - 1]) - overlaps[j] * std::ldexp(1.0, -halving);
      }
      const double duration = end_of(blended.back());
      if (!(duration < route.duration_s_)) break;
      std::vector<PlanarSample> samples;
      samples.reserve(static_cast<std::size_t>(duration / kExactStepS) + 2);
      Swing3D s;
      PlanarSample kin = drive(blended, 0.0);
      samples.push_back(with_swing(kin, s));
      const std::size_t steps = static_cast<std::size_t>(std::ceil(duration / kExactStepS - 1e-9));
      const double dt = steps > 0 ? duration / static_cast<double>(steps) : 0.0;
      for (std::size_t i = 0; i < steps; ++i) {
        s = exact.step(static_cast<double>(i) * dt, s, dt, kin);
        samples.push_back(with_swing(kin, s));
      }
      if (exact.residual(s, kin) < kBlendResidualRad && !check_clearance(floor, samples, h)) {
        route.min_clearance_m_ = min_clearance_m(floor, samples, h);
        route.legs_ = std::move(blended);
        route.duration_s_ = duration;
        route.blended_ = true;
        route.exact_ = std::move(samples);
        route.exact_dt_s_ = dt;
        break;
      }
    }
    return route;
  }
  return last_error;
}

PlanarSample RoutePlan::at(double time_s) const {
  if (legs_.empty()) return PlanarSample{};
  const double t = std::clamp(std::isnan(time_s) ? 0.0 : time_s, 0.0, duration_s_);
  PlanarSample out = superpose(legs_, t);
  if (!blended_ || exact_.empty()) return out;
  const std::size_t last = exact_.size() - 1;
  const double u = exact_dt_s_ > 0.0 ? t / exact_dt_s_ : 0.0;
  const std::size_t i = std::min(last > 0 ? last - 1 : 0, static_cast<std::size_t>(u));
  const std::size_t j = std::min(last, i + 1);
  const double w = std::clamp(u - static_cast<double>(i), 0.0, 1.0);
  const auto lerp = [w](double a, double b) { return a + w * (b - a); };
  const PlanarSample& a = exact_[i];
  const PlanarSample& b = exact_[j];
  out.theta_x_rad = lerp(a.theta_x_rad, b.theta_x_rad);
  out.theta_y_rad = lerp(a.theta_y_rad, b.theta_y_rad);
  out.theta_xd_radps = lerp(a.theta_xd_radps, b.theta_xd_radps);
  out.theta_yd_radps = lerp(a.theta_yd_radps, b.theta_yd_radps);
  out.swing_rad = sim::total_swing(out.theta_x_rad, out.theta_y_rad);
  out.swing_rate_radps = total_swing_rate(out);
  return out;
}

std::vector<PlanarSample> RoutePlan::samples(double period_s) const {
  std::vector<PlanarSample> out;
  if (!(period_s > 0.0)) period_s = duration_s_ > 0.0 ? duration_s_ : 1.0;
  const std::size_t n = static_cast<std::size_t>(std::floor(duration_s_ / period_s));
  out.reserve(n + 2);
  for (std::size_t i = 0; i <= n; ++i) out.push_back(at(static_cast<double>(i) * period_s));
  if (out.back().time_s < duration_s_) out.push_back(at(duration_s_));
  return out;
}

std::vector<std::pair<double, double>> RoutePlan::waypoints() const {
  std::vector<std::pair<double, double>> out;
  if (legs_.empty()) return out;
  out.emplace_back(legs_.front().task.start_x_m, legs_.front().task.start_y_m);
  for (const RouteLeg& leg : legs_) {
    const std::pair<double, double> end{leg.task.target_x_m, leg.task.target_y_m};
    if (end != out.back()) out.push_back(end);
  }
  if (out.size() == 1) out.push_back(out.front());  // no travel: start and target coincide
  return out;
}

}  // namespace crane::plan
