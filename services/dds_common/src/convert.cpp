#include "crane/dds/convert.h"

#include "crane/util/interface_bounds.h"
#include "crane/util/text.h"

#include <algorithm>
#include <chrono>
#include <unistd.h>
#include <cmath>

namespace crane::dds {

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

double mono_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string process_id() {
  // A heartbeat key is a string<64>: at most kIdBytes (63) bytes of clean text
  // (crane/util/interface_bounds.h). The pid is kept whole; a long host name is cut, and any byte
  // that is not printable ASCII becomes '_'.
  char buffer[256] = {};
  std::string host = gethostname(buffer, sizeof buffer - 1) == 0 ? std::string(buffer) : std::string();
  if (host.empty()) host = "host";
  for (char& c : host) {
    if (c < 0x21 || c > 0x7e) c = '_';
  }
  const std::string pid = "-" + std::to_string(getpid());
  return host.substr(0, crane::bounds::kIdBytes - pid.size()) + pid;
}

crane_dds::RampParameters to_idl(const plan::RampShape& s) {
  crane_dds::RampParameters r;
  r.duration_s(s.duration_s);
  r.k(s.k);
  r.direction(s.direction);
  r.cable_from_m(s.cable_from_m);
  r.cable_to_m(s.cable_to_m);
  r.gravity_mps2(s.gravity_mps2);
  return r;
}

plan::RampShape from_idl(const crane_dds::RampParameters& r) {
  plan::RampShape s;
  s.duration_s = r.duration_s();
  s.k = r.k();
  s.direction = r.direction();
  s.cable_from_m = r.cable_from_m();
  s.cable_to_m = r.cable_to_m();
  s.gravity_mps2 = r.gravity_mps2();
  return s;
}

crane_dds::TrajectoryPoint to_idl(const plan::TrajectorySample& s) {
  crane_dds::TrajectoryPoint p;
  p.time_s(s.time_s);
  p.x_m(s.x_m);
  p.xd_mps(s.xd_mps);
  p.xdd_mps2(s.xdd_mps2);
  p.theta_rad(s.theta_rad);
  p.thetad_radps(s.thetad_radps);
  p.cable_m(s.cable_m);
  p.cabled_mps(s.cabled_mps);
  p.cabledd_mps2(s.cabledd_mps2);
  return p;
}

crane_dds::TrajectoryPoint to_idl(const plan::PlanarSample& s) {
  crane_dds::TrajectoryPoint p;
  p.time_s(s.time_s);
  p.x_m(s.x_m);
  p.xd_mps(s.xd_mps);
  p.xdd_mps2(s.xdd_mps2);
  p.theta_rad(s.theta_x_rad);
  p.thetad_radps(s.theta_xd_radps);
  p.cable_m(s.cable_m);
  p.cabled_mps(s.cabled_mps);
  p.cabledd_mps2(s.cabledd_mps2);
  p.y_m(s.y_m);
  p.yd_mps(s.yd_mps);
  p.ydd_mps2(s.ydd_mps2);
  p.theta_y_rad(s.theta_y_rad);
  p.theta_y_rate_radps(s.theta_yd_radps);
  return p;
}

crane_dds::ControllerState to_idl(ControllerState state) {
  switch (state) {
    case ControllerState::kIdle:
      return crane_dds::CONTROLLER_IDLE;
    case ControllerState::kTracking:
      return crane_dds::CONTROLLER_TRACKING;
    case ControllerState::kSettling:
      return crane_dds::CONTROLLER_SETTLING;
    case ControllerState::kDone:
      return crane_dds::CONTROLLER_DONE;
    case ControllerState::kStopping:
      return crane_dds::CONTROLLER_STOPPING;
    case ControllerState::kStopped:
      return crane_dds::CONTROLLER_STOPPED;
    case ControllerState::kFault:
      return crane_dds::CONTROLLER_FAULT;
    case ControllerState::kEmergencyStop:
      return crane_dds::CONTROLLER_EMERGENCY_STOP;
  }
  return crane_dds::CONTROLLER_FAULT;  // not an enumerator: never written by this core
}

crane_dds::MoveEnd to_idl(MoveEnd end) {
  switch (end) {
    case MoveEnd::kNone:
      return crane_dds::MOVE_END_NONE;
    case MoveEnd::kCompleted:
      return crane_dds::MOVE_END_COMPLETED;
    case MoveEnd::kStopped:
      return crane_dds::MOVE_END_STOPPED;
    case MoveEnd::kAbandoned:
      return crane_dds::MOVE_END_ABANDONED;
  }
  return crane_dds::MOVE_END_NONE;  // not an enumerator: never written by this core
}

std::optional<ControllerState> from_idl(crane_dds::ControllerState state) {
  switch (state) {
    case crane_dds::CONTROLLER_IDLE:
      return ControllerState::kIdle;
    case crane_dds::CONTROLLER_TRACKING:
      return ControllerState::kTracking;
    case crane_dds::CONTROLLER_SETTLING:
      return ControllerState::kSettling;
    case crane_dds::CONTROLLER_DONE:
      return ControllerState::kDone;
    case crane_dds::CONTROLLER_STOPPING:
      return ControllerState::kStopping;
    case crane_dds::CONTROLLER_STOPPED:
      return ControllerState::kStopped;
    case crane_dds::CONTROLLER_FAULT:
      return ControllerState::kFault;
    case crane_dds::CONTROLLER_EMERGENCY_STOP:
      return ControllerState::kEmergencyStop;
  }
  return std::nullopt;
}

std::optional<MoveEnd> from_idl(crane_dds::MoveEnd end) {
  switch (end) {
    case crane_dds::MOVE_END_NONE:
      return MoveEnd::kNone;
    case crane_dds::MOVE_END_COMPLETED:
      return MoveEnd::kCompleted;
    case crane_dds::MOVE_END_STOPPED:
      return MoveEnd::kStopped;
    case crane_dds::MOVE_END_ABANDONED:
      return MoveEnd::kAbandoned;
  }
  return std::nullopt;
}

plan::Task task_of(const crane_dds::Plan& p) {
  plan::Task t;
  if (p.along_path()) {
    t.start_m = 0.0;
    t.target_m = std::hypot(p.target_position_m() - p.start_position_m(),
                            p.target_bridge_position_m() - p.start_bridge_position_m());
  } else {
    t.start_m = p.start_position_m();
    t.target_m = p.target_position_m();
  }
  t.cable_start_m = p.cable_start_m();
  t.cable_travel_m = p.cable_travel_m();
  t.cable_end_m = p.cable_end_m();
  return t;
}

std::optional<plan::PathFrame> path_of(const crane_dds::Plan& p) {
  if (!p.along_path()) return std::nullopt;
  return plan::PathFrame::between(p.start_position_m(), p.start_bridge_position_m(), p.target_position_m(),
                                  p.target_bridge_position_m());
}

plan::PlanarTask planar_task_of(const crane_dds::PlanRequest& r) {
  plan::PlanarTask t;
  t.start_x_m = r.start_position_m();
  t.start_y_m = r.start_bridge_position_m();
  t.target_x_m = r.target_position_m();
  t.target_y_m = r.target_bridge_position_m();
  t.cable_start_m = r.cable_start_m();
  t.cable_travel_m = r.cable_travel_m();
  t.cable_end_m = r.cable_end_m();
  return t;
}

plan::Task task_of(const crane_dds::PlanRequest& r) {
  plan::Task t;
  t.start_m = r.start_position_m();
  t.target_m = r.target_position_m();
  t.cable_start_m = r.cable_start_m();
  t.cable_travel_m = r.cable_travel_m();
  t.cable_end_m = r.cable_end_m();
  return t;
}

namespace {

/// The parameters of `plan` (planned on `task`) into `out`, and the sampling period that keeps
/// the samples within `max_samples`.
double fill_parameters(crane_dds::Plan& out, const plan::Task& task, const plan::Plan& plan,
                       const plan::Trajectory& trajectory, double period_s, int max_samples) {
  out.feasible(true);
  out.cable_start_m(task.cable_start_m);
  out.cable_travel_m(task.cable_travel_m);
  out.cable_end_m(task.cable_end_m);
  out.accel(to_idl(plan.accel));
  out.decel(to_idl(plan.decel));
  out.objective(plan.objective);
  out.duration_s(plan.duration_s);
  out.peak_swing_rad(plan.peak_swing_rad);
  out.cruise_speed_mps(plan.cruise_speed_mps);
  out.evaluations(plan.evaluations);
  out.tf1_s(trajectory.tf1_s());
  out.tf2_s(trajectory.tf2_s());
  const double duration = trajectory.duration_s();
  double period = period_s;
  if (duration / period + 1 > max_samples) period = duration / (max_samples - 1);
  out.sample_period_s(period);
  return period;
}

/// The samples of `point(t)` every `period` from 0 to `duration` inclusive into `out`.
template <typename PointAt>
void fill_samples(crane_dds::Plan& out, double duration, double period, const PointAt& point) {
  const int n = static_cast<int>(std::floor(duration / period + 1e-9)) + 1;
  auto& samples = out.samples();
  samples.clear();
  samples.reserve(n + 1);
  for (int i = 0; i < n; ++i) samples.push_back(point(i * period));
  if (samples.empty() || samples.back().time_s() < duration) samples.push_back(point(duration));
}

}  // namespace

void fill_plan(crane_dds::Plan& out, const plan::Task& task, const plan::Plan& plan, double period_s,
               int max_samples) {
  const plan::Trajectory trajectory = plan::make_trajectory(task, plan);
  const double period = fill_parameters(out, task, plan, trajectory, period_s, max_samples);
  out.start_position_m(task.start_m);
  out.target_position_m(task.target_m);
  fill_samples(out, trajectory.duration_s(), period, [&](double t) { return to_idl(trajectory.at(t)); });
}

void fill_path_plan(crane_dds::Plan& out, const plan::PathPlan& path, const plan::PlanarTask& task,
                    double bridge_speed_max_mps, double period_s, int max_samples) {
  const plan::Task along = path.trajectory().task();
  const double period = fill_parameters(out, along, path.plan(), path.trajectory(), period_s, max_samples);
  out.along_path(true);
  out.start_position_m(task.start_x_m);
  out.target_position_m(task.target_x_m);
  out.start_bridge_position_m(task.start_y_m);
  out.target_bridge_position_m(task.target_y_m);
  out.bridge_speed_max_mps(bridge_speed_max_mps);
  fill_samples(out, path.trajectory().duration_s(), period, [&](double t) { return to_idl(path.at(t)); });
}

plan::Plan core_plan(const crane_dds::Plan& p) {
  plan::Plan plan;
  plan.accel = from_idl(p.accel());
  plan.decel = from_idl(p.decel());
  plan.objective = p.objective();
  plan.duration_s = p.duration_s();
  plan.peak_swing_rad = p.peak_swing_rad();
  plan.cruise_speed_mps = p.cruise_speed_mps();
  plan.evaluations = p.evaluations();
  return plan;
}

plan::Task task_of(const crane_dds::RouteLeg& leg, bool along_path) {
  plan::Task t;
  if (along_path) {
    t.start_m = 0.0;
    t.target_m = std::hypot(leg.target_position_m() - leg.start_position_m(),
                            leg.target_bridge_position_m() - leg.start_bridge_position_m());
  } else {
    t.start_m = leg.start_position_m();
    t.target_m = leg.target_position_m();
  }
  t.cable_start_m = leg.cable_start_m();
  t.cable_travel_m = leg.cable_travel_m();
  t.cable_end_m = leg.cable_end_m();
  return t;
}

std::optional<plan::PathFrame> path_of(const crane_dds::RouteLeg& leg, bool along_path) {
  if (!along_path) return std::nullopt;
  return plan::PathFrame::between(leg.start_position_m(), leg.start_bridge_position_m(), leg.target_position_m(),
                                  leg.target_bridge_position_m());
}

plan::Plan core_plan(const crane_dds::RouteLeg& leg) {
  plan::Plan plan;
  plan.accel = from_idl(leg.accel());
  plan.decel = from_idl(leg.decel());
  plan.duration_s = leg.duration_s();
  return plan;
}

crane_dds::RouteLeg to_idl(const plan::RouteLeg& leg) {
  crane_dds::RouteLeg out;
  out.start_position_m(leg.task.start_x_m);
  out.start_bridge_position_m(leg.task.start_y_m);
  out.target_position_m(leg.task.target_x_m);
  out.target_bridge_position_m(leg.task.target_y_m);
  out.cable_start_m(leg.task.cable_start_m);
  out.cable_travel_m(leg.task.cable_travel_m);
  out.cable_end_m(leg.task.cable_end_m);
  out.accel(to_idl(leg.plan.accel));
  out.decel(to_idl(leg.plan.decel));
  out.start_time_s(leg.start_s);
  out.duration_s(leg.duration_s());
  return out;
}

void fill_route_plan(crane_dds::Plan& out, const plan::RoutePlan& route, double bridge_speed_max_mps, double period_s,
                     int max_samples) {
  const auto& legs = route.legs();
  const plan::RouteLeg& first = legs.front();
  const plan::RouteLeg& last = legs.back();
  if (legs.size() == 1) {
    if (bridge_speed_max_mps > 0.0) {
      const plan::Task along = first.trajectory.task();
      const double period = fill_parameters(out, along, first.plan, first.trajectory, period_s, max_samples);
      out.along_path(true);
      out.start_position_m(first.task.start_x_m);
      out.target_position_m(first.task.target_x_m);
      out.start_bridge_position_m(first.task.start_y_m);
      out.target_bridge_position_m(first.task.target_y_m);
      out.bridge_speed_max_mps(bridge_speed_max_mps);
      fill_samples(out, first.duration_s(), period, [&](double t) { return to_idl(route.at(t)); });
    } else {
      fill_plan(out, first.trajectory.task(), first.plan, period_s, max_samples);
    }
    return;
  }
  out.feasible(true);
  out.along_path(bridge_speed_max_mps > 0.0);
  out.bridge_speed_max_mps(bridge_speed_max_mps);
  out.start_position_m(first.task.start_x_m);
  out.start_bridge_position_m(first.task.start_y_m);
  out.target_position_m(last.task.target_x_m);
  out.target_bridge_position_m(last.task.target_y_m);
  out.cable_start_m(first.task.cable_start_m);
  out.cable_travel_m(route.travel_cable_m());
  out.cable_end_m(last.task.cable_end_m);
  out.accel(to_idl(first.plan.accel));
  out.decel(to_idl(last.plan.decel));
  double objective = 0.0, peak = 0.0, cruise = 0.0;
  int evaluations = 0;
  for (const auto& leg : legs) {
    objective += leg.plan.objective;
    peak = std::max(peak, leg.plan.peak_swing_rad);
    cruise = std::max(cruise, leg.plan.cruise_speed_mps);
    evaluations += leg.plan.evaluations;
    out.legs().push_back(to_idl(leg));
  }
  out.objective(objective);
  out.duration_s(route.duration_s());
  out.peak_swing_rad(peak);
  out.cruise_speed_mps(cruise);
  out.evaluations(evaluations);
  out.tf1_s(first.start_s + first.trajectory.tf1_s());
  out.tf2_s(last.start_s + last.trajectory.tf2_s());
  const double duration = route.duration_s();
  double period = period_s;
  if (duration / period + 1 > max_samples) period = duration / (max_samples - 1);
  out.sample_period_s(period);
  fill_samples(out, duration, period, [&](double t) { return to_idl(route.at(t)); });
}

std::string who_asked(const crane_dds::ResetCommand& r) {
  const std::string person = text::printable(r.person().to_string(), crane::bounds::kIdBytes);
  const std::string identity = text::printable(r.identity().to_string(), crane::bounds::kIdBytes);
  std::string who = person.empty() ? std::string() : "person '" + person + "'";
  if (!identity.empty()) who += (who.empty() ? "" : " as ") + std::string("identity '") + identity + "'";
  return who.empty() ? "nobody named" : who;
}

const char* to_string(crane_dds::JobState s) {
  switch (s) {
    case crane_dds::JOB_QUEUED:
      return "queued";
    case crane_dds::JOB_PLANNING:
      return "planning";
    case crane_dds::JOB_EXECUTING:
      return "executing";
    case crane_dds::JOB_SUCCEEDED:
      return "succeeded";
    case crane_dds::JOB_FAILED:
      return "failed";
    case crane_dds::JOB_REJECTED:
      return "rejected";
    case crane_dds::JOB_CANCELLED:
      return "cancelled";
  }
  return "unknown";
}

const char* to_string(crane_dds::ControllerState s) {
  switch (s) {
    case crane_dds::CONTROLLER_IDLE:
      return "idle";
    case crane_dds::CONTROLLER_TRACKING:
      return "tracking";
    case crane_dds::CONTROLLER_SETTLING:
      return "settling";
    case crane_dds::CONTROLLER_DONE:
      return "done";
    case crane_dds::CONTROLLER_STOPPING:
      return "stopping";
    case crane_dds::CONTROLLER_STOPPED:
      return "stopped";
    case crane_dds::CONTROLLER_FAULT:
      return "fault";
    case crane_dds::CONTROLLER_EMERGENCY_STOP:
      return "emergency_stop";
  }
  return "unknown";
}

bool is_final(crane_dds::JobState s) {
  return s == crane_dds::JOB_SUCCEEDED || s == crane_dds::JOB_FAILED || s == crane_dds::JOB_REJECTED ||
         s == crane_dds::JOB_CANCELLED;
}

}  // namespace crane::dds
