#pragma once
// The states a crane's controller reports and how a move ended: one set for the controller core
// (crane::control, which reports them), the dispatcher core (crane::dispatch, which reads them)
// and the interface (idl/crane.idl's ControllerState and MoveEnd, mapped by exhaustive switches in
// crane/dds/convert.h). The meaning of each value is the IDL's.

namespace crane {

/// What a controller status reports: the controller's modes, plus the one-sample transitions
/// Done and Stopped (crane_dds::ControllerState).
enum class ControllerState { kIdle, kTracking, kSettling, kDone, kStopping, kStopped, kFault, kEmergencyStop };

/// How the last move of a crane ended (crane_dds::MoveEnd).
enum class MoveEnd { kNone, kCompleted, kStopped, kAbandoned };

/// The name of a state or a move's end, as cranectl, crane_dds::to_string and the services' texts
/// spell it ("idle", "emergency_stop", "completed"); "unknown" for a value outside the enum.
constexpr const char* to_string(ControllerState state) {
  switch (state) {
    case ControllerState::kIdle: return "idle";
    case ControllerState::kTracking: return "tracking";
    case ControllerState::kSettling: return "settling";
    case ControllerState::kDone: return "done";
    case ControllerState::kStopping: return "stopping";
    case ControllerState::kStopped: return "stopped";
    case ControllerState::kFault: return "fault";
    case ControllerState::kEmergencyStop: return "emergency_stop";
  }
  return "unknown";
}

constexpr const char* to_string(MoveEnd end) {
  switch (end) {
    case MoveEnd::kNone: return "none";
    case MoveEnd::kCompleted: return "completed";
    case MoveEnd::kStopped: return "stopped";
    case MoveEnd::kAbandoned: return "abandoned";
  }
  return "unknown";
}

}  // namespace crane
