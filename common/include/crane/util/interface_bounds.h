#pragma once
// The size bounds of the DDS interface (idl/crane.idl), in one place for every part that
// checks, stores or cuts to them: the transport's validation (crane/dds/validate.h), the
// dispatcher core, the job store and the services.
//
// A bounded IDL string<N> holds at most N-1 bytes (Fast DDS 2.9 refuses to send a string of
// exactly N), so a value this project writes or accepts is at most N-1 bytes long.

#include <cstddef>

namespace crane::bounds {

/// Ids and codes (crane, job, submitter, planner, reason code): string<64>.
inline constexpr std::size_t kIdBytes = 63;
/// Texts (reason text, messages): string<256>.
inline constexpr std::size_t kTextBytes = 255;
/// Points of a Plan's trajectory: sequence<PlanSample, 4096>.
inline constexpr std::size_t kPlanSamples = 4096;
/// Legs of a route: Plan.legs, sequence<RouteLeg, 16>.
inline constexpr std::size_t kRouteLegs = 16;
/// Finished steps of a transport order: JobStatus.steps, sequence<StepReport, 4>.
inline constexpr std::size_t kOrderSteps = 4;

}  // namespace crane::bounds
