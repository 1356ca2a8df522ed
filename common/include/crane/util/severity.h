#pragma once
// How serious a line that a core logs is. The cores (dispatch::Log effects, the controller
// core's StepOutput) state it with each line; the services map it onto their log's levels.

namespace crane {

enum class Severity {
  kDebug,  ///< detail for someone tracing a run
  kInfo,   ///< the normal course of a job or a crane
  kWarn,   ///< something went wrong that the system handles: a refusal, a loss, a fault
  kError,  ///< something the system cannot handle: the store fails, a component must be fixed
};

}  // namespace crane
