#pragma once
// Validation of every sample read from the DDS bus, before anything else sees it. Whatever
// arrives from the bus is untrusted: another vendor's participant, a stranger on the network, a
// buggy peer. dds::Reader calls validate() on every sample it takes and drops the invalid ones.
//
// Checks: strings are valid UTF-8, shorter than their IDL bound, free of control characters
// (crane::text); numbers are finite and within physical plausibility; sequences within their
// bound; counters and stamps plausible. Crane-specific limits (a plan against the rail, a command
// against the hoist range) are the cores' business, not this file's.
// The Error's code is "bad_job_id", "bad_crane_id" (the sample's job_id / crane_id field) or
// "bad_field" (any other field); the message names the type, the field and what is wrong with
// it, shows a string value only escaped (crane::text::printable, its first 40 bytes), and is
// clean text of at most 255 bytes: it fits a JobStatus.reason_text as it is.
//
// The plausibility ranges (namespace bounds below) are wide on purpose: they refuse what no crane
// can be (NaN, a cable of a light year, a force of a rocket), never a move a plant could ask for.
// What each field must satisfy, by kind of quantity:
//   ids, codes (string<64>)         at most 63 bytes (the N-1 rule: a received string of exactly
//                                   N bytes may be a longer one that Fast DDS cut), clean text;
//                                   job_id / crane_id / planner_id / dispatcher_id non-empty where
//                                   the IDL does not give "" a meaning
//   texts (string<256>)             at most 255 bytes, clean text, may be empty
//   positions                       |x| <= 1e4 m; differences of positions |dx| <= 2e4 m
//   speeds (trolley, cable)         |v| <= 1e3 m/s; accelerations |a| <= 1e4 m/s^2
//   forces                          |F| <= 1e7 N (an ActuatorCommand with brake = true: its
//                                   force and hoist set-point, ignored, need only be finite)
//   cable lengths                   (0, 1e4] m
//   swing angles                    planned |theta| < pi/2, measured |theta| <= pi;
//                                   swing rates |dtheta/dt| <= 1e3 rad/s
//   durations, times of a move      [0, 1e5] s (a ramp: 0 or [1e-6, 1e5] s); a crane's clock
//                                   (Telemetry.time_s, ControllerStatus.move_time_s) [0, 1e10] s
//   ramp direction                  exactly +1 or -1; k >= 0 with k T^6 / 64 < pi/2; gravity (0, 100]
//   speed limit Vmax                (0, 1e3] m/s (a JobRequest's 0 = plant limit); alpha
//                                   (0, 1e6] s/rad (JobRequest's 0 = plant default)
//   *_ns stamps                     >= 0 and at most 24 h ahead of this host's clock
//   sample, command and beat numbers >= 1; PlanRequest.attempt in [1, 1000];
//                                   JobRequest.priority in [-1e6, 1e6]; job counts <= 1e7
//   enums                           one of the values the IDL declares
//   sequences                       Plan.samples <= 4096 points, each in range, times not
//                                   decreasing; DispatcherStatus.emergency_stopped_cranes <= 64
//                                   clean non-empty ids
// A feasible Plan must also define a trajectory: its ramps are rebuilt (plan::make_trajectory)
// and the resulting stage times must be finite and match tf1_s, tf2_s and duration_s (relative
// 1e-3), so that no consumer integrates a degenerate ramp.

#include <cstddef>
#include <numbers>
#include <optional>
#include <string>

#include "crane/util/expected.h"
#include "crane/util/interface_bounds.h"
#include "crane_dds/crane.h"

namespace crane::dds {

std::optional<Error> validate(const crane_dds::JobRequest& sample);
std::optional<Error> validate(const crane_dds::JobStatus& sample);
std::optional<Error> validate(const crane_dds::StopCommand& sample);
std::optional<Error> validate(const crane_dds::ResetCommand& sample);
std::optional<Error> validate(const crane_dds::LoadHandling& sample);
std::optional<Error> validate(const crane_dds::PlanRequest& sample);
std::optional<Error> validate(const crane_dds::Plan& sample);
std::optional<Error> validate(const crane_dds::Telemetry& sample);
std::optional<Error> validate(const crane_dds::ActuatorCommand& sample);
std::optional<Error> validate(const crane_dds::ControllerStatus& sample);
std::optional<Error> validate(const crane_dds::PlannerStatus& sample);
std::optional<Error> validate(const crane_dds::DispatcherStatus& sample);

/// True when the id `id` (a received job or crane id) may be echoed in a reply: clean text,
/// non-empty, shorter than its bound.
bool echoable_id(const std::string& id);

/// The plausibility ranges validate() applies (see the table above).
namespace bounds {
using crane::bounds::kIdBytes;      ///< string<64>: at most 63 bytes (crane/util/interface_bounds.h)
using crane::bounds::kTextBytes;    ///< string<256>: at most 255 bytes
using crane::bounds::kPlanSamples;  ///< Plan.samples: at most 4096 points
using crane::bounds::kRouteLegs;    ///< Plan.legs: at most 16
using crane::bounds::kOrderSteps;   ///< JobStatus.steps: at most 4
inline constexpr std::size_t kStoppedCranes = 64;
inline constexpr double kPositionM = 1e4;
inline constexpr double kSpeedMps = 1e3;
inline constexpr double kAccelMps2 = 1e4;
inline constexpr double kForceN = 1e7;
inline constexpr double kCableM = 1e4;
inline constexpr double kDurationS = 1e5;
inline constexpr double kMinRampS = 1e-6;
inline constexpr double kCraneClockS = 1e10;
inline constexpr double kSwingRateRadps = 1e3;
inline constexpr double kPlannedSwingRad = std::numbers::pi / 2.0;  ///< exclusive
inline constexpr double kMeasuredSwingRad = std::numbers::pi;
inline constexpr double kGravityMps2 = 100.0;
inline constexpr double kAlpha = 1e6;
inline constexpr double kPayloadKg = 1e6;
inline constexpr double kObjective = 1e7;
inline constexpr long long kFutureStampNs = 24LL * 3600 * 1000000000;
inline constexpr int kMaxAttempt = 1000;
inline constexpr int kPriority = 1000000;
inline constexpr long long kJobCount = 10000000;
}  // namespace bounds

}  // namespace crane::dds
