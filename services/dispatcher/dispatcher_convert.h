#pragma once
// IDL (crane_dds::*) <-> dispatcher core (crane::dispatch::*) conversions. Pure mapping, no
// decisions: an enum value outside the IDL's range makes the sample unusable (nullopt).

#include <optional>

#include "crane/dispatch/types.h"
#include "crane_dds/crane.h"

namespace crane::services {

dispatch::JobRequest from_idl(const crane_dds::JobRequest& r);
std::optional<dispatch::StopCommand> from_idl(const crane_dds::StopCommand& s);
/// A load confirmation; an action outside the IDL's enum: nullopt.
std::optional<dispatch::LoadHandling> from_idl(const crane_dds::LoadHandling& c);
crane_dds::LoadHandling to_idl(const dispatch::LoadHandling& c);
/// A reset (its own topic) as the core's StopKind::kReset; the submitter says who asked.
dispatch::StopCommand from_idl(const crane_dds::ResetCommand& r);
/// The payload is the IDL plan itself (std::shared_ptr<const crane_dds::Plan>), handed back in
/// HandOverPlan and written to crane/execute unchanged.
dispatch::Plan from_idl(const crane_dds::Plan& p);
std::optional<dispatch::ControllerReport> from_idl(const crane_dds::ControllerStatus& s);
dispatch::TelemetrySummary from_idl(const crane_dds::Telemetry& t);

crane_dds::JobStatus to_idl(const dispatch::JobStatus& s);
crane_dds::PlanRequest to_idl(const dispatch::PlanRequest& r);
crane_dds::StopCommand to_idl(const dispatch::StopCommand& s);

}  // namespace crane::services
