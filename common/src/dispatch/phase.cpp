#include "crane/dispatch/phase.h"

#include <algorithm>
#include <array>
#include <initializer_list>
#include <utility>

namespace crane::dispatch {
namespace {

using P = Phase;

struct Edges {
  Phase from;
  std::initializer_list<Phase> to;
};

/// The phase graph (crane/dispatch/phase.h). A final phase has no row.
constexpr std::array<Edges, 8> kTransitions = {{
    {P::kQueued, {P::kAwaitingRest, P::kRejected, P::kCancelled, P::kFailed}},
    {P::kAwaitingRest, {P::kPlanning, P::kRejected, P::kFailed, P::kCancelled}},
    {P::kPlanning, {P::kHandingOver, P::kAwaitingRest, P::kRejected, P::kFailed, P::kCancelled}},
    {P::kHandingOver, {P::kExecuting, P::kFailed, P::kCancelled}},
    {P::kExecuting, {P::kStopping, P::kOutOfContact, P::kSucceeded, P::kFailed, P::kCancelled, P::kAwaitingLoad}},
    {P::kStopping, {P::kOutOfContact, P::kCancelled, P::kFailed}},
    {P::kOutOfContact, {P::kExecuting, P::kStopping, P::kSucceeded, P::kFailed, P::kCancelled, P::kAwaitingLoad}},
    {P::kAwaitingLoad, {P::kAwaitingRest, P::kSucceeded, P::kFailed, P::kCancelled}},
}};

}  // namespace

bool transition_allowed(Phase from, Phase to) {
  for (const Edges& edges : kTransitions) {
    if (edges.from == from) return std::find(edges.to.begin(), edges.to.end(), to) != edges.to.end();
  }
  return false;
}

bool is_moving(Phase p) { return p == P::kExecuting || p == P::kStopping || p == P::kOutOfContact; }

bool is_final(Phase p) { return dispatch::is_final(public_state(p)); }

const char* to_string(Phase p) {
  switch (p) {
    case P::kQueued: return "queued";
    case P::kAwaitingRest: return "awaiting_rest";
    case P::kPlanning: return "planning";
    case P::kHandingOver: return "handing_over";
    case P::kExecuting: return "executing";
    case P::kStopping: return "stopping";
    case P::kOutOfContact: return "out_of_contact";
    case P::kAwaitingLoad: return "awaiting_load";
    case P::kSucceeded: return "succeeded";
    case P::kFailed: return "failed";
    case P::kRejected: return "rejected";
    case P::kCancelled: return "cancelled";
  }
  return "?";
}

JobState public_state(Phase p) {
  switch (p) {
    case P::kQueued: return JobState::kQueued;
    case P::kAwaitingRest:
    case P::kPlanning:
    case P::kHandingOver: return JobState::kPlanning;
    case P::kExecuting:
    case P::kStopping:
    case P::kOutOfContact:
    case P::kAwaitingLoad: return JobState::kExecuting;
    case P::kSucceeded: return JobState::kSucceeded;
    case P::kFailed: return JobState::kFailed;
    case P::kRejected: return JobState::kRejected;
    case P::kCancelled: return JobState::kCancelled;
  }
  return JobState::kFailed;
}

Phase phase_of(JobState s) {
  switch (s) {
    case JobState::kSucceeded: return P::kSucceeded;
    case JobState::kFailed: return P::kFailed;
    case JobState::kRejected: return P::kRejected;
    case JobState::kCancelled: return P::kCancelled;
    case JobState::kQueued:
    case JobState::kPlanning:
    case JobState::kExecuting: return P::kQueued;
  }
  return P::kQueued;
}

}  // namespace crane::dispatch
