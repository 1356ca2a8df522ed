#include "crane/dds/validate.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <string_view>
#include <utility>

#include "crane/plan/planner.h"
#include "crane/util/text.h"
#include "crane/dds/convert.h"

namespace crane::dds {
namespace {

using namespace bounds;

/// Checks the fields of one sample in order and keeps the first failure. Every check is a no-op
/// once a field has failed, so a validate() function reads as the list of its fields.
class Checker {
 public:
  explicit Checker(const char* type) : type_(type) {}

  /// A bounded IDL string: clean text, at most N - 1 bytes (see validate.h, the N-1 rule).
  template <std::size_t N>
  void text(const char* field, const eprosima::fastrtps::fixed_string<N>& value, bool allow_empty,
            const char* code = "bad_field") {
    text(field, std::string_view(value.c_str()), N, allow_empty, code);
  }
  void text(const char* field, std::string_view value, std::size_t bound, bool allow_empty,
            const char* code = "bad_field") {
    if (error_) return;
    const auto problem = crane::text::text_problem(value, bound - 1, allow_empty);
    if (!problem) return;
    std::string what;
    if (*problem == "empty") {
      what = "must not be empty";
    } else if (*problem == "too_long") {
      what = std::to_string(value.size()) + " bytes, at most " + std::to_string(bound - 1) +
             " allowed (a string<" + std::to_string(bound) + "> at its bound may have been cut)";
    } else if (*problem == "invalid_utf8") {
      what = "not valid UTF-8";
    } else {
      what = "holds a control character";
    }
    fail(code, field, what + ": '" + crane::text::printable(value, 40) + "'");
  }

