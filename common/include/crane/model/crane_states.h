#pragma once
// The states a crane's controller reports and how a move ended: one set for the controller core
// (crane::control, which reports them), the dispatcher core (crane::dispatch, which reads them)
// and the interface (idl/crane.idl's ControllerState and MoveEnd, mapped by exhaustive switches in
// crane_dds/convert.h). The meaning of each value is the IDL's.

#include <type_traits>

namespace crane {

/// What a controller status reports: the controller's modes, plus the one-sample transitions
/// Done and Stopped (crane_dds::ControllerState).
enum class ControllerState { kIdle, kTracking, kSettling, kDone, kStopping, kStopped, kFault, kEmergencyStop };

/// How the last move of a crane ended (crane_dds::MoveEnd).
enum class MoveEnd { kNone, kCompleted, kStopped, kAbandoned };

namespace detail {

constexpr const char* name_of(ControllerState state) {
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

constexpr const char* name_of(MoveEnd end) {
  switch (end) {
    case MoveEnd::kNone: return "none";
    case MoveEnd::kCompleted: return "completed";
    case MoveEnd::kStopped: return "stopped";
    case MoveEnd::kAbandoned: return "abandoned";
  }
  return "unknown";
}

}  // namespace detail

/// The name of a state or a move's end, as cranectl and crane_dds::to_string spell it ("idle",
/// "emergency_stop", "completed"); "unknown" for a value outside the enum.
///
/// A template only so that it never collides with an older non-template overload of the same
/// name for these enums: the dispatcher core still defines its own upper-case
/// dispatch::to_string(ControllerState) for its texts, which then wins where both are visible
/// (overload resolution prefers a non-template); once that one goes, this one is found there.
template <typename State>
  requires std::is_same_v<State, ControllerState> || std::is_same_v<State, MoveEnd>
constexpr const char* to_string(State state) {
  return detail::name_of(state);
}

}  // namespace crane
