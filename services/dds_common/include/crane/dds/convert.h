#pragma once
// Mapping between the IDL types (crane_dds::*) and the core types (crane::*), and clocks.

#include <cstdint>
#include <optional>
#include <string>

#include "crane/model/crane_states.h"
#include "crane/plan/path_plan.h"
#include "crane/plan/planner.h"
#include "crane/plan/route.h"
#include "crane/plan/task.h"
#include "crane/plan/trajectory.h"
#include "crane_dds/crane.h"

namespace crane::dds {

/// Wall-clock time, UNIX-epoch nanoseconds (the *_ns fields of the IDL).
std::int64_t wall_ns();
/// Monotonic time in seconds (for rates and timeouts inside one process).
double mono_s();
/// This process as "<host>-<pid>": the key of a component's heartbeat (planner, dispatcher).
/// At most 63 bytes of printable ASCII (a string<64>): a long host name is cut, the pid kept.
std::string process_id();

crane_dds::RampParameters to_idl(const plan::RampShape& shape);
plan::RampShape from_idl(const crane_dds::RampParameters& ramp);
crane_dds::TrajectoryPoint to_idl(const plan::TrajectorySample& sample);
/// A point of a move in the plane (x, theta: the trolley's axis and theta_x; y, theta_y: the
/// bridge's).
crane_dds::TrajectoryPoint to_idl(const plan::PlanarSample& sample);

/// A controller's state and a move's end, core <-> IDL: the only mapping of these enums (the
/// controller writes them, the dispatcher reads them). Exhaustive switches: a new enumerator on
/// either side fails the build (-Wswitch). From the IDL, a value outside its enum (a newer or a
/// broken writer) is nullopt.
crane_dds::ControllerState to_idl(ControllerState state);
crane_dds::MoveEnd to_idl(MoveEnd end);
std::optional<ControllerState> from_idl(crane_dds::ControllerState state);
std::optional<MoveEnd> from_idl(crane_dds::MoveEnd end);

/// The task a Plan or PlanRequest describes: for a plan along a path (a crane with a bridge),
/// the task along it (from 0 to the path's length, as its ramps are).
plan::Task task_of(const crane_dds::Plan& plan);
plan::Task task_of(const crane_dds::PlanRequest& request);
/// The path of a plan along one (along_path), or nullopt.
std::optional<plan::PathFrame> path_of(const crane_dds::Plan& plan);
/// The move in the plane a PlanRequest describes (a crane with a bridge).
plan::PlanarTask planar_task_of(const crane_dds::PlanRequest& request);

/// Fills the parameters and the sampled reference of `out` from a core plan (feasible = true).
/// Samples every `period_s` from 0 to the end inclusive; the period grows if the move would
/// need more than `max_samples` points.
void fill_plan(crane_dds::Plan& out, const plan::Task& task, const plan::Plan& plan, double period_s,
               int max_samples = 4000);
/// Same for a move in the plane planned along its path: the ramps along it, the task's points of
/// the plane, the bridge's speed limit, the samples on both axes.
void fill_path_plan(crane_dds::Plan& out, const plan::PathPlan& path, const plan::PlanarTask& task,
                    double bridge_speed_max_mps, double period_s, int max_samples = 4000);
/// The core plan a feasible IDL Plan carries (enough for make_trajectory).
plan::Plan core_plan(const crane_dds::Plan& plan);

/// One leg of a route (Plan.legs): its task along its own path (along_path: from 0 to the leg's
/// length) or along x, its path, its ramps as a core plan, and a core leg to the IDL.
plan::Task task_of(const crane_dds::RouteLeg& leg, bool along_path);
std::optional<plan::PathFrame> path_of(const crane_dds::RouteLeg& leg, bool along_path);
plan::Plan core_plan(const crane_dds::RouteLeg& leg);
crane_dds::RouteLeg to_idl(const plan::RouteLeg& leg);
/// Fills `out` from a route (feasible = true): a route of one leg as fill_path_plan / fill_plan
/// fill that leg's plan (legs empty), a route of several with its legs, the first leg's
/// acceleration ramp and the last's deceleration ramp, the whole route's figures and samples.
/// `bridge_speed_max_mps` 0: a crane without a bridge.
void fill_route_plan(crane_dds::Plan& out, const plan::RoutePlan& route, double bridge_speed_max_mps, double period_s,
                     int max_samples = 4000);

/// Who asked for a reset, for the safety log: "person 'NAME' as identity 'ROLE'" (each part
/// only when given, escaped; "nobody named" when neither is).
std::string who_asked(const crane_dds::ResetCommand& reset);

const char* to_string(crane_dds::JobState state);
const char* to_string(crane_dds::ControllerState state);
bool is_final(crane_dds::JobState state);

}  // namespace crane::dds
