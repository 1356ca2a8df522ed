// dds::validate(): every topic's valid sample passes; invalid UTF-8, strings at or over their
// bound, control characters, non-finite and out-of-range numbers, unknown enum values, oversize
// sequences and implausible stamps are refused with the right code and an escaped message.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "crane/plan/planner.h"
#include "crane/util/text.h"
#include "crane/dds/convert.h"
#include "crane/dds/validate.h"
#include "paper_tasks.h"

namespace crane::dds {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- valid samples, one per topic ----

crane_dds::JobRequest job_request() {
  crane_dds::JobRequest r;
  r.job_id("job-1");
  r.crane_id("crane-1");
  r.target_position_m(0.6);
  r.cable_travel_m(0.4);
  r.cable_drop_m(0.4);
  r.max_speed_mps(0.3);
  r.alpha_s_per_rad(5.0);
  r.priority(0);
  r.submitter("mes-line-3");
  return r;
}

crane_dds::JobStatus job_status() {
  crane_dds::JobStatus s;
  s.job_id("job-1");
  s.crane_id("crane-1");
  s.state(crane_dds::JOB_EXECUTING);
  s.reason_text("running");
  s.progress(0.5);
  s.submitted_ns(wall_ns());
  s.started_ns(wall_ns());
  s.target_position_m(0.6);
  s.plan().valid(true);
  s.plan().duration_s(3.0);
  s.plan().peak_swing_rad(0.02);
  s.plan().cruise_speed_mps(0.3);
  s.plan().objective(3.1);
  s.plan().tf1_s(1.0);
  s.plan().tf2_s(2.0);
  return s;
}

crane_dds::StopCommand stop_command() {
  crane_dds::StopCommand s;
  s.crane_id("crane-1");
  s.kind(crane_dds::STOP_CANCEL_JOB);
  s.job_id("job-1");
  s.submitter("operator");
  s.issued_ns(wall_ns());
  return s;
}

crane_dds::PlanRequest plan_request() {
  crane_dds::PlanRequest r;
  r.job_id("job-1");
  r.crane_id("crane-1");
  r.start_position_m(0.0);
  r.target_position_m(0.6);
  r.cable_start_m(0.4);
  r.cable_travel_m(0.4);
  r.cable_end_m(0.4);
  r.max_speed_mps(0.3);
  r.alpha_s_per_rad(5.0);
  r.attempt(1);
  r.payload_mass_kg(1.025);
  return r;
}

/// What the planner node answers for `p` (a feasible plan, sampled at 100 Hz).
crane_dds::Plan planned(const test::PaperTask& p) {
  const auto result = plan::plan_move(p.task, p.limits, p.settings);
  EXPECT_TRUE(result.ok()) << result.error().message;
  crane_dds::Plan out;
  out.job_id("job-1");
  out.crane_id("crane-1");
  out.max_speed_mps(p.limits.trolley_speed_max_mps);
  out.alpha_s_per_rad(p.settings.alpha);
  out.payload_mass_kg(1.025);
  fill_plan(out, p.task, result.value(), 0.01);
  out.planning_time_s(0.05);
  return out;
}
crane_dds::Plan plan() { return planned(test::experiment()); }

crane_dds::Plan infeasible_plan() {
  crane_dds::Plan out;
  out.job_id("job-1");
  out.crane_id("crane-1");
  out.feasible(false);
  out.reason_code("infeasible");
  out.reason_text("speed_limit: max |x'| is 0.4, limit 0.3");
  out.target_position_m(0.6);
  out.cable_start_m(0.4);
  out.cable_travel_m(0.4);
  out.cable_end_m(0.4);
  out.max_speed_mps(0.3);
  out.alpha_s_per_rad(5.0);
  out.payload_mass_kg(1.025);
  return out;
}

crane_dds::Telemetry telemetry() {
  crane_dds::Telemetry t;
  t.crane_id("crane-1");
  t.sample_number(1);
  t.stamp_ns(wall_ns());
  t.time_s(12.5);
  t.trolley_position_m(0.3);
  t.trolley_speed_mps(0.2);
  t.cable_length_m(0.4);
  t.cable_speed_mps(0.0);
  t.swing_rad(-0.05);
  t.swing_rate_radps(0.1);
  t.applied_force_n(12.0);
  t.end_stop(0);
  return t;
}

crane_dds::ActuatorCommand actuator_command() {
  crane_dds::ActuatorCommand c;
  c.crane_id("crane-1");
  c.command_number(7);
  c.stamp_ns(wall_ns());
  c.trolley_force_n(-3.5);
  c.hoist_cable_m(0.4);
  c.hoist_cable_speed_mps(0.1);
  c.hoist_cable_accel_mps2(0.0);
  return c;
}

crane_dds::ControllerStatus controller_status() {
  crane_dds::ControllerStatus s;
  s.crane_id("crane-1");
  s.job_id("job-1");
  s.state(crane_dds::CONTROLLER_TRACKING);
  s.stamp_ns(wall_ns());
  s.move_time_s(1.5);
  s.move_duration_s(3.0);
  s.settle_s(3.0);
  s.tracking_error_m(-0.001);
  s.max_tracking_error_m(0.002);
  s.rate_hz(1000.0);
  s.supervised(true);
  s.max_swing_rad(0.02);
  s.last_job_id("job-0");
  s.last_job_end(crane_dds::MOVE_END_COMPLETED);
  s.last_job_end_position_m(0.6);
  return s;
}

crane_dds::PlannerStatus planner_status() {
  crane_dds::PlannerStatus s;
  s.planner_id("host-1234");
  s.stamp_ns(wall_ns());
  s.beat(1);
  return s;
}

crane_dds::DispatcherStatus dispatcher_status() {
  crane_dds::DispatcherStatus s;
  s.dispatcher_id("host-4321");
  s.stamp_ns(wall_ns());
  s.beat(3);
  s.jobs_active(1);
  s.jobs_queued(2);
  s.emergency_stopped_cranes().push_back("crane-2");
  return s;
}

// ---- helpers ----

/// The code validate() refuses `sample` with ("" when it passes), with the message checked:
/// valid UTF-8 and free of control characters, whatever the sample held.
template <typename Sample>
std::string refusal(const Sample& sample) {
  const auto error = validate(sample);
  if (!error) return "";
  EXPECT_TRUE(text::is_clean_text(error->message, 255))
      << text::printable(error->message);  // fits a reason_text
  EXPECT_FALSE(error->message.empty());
  return error->code;
}

const std::string k63(63, 'a');
const std::string k64(64, 'a');
const std::string k255(255, 'x');
const std::string k256(256, 'x');

/// The string cases every bounded string field must refuse with `code` (string<64>, or
/// string<256> when `text` is true).
template <typename Sample>
void expect_string_checks(const Sample& valid, std::function<void(Sample&, const std::string&)> set,
                          const std::string& code, bool allow_empty, bool text = false,
                          const char* name = "") {
  SCOPED_TRACE(name);
  const auto with = [&](const std::string& v) {
    Sample s = valid;
    set(s, v);
    return refusal(s);
  };
  EXPECT_EQ(with("bad\xff\xfeid"), code);
  EXPECT_EQ(with(text ? k255 : k63), "");
  EXPECT_EQ(with(text ? k256 : k64), code);  // at the bound: may be a cut longer string
  EXPECT_EQ(with("tab\there"), code);
  EXPECT_EQ(with("soh\x01"), code);
  EXPECT_EQ(with("del\x7f"), code);
  EXPECT_EQ(with("\xc0\xaf"), code);       // overlong '/'
  EXPECT_EQ(with("\xed\xa0\x80"), code);   // surrogate
  EXPECT_EQ(with("kran-\xc3\xa4-1"), "");  // UTF-8 is welcome
  EXPECT_EQ(with(""), allow_empty ? "" : code);
}

/// NaN and ±inf in a double field: refused with bad_field.
template <typename Sample>
void expect_finite_checks(const Sample& valid, std::function<void(Sample&, double)> set, const char* name) {
  SCOPED_TRACE(name);
  for (double bad : {kNan, kInf, -kInf}) {
    Sample s = valid;
    set(s, bad);
    EXPECT_EQ(refusal(s), "bad_field") << bad;
  }
}

template <typename Sample>
std::string with_number(const Sample& valid, std::function<void(Sample&, double)> set, double v) {
  Sample s = valid;
  set(s, v);
  return refusal(s);
}

#define SETTER(Type, field) [](crane_dds::Type& s, double v) { s.field(v); }
#define STRING_SETTER(Type, field) [](crane_dds::Type& s, const std::string& v) { s.field(v); }

// ---- every topic's valid sample passes ----

TEST(DdsValidate, ValidSamplesOfEveryTopicPass) {
  EXPECT_FALSE(validate(job_request()));
  EXPECT_FALSE(validate(job_status()));
  EXPECT_FALSE(validate(stop_command()));
  EXPECT_FALSE(validate(plan_request()));
  EXPECT_FALSE(validate(plan()));
  EXPECT_FALSE(validate(infeasible_plan()));
  EXPECT_FALSE(validate(telemetry()));
  EXPECT_FALSE(validate(actuator_command()));
  EXPECT_FALSE(validate(controller_status()));
  EXPECT_FALSE(validate(planner_status()));
  EXPECT_FALSE(validate(dispatcher_status()));
  // Default-constructed status and heartbeat fields a writer leaves alone are fine.
  crane_dds::JobStatus queued;
  queued.job_id("j");
  EXPECT_FALSE(validate(queued));
}

TEST(DdsValidate, EveryPlanThePlannerMakesPasses) {
  const auto ok = [](const test::PaperTask& p) {
    const auto error = validate(planned(p));
    EXPECT_FALSE(error) << error->message;
  };
  ok(test::experiment());
  ok(test::simulation());  // asymmetric cable profile, 10 m
  auto backwards = test::experiment();
  backwards.task = {0.6, 0.0, 0.4, 0.4, 0.4};
  ok(backwards);
  auto hoist_only = test::experiment();
  hoist_only.task = {0.3, 0.3, 0.4, 0.25, 0.25};
  ok(hoist_only);
  auto nothing = test::experiment();
  nothing.task = {0.3, 0.3, 0.4, 0.4, 0.4};
  ok(nothing);
  auto far = test::experiment();
  far.task = {-5000.0, 5000.0, 5.0, 5.0, 5.0};
  far.limits.trolley_speed_max_mps = 2.0;
  ok(far);
}

// ---- JobRequest: the codes the dispatcher rejects with ----

TEST(DdsValidate, JobRequestIdsAndFields) {
  expect_string_checks<crane_dds::JobRequest>(job_request(), STRING_SETTER(JobRequest, job_id), "bad_job_id",
                                              false, false, "job_id");
  expect_string_checks<crane_dds::JobRequest>(job_request(), STRING_SETTER(JobRequest, crane_id),
                                              "bad_crane_id", false, false, "crane_id");
  expect_string_checks<crane_dds::JobRequest>(job_request(), STRING_SETTER(JobRequest, submitter),
                                              "bad_field", true, false, "submitter");
  // The job id is checked first: a request whose job id cannot be echoed is dropped, never
  // answered, whatever else is wrong with it.
  auto both = job_request();
  both.job_id("bad\xff\xfeid");
  both.crane_id("");
  both.target_position_m(kNan);
  EXPECT_EQ(refusal(both), "bad_job_id");
  both.job_id("job-2");
  EXPECT_EQ(refusal(both), "bad_crane_id");
  both.crane_id("crane-1");
  EXPECT_EQ(refusal(both), "bad_field");
}

TEST(DdsValidate, JobRequestNumbers) {
  const auto r = job_request();
  expect_finite_checks<crane_dds::JobRequest>(r, SETTER(JobRequest, target_position_m), "target");
  expect_finite_checks<crane_dds::JobRequest>(r, SETTER(JobRequest, cable_travel_m), "travel");
  expect_finite_checks<crane_dds::JobRequest>(r, SETTER(JobRequest, cable_drop_m), "drop");
  expect_finite_checks<crane_dds::JobRequest>(r, SETTER(JobRequest, max_speed_mps), "vmax");
  expect_finite_checks<crane_dds::JobRequest>(r, SETTER(JobRequest, alpha_s_per_rad), "alpha");
  EXPECT_EQ(with_number<crane_dds::JobRequest>(r, SETTER(JobRequest, target_position_m), 1e4), "");
  EXPECT_EQ(with_number<crane_dds::JobRequest>(r, SETTER(JobRequest, target_position_m), -1.0001e4),
            "bad_field");
  EXPECT_EQ(with_number<crane_dds::JobRequest>(r, SETTER(JobRequest, cable_travel_m), 0.0), "bad_field");
  EXPECT_EQ(with_number<crane_dds::JobRequest>(r, SETTER(JobRequest, cable_drop_m), -0.4), "bad_field");
  EXPECT_EQ(with_number<crane_dds::JobRequest>(r, SETTER(JobRequest, cable_drop_m), 2e4), "bad_field");
  EXPECT_EQ(with_number<crane_dds::JobRequest>(r, SETTER(JobRequest, max_speed_mps), 0.0),
            "");  // plant limit
  EXPECT_EQ(with_number<crane_dds::JobRequest>(r, SETTER(JobRequest, max_speed_mps), -0.1), "bad_field");
  EXPECT_EQ(with_number<crane_dds::JobRequest>(r, SETTER(JobRequest, max_speed_mps), 1e9), "bad_field");
  EXPECT_EQ(with_number<crane_dds::JobRequest>(r, SETTER(JobRequest, alpha_s_per_rad), 0.0),
            "");  // plant default
  EXPECT_EQ(with_number<crane_dds::JobRequest>(r, SETTER(JobRequest, alpha_s_per_rad), -1.0), "bad_field");
  expect_finite_checks<crane_dds::JobRequest>(r, SETTER(JobRequest, payload_mass_kg), "payload");
  EXPECT_EQ(with_number<crane_dds::JobRequest>(r, SETTER(JobRequest, payload_mass_kg), 0.0),
            "");  // the plant model's
  EXPECT_EQ(with_number<crane_dds::JobRequest>(r, SETTER(JobRequest, payload_mass_kg), 2.5), "");
  EXPECT_EQ(with_number<crane_dds::JobRequest>(r, SETTER(JobRequest, payload_mass_kg), -1.0), "bad_field");
  EXPECT_EQ(with_number<crane_dds::JobRequest>(r, SETTER(JobRequest, payload_mass_kg), 2e6), "bad_field");
  auto p = r;
  p.priority(1000000);
  EXPECT_EQ(refusal(p), "");
  p.priority(-1000001);
  EXPECT_EQ(refusal(p), "bad_field");
  p.priority(std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(refusal(p), "bad_field");
}

TEST(DdsValidate, MessagesNameTheFieldAndEscapeTheValue) {
  auto r = job_request();
  r.crane_id("kr\x01\x1b[31mane");
  const auto error = validate(r);
  ASSERT_TRUE(error);
  EXPECT_EQ(error->code, "bad_crane_id");
  EXPECT_NE(error->message.find("JobRequest.crane_id"), std::string::npos) << error->message;
  EXPECT_NE(error->message.find("control character"), std::string::npos) << error->message;
  EXPECT_NE(error->message.find("\\x01\\x1b[31mane"), std::string::npos) << error->message;
  r = job_request();
  r.job_id(std::string(100000, 'j'));  // a 100 kB id arrives cut to 64 bytes
  const auto long_id = validate(r);
  ASSERT_TRUE(long_id);
  EXPECT_EQ(long_id->code, "bad_job_id");
  EXPECT_LE(long_id->message.size(), 255u);
  r = job_request();
  r.cable_drop_m(kNan);
  const auto nan = validate(r);
  ASSERT_TRUE(nan);
  EXPECT_NE(nan->message.find("JobRequest.cable_drop_m"), std::string::npos) << nan->message;
  EXPECT_NE(nan->message.find("finite"), std::string::npos) << nan->message;
}

TEST(DdsValidate, EchoableId) {
  EXPECT_TRUE(echoable_id("job-1"));
  EXPECT_TRUE(echoable_id(k63));
  EXPECT_FALSE(echoable_id(k64));
  EXPECT_FALSE(echoable_id(""));
  EXPECT_FALSE(echoable_id("a\tb"));
  EXPECT_FALSE(echoable_id("bad\xff\xfeid"));
}

// ---- JobStatus ----

TEST(DdsValidate, JobStatus) {
  const auto s = job_status();
  expect_string_checks<crane_dds::JobStatus>(s, STRING_SETTER(JobStatus, job_id), "bad_job_id", false, false,
                                             "job_id");
  expect_string_checks<crane_dds::JobStatus>(s, STRING_SETTER(JobStatus, crane_id), "bad_crane_id", true,
                                             false, "crane_id");
  expect_string_checks<crane_dds::JobStatus>(s, STRING_SETTER(JobStatus, reason_code), "bad_field", true,
                                             false, "reason_code");
  expect_string_checks<crane_dds::JobStatus>(s, STRING_SETTER(JobStatus, reason_text), "bad_field", true,
                                             true, "reason_text");
  expect_finite_checks<crane_dds::JobStatus>(s, SETTER(JobStatus, progress), "progress");
  expect_finite_checks<crane_dds::JobStatus>(s, SETTER(JobStatus, start_position_m), "start");
  expect_finite_checks<crane_dds::JobStatus>(s, SETTER(JobStatus, target_position_m), "target");
  expect_finite_checks<crane_dds::JobStatus>(
      s, [](auto& x, double v) { x.plan().duration_s(v); }, "plan");
  expect_finite_checks<crane_dds::JobStatus>(
      s, [](auto& x, double v) { x.outcome().max_swing_rad(v); }, "outcome");
  auto invalid_parts = s;
  invalid_parts.plan().valid(false);
  expect_finite_checks<crane_dds::JobStatus>(
      invalid_parts, [](auto& x, double v) { x.plan().tf2_s(v); }, "plan");
  EXPECT_EQ(with_number<crane_dds::JobStatus>(s, SETTER(JobStatus, progress), 1.5), "bad_field");
  EXPECT_EQ(with_number<crane_dds::JobStatus>(
                s, [](auto& x, double v) { x.plan().peak_swing_rad(v); }, 1.6),
            "bad_field");
  auto outcome = s;
  outcome.outcome().valid(true);
  EXPECT_EQ(refusal(outcome), "");
  EXPECT_EQ(with_number<crane_dds::JobStatus>(
                outcome, [](auto& x, double v) { x.outcome().max_speed_mps(v); }, -1.0),
            "bad_field");
  for (std::uint32_t bad : {7u, 100u, 0xFFFFFFFFu}) {
    auto e = s;
    e.state(static_cast<crane_dds::JobState>(bad));
    EXPECT_EQ(refusal(e), "bad_field") << bad;
  }
  auto stamps = s;
  stamps.finished_ns(-1);
  EXPECT_EQ(refusal(stamps), "bad_field");
  stamps.finished_ns(std::numeric_limits<std::int64_t>::max());
  EXPECT_EQ(refusal(stamps), "bad_field");
  stamps.finished_ns(wall_ns() + 3600LL * 1000000000);  // an hour of clock skew is fine
  EXPECT_EQ(refusal(stamps), "");
  auto queue = s;
  queue.queue_position(-1);
  EXPECT_EQ(refusal(queue), "bad_field");
}

// ---- StopCommand ----

TEST(DdsValidate, StopCommand) {
  const auto s = stop_command();
  expect_string_checks<crane_dds::StopCommand>(s, STRING_SETTER(StopCommand, crane_id), "bad_crane_id", true,
                                               false, "crane_id");
  expect_string_checks<crane_dds::StopCommand>(s, STRING_SETTER(StopCommand, job_id), "bad_job_id", false,
                                               false, "job_id");
  expect_string_checks<crane_dds::StopCommand>(s, STRING_SETTER(StopCommand, submitter), "bad_field", true,
                                               false, "submitter");
  {
    auto e = s;
    e.kind(crane_dds::STOP_EMERGENCY);
    e.job_id("");
    e.crane_id("");  // every crane
    EXPECT_EQ(refusal(e), "");
  }
  // 2 was STOP_RESET before interface version 5: resets have a topic of their own now.
  for (std::uint32_t bad : {2u, 3u, 0xFFFFFFFFu}) {
    auto e = s;
    e.kind(static_cast<crane_dds::StopKind>(bad));
    EXPECT_EQ(refusal(e), "bad_field") << bad;
  }
  auto old = s;
  old.issued_ns(-5);
  EXPECT_EQ(refusal(old), "bad_field");
}

// ---- ResetCommand ----

TEST(DdsValidate, ResetCommand) {
  crane_dds::ResetCommand r;
  r.crane_id("lab-crane");
  r.identity("operator");
  r.person("alice");
  r.issued_ns(wall_ns());
  EXPECT_EQ(refusal(r), "");
  // A reset names its crane (no "every crane" reset).
  expect_string_checks<crane_dds::ResetCommand>(r, STRING_SETTER(ResetCommand, crane_id), "bad_crane_id", false,
                                                false, "crane_id");
  expect_string_checks<crane_dds::ResetCommand>(r, STRING_SETTER(ResetCommand, identity), "bad_field", true, false,
                                                "identity");
  expect_string_checks<crane_dds::ResetCommand>(r, STRING_SETTER(ResetCommand, person), "bad_field", true, false,
                                                "person");
  auto old = r;
  old.issued_ns(-5);
  EXPECT_EQ(refusal(old), "bad_field");
}

// ---- PlanRequest ----

TEST(DdsValidate, PlanRequest) {
  const auto r = plan_request();
  expect_string_checks<crane_dds::PlanRequest>(r, STRING_SETTER(PlanRequest, job_id), "bad_job_id", false,
                                               false, "job_id");
  expect_string_checks<crane_dds::PlanRequest>(r, STRING_SETTER(PlanRequest, crane_id), "bad_crane_id", false,
                                               false, "crane_id");
  expect_finite_checks<crane_dds::PlanRequest>(r, SETTER(PlanRequest, start_position_m), "start");
  expect_finite_checks<crane_dds::PlanRequest>(r, SETTER(PlanRequest, target_position_m), "target");
  expect_finite_checks<crane_dds::PlanRequest>(r, SETTER(PlanRequest, cable_start_m), "cable_start");
  expect_finite_checks<crane_dds::PlanRequest>(r, SETTER(PlanRequest, cable_travel_m), "cable_travel");
  expect_finite_checks<crane_dds::PlanRequest>(r, SETTER(PlanRequest, cable_end_m), "cable_end");
  expect_finite_checks<crane_dds::PlanRequest>(r, SETTER(PlanRequest, max_speed_mps), "vmax");
  expect_finite_checks<crane_dds::PlanRequest>(r, SETTER(PlanRequest, alpha_s_per_rad), "alpha");
  EXPECT_EQ(with_number<crane_dds::PlanRequest>(r, SETTER(PlanRequest, max_speed_mps), 0.0), "bad_field");
  EXPECT_EQ(with_number<crane_dds::PlanRequest>(r, SETTER(PlanRequest, alpha_s_per_rad), 0.0), "bad_field");
  expect_finite_checks<crane_dds::PlanRequest>(r, SETTER(PlanRequest, payload_mass_kg), "payload");
  EXPECT_EQ(with_number<crane_dds::PlanRequest>(r, SETTER(PlanRequest, payload_mass_kg), 0.0), "bad_field")
      << "resolved by the dispatcher: never 0";
  EXPECT_EQ(with_number<crane_dds::PlanRequest>(r, SETTER(PlanRequest, cable_end_m), 1e300), "bad_field");
  for (int bad : {0, -1, 1001}) {
    auto a = r;
    a.attempt(bad);
    EXPECT_EQ(refusal(a), "bad_field") << bad;
  }
  auto a = r;
  a.attempt(1000);
  EXPECT_EQ(refusal(a), "");
}

// ---- Plan ----

TEST(DdsValidate, PlanStringsAndTask) {
  const auto p = plan();
  expect_string_checks<crane_dds::Plan>(p, STRING_SETTER(Plan, job_id), "bad_job_id", false, false, "job_id");
  expect_string_checks<crane_dds::Plan>(p, STRING_SETTER(Plan, crane_id), "bad_crane_id", false, false,
                                        "crane_id");
  expect_string_checks<crane_dds::Plan>(p, STRING_SETTER(Plan, reason_code), "bad_field", true, false,
                                        "reason_code");
  expect_string_checks<crane_dds::Plan>(p, STRING_SETTER(Plan, reason_text), "bad_field", true, true,
                                        "reason_text");
  for (const auto& q : {p, infeasible_plan()}) {
    expect_finite_checks<crane_dds::Plan>(q, SETTER(Plan, start_position_m), "start");
    expect_finite_checks<crane_dds::Plan>(q, SETTER(Plan, cable_travel_m), "cable");
    expect_finite_checks<crane_dds::Plan>(q, SETTER(Plan, objective), "objective");
    expect_finite_checks<crane_dds::Plan>(q, SETTER(Plan, duration_s), "duration");
    expect_finite_checks<crane_dds::Plan>(q, SETTER(Plan, planning_time_s), "planning_time");
    expect_finite_checks<crane_dds::Plan>(
        q, [](auto& x, double v) { x.accel().k(v); }, "accel.k");
    expect_finite_checks<crane_dds::Plan>(
        q, [](auto& x, double v) { x.decel().gravity_mps2(v); }, "decel.g");
  }
}

TEST(DdsValidate, FeasiblePlanParameters) {
  const auto p = plan();
  const auto ramp = [&](std::function<void(crane_dds::RampParameters&)> change) {
    auto q = p;
    change(q.accel());
    return refusal(q);
  };
  EXPECT_EQ(ramp([](auto& r) { r.direction(0.5); }), "bad_field");
  EXPECT_EQ(ramp([](auto& r) { r.direction(-1.0); }), "bad_field");  // away from the target
  EXPECT_EQ(ramp([](auto& r) { r.k(-1.0); }), "bad_field");
  EXPECT_EQ(ramp([](auto& r) { r.k(1e300); }), "bad_field");            // peak swing beyond pi/2
  EXPECT_EQ(ramp([](auto& r) { r.duration_s(1e-300); }), "bad_field");  // a degenerate ramp
  EXPECT_EQ(ramp([](auto& r) { r.duration_s(2e5); }), "bad_field");
  EXPECT_EQ(ramp([](auto& r) { r.gravity_mps2(0.0); }), "bad_field");
  EXPECT_EQ(ramp([](auto& r) { r.gravity_mps2(1e3); }), "bad_field");
  EXPECT_EQ(ramp([](auto& r) { r.cable_from_m(0.0); }), "bad_field");
  EXPECT_EQ(ramp([](auto& r) { r.k(r.k() * 0.5); }), "bad_field");  // no longer matches tf2 / duration
  // The stated stage times must be the ones the ramps define.
  auto q = p;
  q.duration_s(p.duration_s() * 2.0);
  EXPECT_EQ(refusal(q), "bad_field");
  q = p;
  q.tf1_s(p.tf1_s() + 0.5);
  EXPECT_EQ(refusal(q), "bad_field");
  q = p;
  q.sample_period_s(0.0);
  EXPECT_EQ(refusal(q), "bad_field");
  q = p;
  q.peak_swing_rad(2.0);
  EXPECT_EQ(refusal(q), "bad_field");
  q = p;
  q.evaluations(-1);
  EXPECT_EQ(refusal(q), "bad_field");
  // An infeasible plan's parameters are not run: any finite number will do.
  auto infeasible = infeasible_plan();
  infeasible.accel().direction(0.0);
  infeasible.duration_s(-3.0);
  EXPECT_EQ(refusal(infeasible), "");
}

TEST(DdsValidate, PlanSamples) {
  const auto p = plan();
  ASSERT_GT(p.samples().size(), 10u);
  const auto point = [&](std::function<void(crane_dds::TrajectoryPoint&)> change) {
    auto q = p;
    change(q.samples()[5]);
    return refusal(q);
  };
  for (double bad : {kNan, kInf, -kInf}) {
    EXPECT_EQ(point([&](auto& x) { x.time_s(bad); }), "bad_field");
    EXPECT_EQ(point([&](auto& x) { x.x_m(bad); }), "bad_field");
    EXPECT_EQ(point([&](auto& x) { x.xd_mps(bad); }), "bad_field");
    EXPECT_EQ(point([&](auto& x) { x.xdd_mps2(bad); }), "bad_field");
    EXPECT_EQ(point([&](auto& x) { x.theta_rad(bad); }), "bad_field");
    EXPECT_EQ(point([&](auto& x) { x.thetad_radps(bad); }), "bad_field");
    EXPECT_EQ(point([&](auto& x) { x.cable_m(bad); }), "bad_field");
    EXPECT_EQ(point([&](auto& x) { x.cabled_mps(bad); }), "bad_field");
    EXPECT_EQ(point([&](auto& x) { x.cabledd_mps2(bad); }), "bad_field");
  }
  EXPECT_EQ(point([](auto& x) { x.theta_rad(1.6); }), "bad_field");
  EXPECT_EQ(point([](auto& x) { x.cable_m(0.0); }), "bad_field");
  EXPECT_EQ(point([](auto& x) { x.time_s(0.0); }), "bad_field");  // earlier than the one before
  auto q = p;
  q.samples()[5].x_m(kNan);
  const auto error = validate(q);
  ASSERT_TRUE(error);
  EXPECT_NE(error->message.find("Plan.samples[5].x_m"), std::string::npos) << error->message;

  // At most 4096 points.
  auto full = infeasible_plan();
  for (std::size_t i = 0; i < 4096; ++i) {
    crane_dds::TrajectoryPoint x;
    x.time_s(0.01 * static_cast<double>(i));
    x.cable_m(0.4);
    full.samples().push_back(x);
  }
  EXPECT_EQ(refusal(full), "");
  full.samples().push_back(full.samples().back());
  EXPECT_EQ(refusal(full), "bad_field");
}

// ---- Telemetry and ActuatorCommand ----

TEST(DdsValidate, Telemetry) {
  const auto t = telemetry();
  expect_string_checks<crane_dds::Telemetry>(t, STRING_SETTER(Telemetry, crane_id), "bad_crane_id", false,
                                             false, "crane_id");
  expect_finite_checks<crane_dds::Telemetry>(t, SETTER(Telemetry, time_s), "time");
  expect_finite_checks<crane_dds::Telemetry>(t, SETTER(Telemetry, trolley_position_m), "x");
  expect_finite_checks<crane_dds::Telemetry>(t, SETTER(Telemetry, trolley_speed_mps), "xd");
  expect_finite_checks<crane_dds::Telemetry>(t, SETTER(Telemetry, cable_length_m), "L");
  expect_finite_checks<crane_dds::Telemetry>(t, SETTER(Telemetry, cable_speed_mps), "Ld");
  expect_finite_checks<crane_dds::Telemetry>(t, SETTER(Telemetry, swing_rad), "theta");
  expect_finite_checks<crane_dds::Telemetry>(t, SETTER(Telemetry, swing_rate_radps), "thetad");
  expect_finite_checks<crane_dds::Telemetry>(t, SETTER(Telemetry, applied_force_n), "force");
  EXPECT_EQ(with_number<crane_dds::Telemetry>(t, SETTER(Telemetry, swing_rad), 3.0),
            "");  // measured: up to pi
  EXPECT_EQ(with_number<crane_dds::Telemetry>(t, SETTER(Telemetry, swing_rad), 3.2), "bad_field");
  EXPECT_EQ(with_number<crane_dds::Telemetry>(t, SETTER(Telemetry, cable_length_m), 0.0), "bad_field");
  EXPECT_EQ(with_number<crane_dds::Telemetry>(t, SETTER(Telemetry, trolley_speed_mps), 1e4), "bad_field");
  EXPECT_EQ(with_number<crane_dds::Telemetry>(t, SETTER(Telemetry, time_s), -1.0), "bad_field");
  for (int e : {-1, 1}) {
    auto s = t;
    s.end_stop(e);
    EXPECT_EQ(refusal(s), "");
  }
  for (int e : {2, -2, std::numeric_limits<std::int32_t>::min()}) {
    auto s = t;
    s.end_stop(e);
    EXPECT_EQ(refusal(s), "bad_field");
  }
  auto s = t;
  s.sample_number(0);
  EXPECT_EQ(refusal(s), "bad_field");
  s = t;
  s.stamp_ns(std::numeric_limits<std::int64_t>::max());
  EXPECT_EQ(refusal(s), "bad_field");
}

TEST(DdsValidate, ActuatorCommand) {
  const auto c = actuator_command();
  expect_string_checks<crane_dds::ActuatorCommand>(c, STRING_SETTER(ActuatorCommand, crane_id),
                                                   "bad_crane_id", false, false, "crane_id");
  expect_finite_checks<crane_dds::ActuatorCommand>(c, SETTER(ActuatorCommand, trolley_force_n), "force");
  expect_finite_checks<crane_dds::ActuatorCommand>(c, SETTER(ActuatorCommand, hoist_cable_m), "L");
  expect_finite_checks<crane_dds::ActuatorCommand>(c, SETTER(ActuatorCommand, hoist_cable_speed_mps), "Ld");
  expect_finite_checks<crane_dds::ActuatorCommand>(c, SETTER(ActuatorCommand, hoist_cable_accel_mps2), "Ldd");
  EXPECT_EQ(with_number<crane_dds::ActuatorCommand>(c, SETTER(ActuatorCommand, trolley_force_n), 1e7), "");
  EXPECT_EQ(with_number<crane_dds::ActuatorCommand>(c, SETTER(ActuatorCommand, trolley_force_n), -1.1e7),
            "bad_field");
  EXPECT_EQ(with_number<crane_dds::ActuatorCommand>(c, SETTER(ActuatorCommand, hoist_cable_m), -0.4),
            "bad_field");
  auto n = c;
  n.command_number(0);
  EXPECT_EQ(refusal(n), "bad_field");
  n = c;
  n.stamp_ns(-1);
  EXPECT_EQ(refusal(n), "bad_field");
  // A brake command's force and set-point are ignored: any finite number will do, no NaN.
  n = c;
  n.brake(true);
  EXPECT_EQ(refusal(n), "");
  n.hoist_cable_m(0.0);
  n.trolley_force_n(-1e9);
  EXPECT_EQ(refusal(n), "");
  expect_finite_checks<crane_dds::ActuatorCommand>(n, SETTER(ActuatorCommand, hoist_cable_m), "brake L");
  expect_finite_checks<crane_dds::ActuatorCommand>(n, SETTER(ActuatorCommand, trolley_force_n), "brake F");
}

// ---- statuses and heartbeats ----

TEST(DdsValidate, ControllerStatus) {
  const auto s = controller_status();
  expect_string_checks<crane_dds::ControllerStatus>(s, STRING_SETTER(ControllerStatus, crane_id),
                                                    "bad_crane_id", false, false, "crane_id");
  expect_string_checks<crane_dds::ControllerStatus>(s, STRING_SETTER(ControllerStatus, job_id), "bad_job_id",
                                                    true, false, "job_id");
  expect_string_checks<crane_dds::ControllerStatus>(s, STRING_SETTER(ControllerStatus, last_job_id),
                                                    "bad_field", true, false, "last_job_id");
  expect_string_checks<crane_dds::ControllerStatus>(s, STRING_SETTER(ControllerStatus, refused_job_id),
                                                    "bad_field", true, false, "refused_job_id");
  expect_string_checks<crane_dds::ControllerStatus>(s, STRING_SETTER(ControllerStatus, refusal_code),
                                                    "bad_field", true, false, "refusal_code");
  expect_string_checks<crane_dds::ControllerStatus>(s, STRING_SETTER(ControllerStatus, refusal_text),
                                                    "bad_field", true, true, "refusal_text");
  expect_finite_checks<crane_dds::ControllerStatus>(s, SETTER(ControllerStatus, move_time_s), "move_time");
  expect_finite_checks<crane_dds::ControllerStatus>(s, SETTER(ControllerStatus, move_duration_s),
                                                    "move_duration");
  expect_finite_checks<crane_dds::ControllerStatus>(s, SETTER(ControllerStatus, settle_s), "settle");
  expect_finite_checks<crane_dds::ControllerStatus>(s, SETTER(ControllerStatus, tracking_error_m), "error");
  expect_finite_checks<crane_dds::ControllerStatus>(s, SETTER(ControllerStatus, max_tracking_error_m),
                                                    "max_error");
  expect_finite_checks<crane_dds::ControllerStatus>(s, SETTER(ControllerStatus, rate_hz), "rate");
  expect_finite_checks<crane_dds::ControllerStatus>(s, SETTER(ControllerStatus, max_swing_rad), "swing");
  expect_finite_checks<crane_dds::ControllerStatus>(s, SETTER(ControllerStatus, residual_swing_rad),
                                                    "residual");
  expect_finite_checks<crane_dds::ControllerStatus>(s, SETTER(ControllerStatus, last_job_end_position_m),
                                                    "end_x");
  EXPECT_EQ(with_number<crane_dds::ControllerStatus>(s, SETTER(ControllerStatus, rate_hz), 0.0), "bad_field");
  EXPECT_EQ(with_number<crane_dds::ControllerStatus>(s, SETTER(ControllerStatus, move_time_s), -1.0),
            "bad_field");
  for (std::uint32_t bad : {8u, 0xFFFFFFFFu}) {
    auto e = s;
    e.state(static_cast<crane_dds::ControllerState>(bad));
    EXPECT_EQ(refusal(e), "bad_field") << bad;
  }
  auto e = s;
  e.state(crane_dds::CONTROLLER_EMERGENCY_STOP);
  EXPECT_EQ(refusal(e), "");
  e.last_job_end(static_cast<crane_dds::MoveEnd>(4));
  EXPECT_EQ(refusal(e), "bad_field");
}

TEST(DdsValidate, PlannerStatus) {
  const auto s = planner_status();
  expect_string_checks<crane_dds::PlannerStatus>(s, STRING_SETTER(PlannerStatus, planner_id), "bad_field",
                                                 false, false, "planner_id");
  expect_string_checks<crane_dds::PlannerStatus>(s, STRING_SETTER(PlannerStatus, job_id), "bad_job_id", true,
                                                 false, "job_id");
  auto b = s;
  b.beat(0);
  EXPECT_EQ(refusal(b), "bad_field");
  b = s;
  b.stamp_ns(-1);
  EXPECT_EQ(refusal(b), "bad_field");
}

TEST(DdsValidate, DispatcherStatus) {
  const auto s = dispatcher_status();
  expect_string_checks<crane_dds::DispatcherStatus>(s, STRING_SETTER(DispatcherStatus, dispatcher_id),
                                                    "bad_field", false, false, "dispatcher_id");
  expect_string_checks<crane_dds::DispatcherStatus>(
      s, [](auto& x, const std::string& v) { x.emergency_stopped_cranes()[0] = v; }, "bad_crane_id", false,
      false, "emergency_stopped_cranes[0]");
  auto full = s;
  full.emergency_stopped_cranes().clear();
  for (int i = 0; i < 64; ++i) full.emergency_stopped_cranes().push_back("crane-" + std::to_string(i));
  EXPECT_EQ(refusal(full), "");
  full.emergency_stopped_cranes().push_back("crane-64");
  EXPECT_EQ(refusal(full), "bad_field");
  auto b = s;
  b.beat(0);
  EXPECT_EQ(refusal(b), "bad_field");
  b = s;
  b.jobs_queued(0xFFFFFFFFu);
  EXPECT_EQ(refusal(b), "bad_field");
}

}  // namespace
}  // namespace crane::dds