  /// A finite number in [lo, hi].
  void number(const char* field, double value, double lo, double hi) {
    if (error_ || !finite(field, value)) return;
    if (!(value >= lo && value <= hi))
      fail("bad_field", field,
           text::number(value, 9) + " is outside [" + text::number(lo, 9) + ", " + text::number(hi, 9) + "]");
  }
  /// A finite number in (0, hi].
  void positive(const char* field, double value, double hi) {
    if (error_ || !finite(field, value)) return;
    if (!(value > 0.0 && value <= hi))
      fail("bad_field", field, text::number(value, 9) + " is outside (0, " + text::number(hi, 9) + "]");
  }
  /// |value| <= bound.
  void magnitude(const char* field, double value, double bound) { number(field, value, -bound, bound); }
  /// A finite number in [0, hi).
  void below(const char* field, double value, double hi) {
    if (error_ || !finite(field, value)) return;
    if (!(value >= 0.0 && value < hi))
      fail("bad_field", field, text::number(value, 9) + " is outside [0, " + text::number(hi, 9) + ")");
  }
  /// |value| < bound.
  void magnitude_below(const char* field, double value, double bound) {
    if (error_ || !finite(field, value)) return;
    if (!(std::abs(value) < bound))
      fail("bad_field", field, "|" + text::number(value, 9) + "| is not below " + text::number(bound, 9));
  }
  /// Any finite number (the fields of a part marked not valid).
  bool finite(const char* field, double value) {
    if (error_) return false;
    if (std::isfinite(value)) return true;
    fail("bad_field", field, "not a finite number (" + text::number(value, 9) + ")");
    return false;
  }
  /// Every one of `fields` finite.
  void finite_all(std::initializer_list<std::pair<const char*, double>> fields) {
    for (const auto& [field, value] : fields) finite(field, value);
  }
  /// An integer in [lo, hi] (counters, enums, priorities).
  void integer(const char* field, long long value, long long lo, long long hi) {
    if (error_) return;
    if (value < lo || value > hi) {
      fail("bad_field", field,
           std::to_string(value) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
  }
  /// An IDL enum (fixed underlying type uint32_t: any 32-bit value can arrive).
  void enumeration(const char* field, std::uint32_t value, std::uint32_t last) {
    if (error_) return;
    if (value > last)
      fail("bad_field", field,
           std::to_string(value) + " is not a value of the enum (0.." + std::to_string(last) + ")");
  }
  /// A counter that starts at 1.
  void counter(const char* field, std::uint64_t value) {
    if (error_) return;
    if (value == 0) fail("bad_field", field, "0, counts from 1");
  }
  /// A wall-clock stamp: >= 0, at most kFutureStampNs ahead of this host's clock.
  void stamp(const char* field, std::int64_t ns) {
    if (error_) return;
    if (ns < 0) {
      fail("bad_field", field, std::to_string(ns) + " ns is before 1970");
    } else if (ns > wall_ns() + kFutureStampNs) {
      fail("bad_field", field, std::to_string(ns) + " ns is more than 24 h ahead of this host's clock");
    }
  }
  void require(bool condition, const char* field, const std::string& what) {
    if (!error_ && !condition) fail("bad_field", field, what);
  }

  /// Fields checked from now on belong to element `index` of the sequence `sequence`.
  void element(const char* sequence, std::size_t index) {
    sequence_ = sequence;
    index_ = index;
  }
  void end_element() { sequence_ = nullptr; }

  bool failed() const { return error_.has_value(); }
  std::optional<Error> result() { return std::move(error_); }

 private:
  void fail(const char* code, const char* field, const std::string& what) {
    std::string name = type_;
    name += '.';
    if (sequence_ != nullptr) {
      name += sequence_;
      name += '[' + std::to_string(index_) + ']';
      if (*field != '\0') name += '.';
    }
    name += field;
    // At most 255 bytes: the message fits a reason_text (string<256>) as it is.
    error_ = Error{code, crane::text::fit(name + ": " + what, kTextBytes)};
  }

  const char* type_;
  const char* sequence_ = nullptr;
  std::size_t index_ = 0;
  std::optional<Error> error_;
};

void check_ramp(Checker& c, const char* prefix, const crane_dds::RampParameters& r) {
  const std::string p(prefix);
  const std::string duration = p + ".duration_s", k = p + ".k", direction = p + ".direction",
                    from = p + ".cable_from_m", to = p + ".cable_to_m", gravity = p + ".gravity_mps2";
  c.number(duration.c_str(), r.duration_s(), 0.0, kDurationS);
  c.require(r.duration_s() == 0.0 || r.duration_s() >= kMinRampS, duration.c_str(),
            text::number(r.duration_s(), 9) + " s: a ramp lasts 0 or at least " + text::number(kMinRampS, 9) +
                " s");
  c.number(k.c_str(), r.k(), 0.0, std::numeric_limits<double>::max());
  c.require(r.direction() == 1.0 || r.direction() == -1.0, direction.c_str(),
            text::number(r.direction(), 9) + ", must be exactly +1 or -1");
  c.positive(from.c_str(), r.cable_from_m(), kCableM);
  c.positive(to.c_str(), r.cable_to_m(), kCableM);
  c.positive(gravity.c_str(), r.gravity_mps2(), kGravityMps2);
  if (c.failed()) return;
  const double t3 = r.duration_s() * r.duration_s() * r.duration_s();
  const double peak = r.k() * t3 * t3 / 64.0;  // |theta|max of the ramp
  c.require(peak < kPlannedSwingRad, k.c_str(),
            "the ramp's peak swing k T^6 / 64 = " + text::number(peak, 9) + " rad is not below pi/2");
}

void check_ramp_finite(Checker& c, const char* prefix, const crane_dds::RampParameters& r) {
  const std::string p(prefix);
  const std::string duration = p + ".duration_s", k = p + ".k", direction = p + ".direction",
                    from = p + ".cable_from_m", to = p + ".cable_to_m", gravity = p + ".gravity_mps2";
  c.finite_all({{duration.c_str(), r.duration_s()},
                {k.c_str(), r.k()},
                {direction.c_str(), r.direction()},
                {from.c_str(), r.cable_from_m()},
                {to.c_str(), r.cable_to_m()},
                {gravity.c_str(), r.gravity_mps2()}});
}

/// Two stage times agree when they differ by at most 1e-3 relative (1e-3 s for short ones).
bool agree(double a, double b) {
  return std::abs(a - b) <= 1e-3 * std::max(1.0, std::max(std::abs(a), std::abs(b)));
}

/// The trajectory a feasible plan defines exists and matches the plan's own stage times.
void check_trajectory_of(Checker& c, const crane_dds::Plan& p) {
  if (c.failed()) return;
  const plan::Trajectory trajectory = plan::make_trajectory(task_of(p), core_plan(p));
  const double tf1 = trajectory.tf1_s(), tf2 = trajectory.tf2_s(), total = trajectory.duration_s();
  const bool sane = std::isfinite(tf1) && std::isfinite(tf2) && std::isfinite(total) && tf1 >= 0.0 &&
                    tf2 >= tf1 && total >= tf2 && total <= kDurationS;
  c.require(sane && agree(tf1, p.tf1_s()) && agree(tf2, p.tf2_s()) && agree(total, p.duration_s()),
            "duration_s",
            "the ramps define stage times " + text::number(tf1, 9) + ", " + text::number(tf2, 9) + ", " +
                text::number(total, 9) + " s, the plan states " + text::number(p.tf1_s(), 9) + ", " +
                text::number(p.tf2_s(), 9) + ", " + text::number(p.duration_s(), 9) + " s");
}

/// The legs of a feasible route: each a swing-free move whose ramps point along it and define
/// its stated duration, each starting where the ones before it left the trolley (legs that
/// overlap superpose), none ending after the plan.
void check_legs(Checker& c, const crane_dds::Plan& p) {
  double x = p.start_position_m(), y = p.start_bridge_position_m();
  for (std::size_t i = 0; i < p.legs().size() && !c.failed(); ++i) {
    const auto& leg = p.legs()[i];
    c.element("legs", i);
    c.magnitude("start_position_m", leg.start_position_m(), kPositionM);
    c.magnitude("start_bridge_position_m", leg.start_bridge_position_m(), kPositionM);
    c.magnitude("target_position_m", leg.target_position_m(), kPositionM);
    c.magnitude("target_bridge_position_m", leg.target_bridge_position_m(), kPositionM);
    c.positive("cable_start_m", leg.cable_start_m(), kCableM);
    c.positive("cable_travel_m", leg.cable_travel_m(), kCableM);
    c.positive("cable_end_m", leg.cable_end_m(), kCableM);
    check_ramp(c, "accel", leg.accel());
    check_ramp(c, "decel", leg.decel());
    c.number("start_time_s", leg.start_time_s(), 0.0, kDurationS);
    c.number("duration_s", leg.duration_s(), 0.0, kDurationS);
    if (c.failed()) break;
    c.require(std::abs(leg.start_position_m() - x) <= 1e-6 && std::abs(leg.start_bridge_position_m() - y) <= 1e-6,
              "start_position_m", "does not start where the legs before it end");
    c.require(p.along_path() || (leg.start_bridge_position_m() == 0.0 && leg.target_bridge_position_m() == 0.0),
              "target_bridge_position_m", "a move of the bridge in a plan that is not along a path");
    const bool moving = p.along_path() ? (leg.start_position_m() != leg.target_position_m() ||
                                          leg.start_bridge_position_m() != leg.target_bridge_position_m())
                                       : leg.start_position_m() != leg.target_position_m();
    const double travel = !p.along_path() && leg.target_position_m() < leg.start_position_m() ? -1.0 : 1.0;
    c.require(!moving || leg.accel().direction() == travel, "accel.direction", "does not point towards the target");
    c.require(!moving || leg.decel().direction() == travel, "decel.direction", "does not point towards the target");
    c.require(!moving || (leg.accel().duration_s() > 0.0 && leg.decel().duration_s() > 0.0), "accel.duration_s",
              "0 for a leg that moves the trolley");
    if (c.failed()) break;
    const plan::Trajectory trajectory = plan::make_trajectory(task_of(leg, p.along_path()), core_plan(leg));
    const double total = trajectory.duration_s();
    c.require(std::isfinite(total) && agree(total, leg.duration_s()), "duration_s",
              "the ramps define " + text::number(total, 9) + " s, the leg states " +
                  text::number(leg.duration_s(), 9) + " s");
    c.require(leg.start_time_s() + leg.duration_s() <= p.duration_s() * (1.0 + 1e-9) + 1e-9, "start_time_s",
              "the leg ends after the plan");
    x = leg.target_position_m();
    y = leg.target_bridge_position_m();
  }
  c.end_element();
  c.require(std::abs(x - p.target_position_m()) <= 1e-6 && std::abs(y - p.target_bridge_position_m()) <= 1e-6,
            "target_position_m", "the legs do not end at the plan's target");
}

/// A job's plan summary (JobStatus.plan, StepReport.plan): in range once valid, numbers before.
void check_plan_summary(Checker& c, const std::string& prefix, const crane_dds::PlanSummary& plan) {
  const auto f = [&](const char* name) { return prefix + name; };
  if (plan.valid()) {
    c.number(f("duration_s").c_str(), plan.duration_s(), 0.0, kDurationS);
    c.below(f("peak_swing_rad").c_str(), plan.peak_swing_rad(), kPlannedSwingRad);
    c.number(f("cruise_speed_mps").c_str(), plan.cruise_speed_mps(), 0.0, kSpeedMps);
    c.number(f("objective").c_str(), plan.objective(), 0.0, kObjective);
    c.number(f("tf1_s").c_str(), plan.tf1_s(), 0.0, kDurationS);
    c.number(f("tf2_s").c_str(), plan.tf2_s(), 0.0, kDurationS);
  } else {
    c.finite_all({{f("duration_s").c_str(), plan.duration_s()},
                  {f("peak_swing_rad").c_str(), plan.peak_swing_rad()},
                  {f("cruise_speed_mps").c_str(), plan.cruise_speed_mps()},
                  {f("objective").c_str(), plan.objective()},
                  {f("tf1_s").c_str(), plan.tf1_s()},
                  {f("tf2_s").c_str(), plan.tf2_s()}});
  }
}

/// A move's measured outcome (JobStatus.outcome, StepReport.outcome): in range once valid,
/// numbers before.
void check_outcome(Checker& c, const std::string& prefix, const crane_dds::MoveOutcome& outcome) {
  const auto f = [&](const char* name) { return prefix + name; };
  if (outcome.valid()) {
    c.magnitude(f("final_position_m").c_str(), outcome.final_position_m(), kPositionM);
    c.number(f("final_position_error_m").c_str(), outcome.final_position_error_m(), 0.0, 2 * kPositionM);
    c.number(f("max_swing_rad").c_str(), outcome.max_swing_rad(), 0.0, kMeasuredSwingRad);
    c.number(f("residual_swing_rad").c_str(), outcome.residual_swing_rad(), 0.0, kMeasuredSwingRad);
    c.number(f("max_speed_mps").c_str(), outcome.max_speed_mps(), 0.0, kSpeedMps);
    c.number(f("telemetry_gap_max_s").c_str(), outcome.telemetry_gap_max_s(), 0.0, kDurationS);
    c.magnitude(f("final_bridge_position_m").c_str(), outcome.final_bridge_position_m(), kPositionM);
    c.number(f("max_bridge_speed_mps").c_str(), outcome.max_bridge_speed_mps(), 0.0, kSpeedMps);
  } else {
    c.finite_all({{f("final_position_m").c_str(), outcome.final_position_m()},
                  {f("final_position_error_m").c_str(), outcome.final_position_error_m()},
                  {f("max_swing_rad").c_str(), outcome.max_swing_rad()},
                  {f("residual_swing_rad").c_str(), outcome.residual_swing_rad()},
                  {f("max_speed_mps").c_str(), outcome.max_speed_mps()},
                  {f("telemetry_gap_max_s").c_str(), outcome.telemetry_gap_max_s()},
                  {f("final_bridge_position_m").c_str(), outcome.final_bridge_position_m()},
                  {f("max_bridge_speed_mps").c_str(), outcome.max_bridge_speed_mps()}});
  }
}

void check_point(Checker& c, const crane_dds::TrajectoryPoint& q) {
  c.number("time_s", q.time_s(), 0.0, kDurationS);
  c.magnitude("x_m", q.x_m(), kPositionM);
  c.magnitude("xd_mps", q.xd_mps(), kSpeedMps);
  c.magnitude("xdd_mps2", q.xdd_mps2(), kAccelMps2);
  c.magnitude_below("theta_rad", q.theta_rad(), kPlannedSwingRad);
  c.magnitude("thetad_radps", q.thetad_radps(), kSwingRateRadps);
  c.positive("cable_m", q.cable_m(), kCableM);
  c.magnitude("cabled_mps", q.cabled_mps(), kSpeedMps);
  c.magnitude("cabledd_mps2", q.cabledd_mps2(), kAccelMps2);
  c.magnitude("y_m", q.y_m(), kPositionM);
  c.magnitude("yd_mps", q.yd_mps(), kSpeedMps);
  c.magnitude("ydd_mps2", q.ydd_mps2(), kAccelMps2);
  c.magnitude_below("theta_y_rad", q.theta_y_rad(), kPlannedSwingRad);
  c.magnitude("theta_y_rate_radps", q.theta_y_rate_radps(), kSwingRateRadps);
}

}  // namespace

std::optional<Error> validate(const crane_dds::JobRequest& s) {
  Checker c("JobRequest");
  c.text("job_id", s.job_id(), false, "bad_job_id");
  c.text("crane_id", s.crane_id(), false, "bad_crane_id");
  c.text("from_location", s.from_location(), true);
  c.text("to_location", s.to_location(), true);
  const bool from = s.from_location().size() > 0, to = s.to_location().size() > 0;
  if (from || to) {
    // An order names both places; where and how high it travels follows from them.
    c.require(from && to, from ? "to_location" : "from_location",
              "an order names both locations (from_location and to_location), or neither");
    c.require(s.target_position_m() == 0.0 && s.target_bridge_position_m() == 0.0 && s.cable_travel_m() == 0.0 &&
                  s.cable_drop_m() == 0.0,
              "target_position_m", "an order takes its targets from its locations: target and cable fields must be 0");
  } else {
    c.magnitude("target_position_m", s.target_position_m(), kPositionM);
    c.positive("cable_travel_m", s.cable_travel_m(), kCableM);
    c.positive("cable_drop_m", s.cable_drop_m(), kCableM);
  }
  c.number("load_height_m", s.load_height_m(), 0.0, kCableM);  // 0 = the crane's load_height_m
  c.number("max_speed_mps", s.max_speed_mps(), 0.0, kSpeedMps);   // 0 = plant limit
  c.number("alpha_s_per_rad", s.alpha_s_per_rad(), 0.0, kAlpha);  // 0 = plant default
  c.integer("priority", s.priority(), -kPriority, kPriority);
  c.text("submitter", s.submitter(), true);
  c.number("payload_mass_kg", s.payload_mass_kg(), 0.0, kPayloadKg);  // 0 = plant model's
  c.magnitude("target_bridge_position_m", s.target_bridge_position_m(), kPositionM);
  return c.result();
}

std::optional<Error> validate(const crane_dds::JobStatus& s) {
  Checker c("JobStatus");
  c.text("job_id", s.job_id(), false, "bad_job_id");
  c.text("crane_id", s.crane_id(), true, "bad_crane_id");  // "" when the request's was unusable
  c.enumeration("state", s.state(), crane_dds::JOB_CANCELLED);
  c.text("reason_code", s.reason_code(), true);
  c.text("reason_text", s.reason_text(), true);
  c.number("progress", s.progress(), 0.0, 1.0);
  c.integer("queue_position", s.queue_position(), 0, kJobCount);
  c.stamp("submitted_ns", s.submitted_ns());
  c.stamp("started_ns", s.started_ns());
  c.stamp("finished_ns", s.finished_ns());
  c.magnitude("start_position_m", s.start_position_m(), kPositionM);
  c.magnitude("target_position_m", s.target_position_m(), kPositionM);
  c.magnitude("start_bridge_position_m", s.start_bridge_position_m(), kPositionM);
  c.magnitude("target_bridge_position_m", s.target_bridge_position_m(), kPositionM);
  check_plan_summary(c, "plan.", s.plan());
  check_outcome(c, "outcome.", s.outcome());
  c.text("from_location", s.from_location(), true);
  c.text("to_location", s.to_location(), true);
  c.enumeration("step", s.step(), crane_dds::STEP_DONE);
  c.integer("steps.size", static_cast<long long>(s.steps().size()), 0, kOrderSteps);
  for (std::size_t i = 0; i < s.steps().size() && !c.failed(); ++i) {
    const auto& step = s.steps()[i];
    c.element("steps", i);
    c.enumeration("step", step.step(), crane_dds::STEP_DONE);
    c.stamp("finished_ns", step.finished_ns());
    check_plan_summary(c, "plan.", step.plan());
    check_outcome(c, "outcome.", step.outcome());
  }
  c.end_element();
  return c.result();
}

std::optional<Error> validate(const crane_dds::StopCommand& s) {
  Checker c("StopCommand");
  c.text("crane_id", s.crane_id(), true, "bad_crane_id");  // "" = every crane
  c.enumeration("kind", s.kind(), crane_dds::STOP_EMERGENCY);
  // A cancel names its job; the other kinds carry no job ("" or an informational id).
  c.text("job_id", s.job_id(), s.kind() != crane_dds::STOP_CANCEL_JOB, "bad_job_id");
  c.text("submitter", s.submitter(), true);
  c.stamp("issued_ns", s.issued_ns());
  return c.result();
}

std::optional<Error> validate(const crane_dds::ResetCommand& s) {
  Checker c("ResetCommand");
  c.text("crane_id", s.crane_id(), false, "bad_crane_id");  // a reset names its crane
  c.text("identity", s.identity(), true);
  c.text("person", s.person(), true);
  c.stamp("issued_ns", s.issued_ns());
  return c.result();
}

std::optional<Error> validate(const crane_dds::PlanRequest& s) {
  Checker c("PlanRequest");
  c.text("job_id", s.job_id(), false, "bad_job_id");
  c.text("crane_id", s.crane_id(), false, "bad_crane_id");
  c.magnitude("start_position_m", s.start_position_m(), kPositionM);
  c.magnitude("target_position_m", s.target_position_m(), kPositionM);
  c.positive("cable_start_m", s.cable_start_m(), kCableM);
  c.number("cable_travel_m", s.cable_travel_m(), 0.0, kCableM);  // 0: the planner chooses (version 7)
  c.positive("cable_end_m", s.cable_end_m(), kCableM);
  c.positive("max_speed_mps", s.max_speed_mps(), kSpeedMps);   // resolved: never 0
  c.positive("alpha_s_per_rad", s.alpha_s_per_rad(), kAlpha);  // resolved: never 0
  c.integer("attempt", s.attempt(), 1, kMaxAttempt);
  c.positive("payload_mass_kg", s.payload_mass_kg(), kPayloadKg);  // resolved: never 0
  c.magnitude("start_bridge_position_m", s.start_bridge_position_m(), kPositionM);
  c.magnitude("target_bridge_position_m", s.target_bridge_position_m(), kPositionM);
  c.number("bridge_speed_max_mps", s.bridge_speed_max_mps(), 0.0, kSpeedMps);  // 0 = no bridge
  c.require(s.bridge_speed_max_mps() > 0.0 ||
                (s.start_bridge_position_m() == 0.0 && s.target_bridge_position_m() == 0.0),
            "target_bridge_position_m", "a move of the bridge for a crane without one (bridge_speed_max_mps 0)");
  c.number("load_height_m", s.load_height_m(), 0.0, kCableM);
  c.magnitude("pendulum_offset_m", s.pendulum_offset_m(), kCableM);
  return c.result();
}

std::optional<Error> validate(const crane_dds::LoadHandling& s) {
  Checker c("LoadHandling");
  c.text("crane_id", s.crane_id(), false, "bad_crane_id");
  c.text("job_id", s.job_id(), false, "bad_job_id");
  c.enumeration("action", s.action(), crane_dds::LOAD_RELEASED);
  c.text("who", s.who(), true);
  c.stamp("issued_ns", s.issued_ns());
  return c.result();
}

std::optional<Error> validate(const crane_dds::Plan& s) {
  Checker c("Plan");
  c.text("job_id", s.job_id(), false, "bad_job_id");
  c.text("crane_id", s.crane_id(), false, "bad_crane_id");
  c.text("reason_code", s.reason_code(), true);
  c.text("reason_text", s.reason_text(), true);
  // The task as planned (echoed from the request, so in range whether feasible or not).
  c.magnitude("start_position_m", s.start_position_m(), kPositionM);
  c.magnitude("target_position_m", s.target_position_m(), kPositionM);
  c.positive("cable_start_m", s.cable_start_m(), kCableM);
  // 0 only in a refusal of a request that left the travel cable to the planner (version 7).
  if (s.feasible()) {
    c.positive("cable_travel_m", s.cable_travel_m(), kCableM);
  } else {
    c.number("cable_travel_m", s.cable_travel_m(), 0.0, kCableM);
  }
  c.positive("cable_end_m", s.cable_end_m(), kCableM);
  c.positive("max_speed_mps", s.max_speed_mps(), kSpeedMps);
  c.positive("alpha_s_per_rad", s.alpha_s_per_rad(), kAlpha);
  c.positive("payload_mass_kg", s.payload_mass_kg(), kPayloadKg);
  c.magnitude("start_bridge_position_m", s.start_bridge_position_m(), kPositionM);
  c.magnitude("target_bridge_position_m", s.target_bridge_position_m(), kPositionM);
  c.number("bridge_speed_max_mps", s.bridge_speed_max_mps(), 0.0, kSpeedMps);  // 0 = no bridge
  c.require(s.along_path() == (s.bridge_speed_max_mps() > 0.0), "along_path",
            std::string(s.along_path() ? "true" : "false") + " with bridge_speed_max_mps " +
                text::number(s.bridge_speed_max_mps(), 9) + ": a plan is along a path exactly when its crane has a bridge");
  c.require(s.along_path() || (s.start_bridge_position_m() == 0.0 && s.target_bridge_position_m() == 0.0),
            "target_bridge_position_m", "a move of the bridge in a plan that is not along a path");
  c.integer("evaluations", s.evaluations(), 0, std::numeric_limits<std::int32_t>::max());
  c.number("planning_time_s", s.planning_time_s(), 0.0, kDurationS);
  c.integer("samples.size", static_cast<long long>(s.samples().size()), 0,
            static_cast<long long>(kPlanSamples));
  if (!s.feasible()) {
    // Nothing is run from an infeasible plan: its parameters only need to be numbers.
    check_ramp_finite(c, "accel", s.accel());
    check_ramp_finite(c, "decel", s.decel());
    c.finite_all({{"objective", s.objective()},
                  {"duration_s", s.duration_s()},
                  {"peak_swing_rad", s.peak_swing_rad()},
                  {"cruise_speed_mps", s.cruise_speed_mps()},
                  {"tf1_s", s.tf1_s()},
                  {"tf2_s", s.tf2_s()},
                  {"sample_period_s", s.sample_period_s()}});
  } else {
    check_ramp(c, "accel", s.accel());
    check_ramp(c, "decel", s.decel());
    c.number("objective", s.objective(), 0.0, kObjective);
    c.number("duration_s", s.duration_s(), 0.0, kDurationS);
    c.below("peak_swing_rad", s.peak_swing_rad(), kPlannedSwingRad);
    c.number("cruise_speed_mps", s.cruise_speed_mps(), 0.0, kSpeedMps);
    c.number("tf1_s", s.tf1_s(), 0.0, kDurationS);
    c.number("tf2_s", s.tf2_s(), 0.0, kDurationS);
    c.positive("sample_period_s", s.sample_period_s(), kDurationS);
  }
  c.number("load_height_m", s.load_height_m(), 0.0, kCableM);
  c.magnitude("pendulum_offset_m", s.pendulum_offset_m(), kCableM);
  c.integer("legs.size", static_cast<long long>(s.legs().size()), 0, static_cast<long long>(kRouteLegs));
  if (s.feasible() && !s.legs().empty()) {
    check_legs(c, s);
  } else if (s.feasible()) {
    // Along a path the ramps travel towards +s, the path's length from its start.
    const bool moving = s.along_path() ? (s.start_position_m() != s.target_position_m() ||
                                          s.start_bridge_position_m() != s.target_bridge_position_m())
                                       : s.start_position_m() != s.target_position_m();
    const double travel = !s.along_path() && s.target_position_m() < s.start_position_m() ? -1.0 : 1.0;
    c.require(!moving || s.accel().direction() == travel, "accel.direction",
              "does not point towards the target");
    c.require(!moving || s.decel().direction() == travel, "decel.direction",
              "does not point towards the target");
    c.require(!moving || s.accel().duration_s() > 0.0, "accel.duration_s",
              "0 for a plan that moves the trolley");
    c.require(!moving || s.decel().duration_s() > 0.0, "decel.duration_s",
              "0 for a plan that moves the trolley");
    check_trajectory_of(c, s);
  }
  double previous = 0.0;
  for (std::size_t i = 0; i < s.samples().size() && !c.failed(); ++i) {
    const auto& point = s.samples()[i];
    c.element("samples", i);
    check_point(c, point);
    c.require(point.time_s() >= previous, "time_s", "earlier than the sample before it");
    previous = point.time_s();
  }
  c.end_element();
  return c.result();
}

std::optional<Error> validate(const crane_dds::Telemetry& s) {
  Checker c("Telemetry");
  c.text("crane_id", s.crane_id(), false, "bad_crane_id");
  c.counter("sample_number", s.sample_number());
  c.stamp("stamp_ns", s.stamp_ns());
  c.number("time_s", s.time_s(), 0.0, kCraneClockS);
  c.magnitude("trolley_position_m", s.trolley_position_m(), kPositionM);
  c.magnitude("trolley_speed_mps", s.trolley_speed_mps(), kSpeedMps);
  c.positive("cable_length_m", s.cable_length_m(), kCableM);
  c.magnitude("cable_speed_mps", s.cable_speed_mps(), kSpeedMps);
  c.magnitude("swing_rad", s.swing_rad(), kMeasuredSwingRad);
  c.magnitude("swing_rate_radps", s.swing_rate_radps(), kSwingRateRadps);
  c.magnitude("applied_force_n", s.applied_force_n(), kForceN);
  c.integer("end_stop", s.end_stop(), -1, 1);
  c.magnitude("bridge_position_m", s.bridge_position_m(), kPositionM);
  c.magnitude("bridge_speed_mps", s.bridge_speed_mps(), kSpeedMps);
  c.magnitude("swing_y_rad", s.swing_y_rad(), kMeasuredSwingRad);
  c.magnitude("swing_y_rate_radps", s.swing_y_rate_radps(), kSwingRateRadps);
  c.magnitude("bridge_force_n", s.bridge_force_n(), kForceN);
  c.integer("bridge_end_stop", s.bridge_end_stop(), -1, 1);
  return c.result();
}

std::optional<Error> validate(const crane_dds::ActuatorCommand& s) {
  Checker c("ActuatorCommand");
  c.text("crane_id", s.crane_id(), false, "bad_crane_id");
  c.counter("command_number", s.command_number());
  c.stamp("stamp_ns", s.stamp_ns());
  if (s.brake()) {
    // A brake command holds trolley and hoist: its force and set-point are ignored (a controller
    // without feedback may not know the cable length), so they need only be numbers.
    c.finite_all({{"trolley_force_n", s.trolley_force_n()},
                  {"bridge_force_n", s.bridge_force_n()},
                  {"hoist_cable_m", s.hoist_cable_m()},
                  {"hoist_cable_speed_mps", s.hoist_cable_speed_mps()},
                  {"hoist_cable_accel_mps2", s.hoist_cable_accel_mps2()}});
    return c.result();
  }
  c.magnitude("trolley_force_n", s.trolley_force_n(), kForceN);
  c.magnitude("bridge_force_n", s.bridge_force_n(), kForceN);
  c.positive("hoist_cable_m", s.hoist_cable_m(), kCableM);
  c.magnitude("hoist_cable_speed_mps", s.hoist_cable_speed_mps(), kSpeedMps);
  c.magnitude("hoist_cable_accel_mps2", s.hoist_cable_accel_mps2(), kAccelMps2);
  return c.result();
}

std::optional<Error> validate(const crane_dds::ControllerStatus& s) {
  Checker c("ControllerStatus");
  c.text("crane_id", s.crane_id(), false, "bad_crane_id");
  c.text("job_id", s.job_id(), true, "bad_job_id");  // "" when idle
  c.enumeration("state", s.state(), crane_dds::CONTROLLER_EMERGENCY_STOP);
  c.stamp("stamp_ns", s.stamp_ns());
  // Timed from the start of a move, a stop or an emergency brake, which may stay latched for
  // weeks: a clock, not a move's duration.
  c.number("move_time_s", s.move_time_s(), 0.0, kCraneClockS);
  c.number("move_duration_s", s.move_duration_s(), 0.0, kDurationS);
  c.number("settle_s", s.settle_s(), 0.0, kDurationS);
  c.magnitude("tracking_error_m", s.tracking_error_m(), 2 * kPositionM);
  c.number("max_tracking_error_m", s.max_tracking_error_m(), 0.0, 2 * kPositionM);
  c.positive("rate_hz", s.rate_hz(), 1e5);
  c.number("max_swing_rad", s.max_swing_rad(), 0.0, kMeasuredSwingRad);
  c.number("residual_swing_rad", s.residual_swing_rad(), 0.0, kMeasuredSwingRad);
  c.text("last_job_id", s.last_job_id(), true);
  c.enumeration("last_job_end", s.last_job_end(), crane_dds::MOVE_END_ABANDONED);
  c.magnitude("last_job_end_position_m", s.last_job_end_position_m(), kPositionM);
  c.magnitude("last_job_end_bridge_position_m", s.last_job_end_bridge_position_m(), kPositionM);
  c.text("refused_job_id", s.refused_job_id(), true);
  c.text("refusal_code", s.refusal_code(), true);
  c.text("refusal_text", s.refusal_text(), true);
  return c.result();
}

std::optional<Error> validate(const crane_dds::PlannerStatus& s) {
  Checker c("PlannerStatus");
  c.text("planner_id", s.planner_id(), false);
  c.stamp("stamp_ns", s.stamp_ns());
  c.counter("beat", s.beat());
  c.text("job_id", s.job_id(), true, "bad_job_id");  // "" when idle
  return c.result();
}

std::optional<Error> validate(const crane_dds::DispatcherStatus& s) {
  Checker c("DispatcherStatus");
  c.text("dispatcher_id", s.dispatcher_id(), false);
  c.stamp("stamp_ns", s.stamp_ns());
  c.counter("beat", s.beat());
  c.integer("jobs_active", s.jobs_active(), 0, kJobCount);
  c.integer("jobs_queued", s.jobs_queued(), 0, kJobCount);
  const auto& cranes = s.emergency_stopped_cranes();
  c.integer("emergency_stopped_cranes.size", static_cast<long long>(cranes.size()), 0,
            static_cast<long long>(kStoppedCranes));
  for (std::size_t i = 0; i < cranes.size() && !c.failed(); ++i) {
    c.element("emergency_stopped_cranes", i);
    c.text("", cranes[i], false, "bad_crane_id");
  }
  c.end_element();
  return c.result();
}

bool echoable_id(const std::string& id) { return crane::text::is_clean_text(id, kIdBytes, false); }

}  // namespace crane::dds
