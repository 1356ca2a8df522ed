// The parts of the dispatcher core on their own: the phase graph (crane/dispatch/phase.h), a
// crane's lane (lane.h) and a request resolved against the plant (resolve.h).

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "crane/dispatch/lane.h"
#include "crane/dispatch/phase.h"
#include "crane/dispatch/resolve.h"

namespace crane::dispatch {
namespace {

const std::vector<Phase> kAll = {Phase::kQueued,    Phase::kAwaitingRest, Phase::kPlanning,     Phase::kHandingOver,
                                 Phase::kExecuting, Phase::kStopping,     Phase::kOutOfContact, Phase::kSucceeded,
                                 Phase::kFailed,    Phase::kRejected,     Phase::kCancelled};

TEST(PhaseGraph, FinalPhasesHaveNoSuccessorAndEveryLivePhaseCanEnd) {
  for (Phase from : kAll) {
    int successors = 0;
    bool can_end = false;
    for (Phase to : kAll) {
      if (!transition_allowed(from, to)) continue;
      ++successors;
      can_end = can_end || is_final(to);
      EXPECT_NE(from, to) << to_string(from) << " -> itself";
    }
    if (is_final(from)) {
      EXPECT_EQ(successors, 0) << to_string(from);
    } else {
      EXPECT_TRUE(can_end) << to_string(from) << " cannot end";
      EXPECT_TRUE(transition_allowed(from, Phase::kCancelled) || from == Phase::kStopping)
          << to_string(from) << ": a cancel must end it";
    }
  }
}

TEST(PhaseGraph, AMoveNeverGoesBackAndNothingSkipsTheHandOver) {
  for (Phase moving : {Phase::kExecuting, Phase::kStopping, Phase::kOutOfContact}) {
    for (Phase before : {Phase::kQueued, Phase::kAwaitingRest, Phase::kPlanning, Phase::kHandingOver}) {
      EXPECT_FALSE(transition_allowed(moving, before)) << to_string(moving) << " -> " << to_string(before);
    }
    EXPECT_FALSE(transition_allowed(moving, Phase::kRejected)) << "a job that may have moved is never 'rejected'";
  }
  for (Phase before : {Phase::kQueued, Phase::kAwaitingRest, Phase::kPlanning}) {
    EXPECT_FALSE(transition_allowed(before, Phase::kExecuting)) << to_string(before);
    EXPECT_FALSE(transition_allowed(before, Phase::kSucceeded)) << to_string(before);
  }
  EXPECT_FALSE(transition_allowed(Phase::kStopping, Phase::kExecuting)) << "a stop is never taken back";
  EXPECT_FALSE(transition_allowed(Phase::kStopping, Phase::kSucceeded)) << "a stopped job is cancelled";
}

TEST(PhaseGraph, ThePublishedStateFollowsThePhase) {
  EXPECT_EQ(public_state(Phase::kQueued), JobState::kQueued);
  for (Phase p : {Phase::kAwaitingRest, Phase::kPlanning, Phase::kHandingOver}) {
    EXPECT_EQ(public_state(p), JobState::kPlanning);
  }
  for (Phase p : {Phase::kExecuting, Phase::kStopping, Phase::kOutOfContact}) {
    EXPECT_EQ(public_state(p), JobState::kExecuting);
    EXPECT_TRUE(is_moving(p));
  }
  for (Phase p : {Phase::kSucceeded, Phase::kFailed, Phase::kRejected, Phase::kCancelled}) {
    EXPECT_EQ(phase_of(public_state(p)), p) << "a stored final state comes back as its phase";
  }
}

// ---------------------------------------------------------------------------- the lane

config::CraneConfig crane() {
  config::CraneConfig c = config::default_config().cranes.front();
  c.id = "a";
  return c;
}

TEST(Lane, QueueRunsByPriorityThenArrival) {
  Lane lane(crane(), 0.5);
  lane.enqueue("low-1", 0, 1);
  lane.enqueue("high", 5, 2);
  lane.enqueue("low-2", 0, 3);
  lane.enqueue("mid", 2, 4);
  EXPECT_EQ(lane.queued(), (std::vector<std::string>{"high", "mid", "low-1", "low-2"}));
  lane.remove("mid");
  EXPECT_EQ(lane.dequeue(), "high");
  EXPECT_EQ(lane.queued(), (std::vector<std::string>{"low-1", "low-2"}));
  EXPECT_EQ(lane.queue_size(), 2u);
}

TEST(Lane, AComponentSilentForSilentAfterIsMissing) {
  Lane lane(crane(), 0.5);
  EXPECT_EQ(lane.missing_component(0.0), "simulator") << "never heard";
  TelemetrySummary t;
  EXPECT_TRUE(lane.note_telemetry(t, 1.0, 1.0)) << "the stream comes up";
  EXPECT_FALSE(lane.note_telemetry(t, 1.1, 1.0));
  EXPECT_EQ(lane.missing_component(1.1), "controller");
  ControllerReport r;
  EXPECT_TRUE(lane.note_controller(r, 1.1));
  EXPECT_EQ(lane.missing_component(1.2), "");
  EXPECT_EQ(lane.missing_component(1.1 + 0.5 + 0.01), "simulator") << "silent for silent_after_s";
  EXPECT_TRUE(lane.lose(Component::kController));
  EXPECT_FALSE(lane.lose(Component::kController)) << "once is news";
  EXPECT_FALSE(lane.controller_fresh(1.2));
  EXPECT_TRUE(lane.unreachable(1.1 + 0.2)) << "both quiet";
}

// ---------------------------------------------------------------------------- resolve

config::PlantConfig plant() {
  config::PlantConfig p = config::default_config();
  p.planner.alpha = 5.0;
  p.planner.alpha_max = 100.0;
  return p;
}

TEST(Resolve, ZeroMeansThePlantsValue) {
  const auto p = plant();
  const auto c = crane();
  JobRequest r;
  const auto job = resolve(r, c, p);
  ASSERT_TRUE(job.ok()) << job.error().message;
  EXPECT_EQ(job->max_speed_mps, c.limits.trolley_speed_max_mps);
  EXPECT_EQ(job->limits.trolley_speed_max_mps, c.limits.trolley_speed_max_mps);
  EXPECT_EQ(job->alpha_s_per_rad, 5.0);
  EXPECT_EQ(job->payload_mass_kg, p.model.payload_mass_kg);
  r.max_speed_mps = c.limits.trolley_speed_max_mps / 2;
  r.alpha_s_per_rad = 7.0;
  const auto own = resolve(r, c, p);
  ASSERT_TRUE(own.ok());
  EXPECT_EQ(own->max_speed_mps, c.limits.trolley_speed_max_mps / 2);
  EXPECT_EQ(own->limits.trolley_speed_max_mps, c.limits.trolley_speed_max_mps / 2);
  EXPECT_EQ(own->alpha_s_per_rad, 7.0);
}

TEST(Resolve, RefusesWhatThePlannerWouldWithAMessageThatSaysWhatZeroMeans) {
  const auto p = plant();
  const auto c = crane();
  struct Case {
    JobRequest r;
    std::string code;
  };
  std::vector<Case> cases;
  JobRequest r;
  r.max_speed_mps = c.limits.trolley_speed_max_mps * 2;
  cases.push_back({r, "bad_speed_limit"});
  r = {};
  r.max_speed_mps = -0.1;
  cases.push_back({r, "bad_speed_limit"});
  r = {};
  r.alpha_s_per_rad = 101.0;
  cases.push_back({r, "bad_alpha"});
  r = {};
  r.alpha_s_per_rad = -1.0;
  cases.push_back({r, "bad_alpha"});
  r = {};
  r.payload_mass_kg = c.payload_max_kg * 2 + 1.0;
  cases.push_back({r, "overload"});
  r = {};
  r.cable_drop_m = std::numeric_limits<double>::infinity();
  cases.push_back({r, "not_finite"});
  for (const auto& k : cases) {
    const auto job = resolve(k.r, c, p);
    ASSERT_FALSE(job.ok()) << k.code;
    EXPECT_EQ(job.error().code, k.code);
    if (k.code != "not_finite") {
      EXPECT_NE(job.error().message.find("0 ="), std::string::npos) << job.error().message;
    }
  }
}

TEST(Resolve, AStartAHairBeyondALimitStartsFromTheLimit) {
  plan::CraneLimits limits = crane().limits;
  JobRequest r;
  const auto task = task_from(r, limits.rail_max_m + 0.001, limits.cable_min_m - 0.001, limits, 0.01);
  EXPECT_EQ(task.start_m, limits.rail_max_m);
  EXPECT_EQ(task.cable_start_m, limits.cable_min_m);
  const auto far = task_from(r, limits.rail_max_m + 1.0, limits.cable_min_m, limits, 0.01);
  EXPECT_EQ(far.start_m, limits.rail_max_m + 1.0) << "beyond the slack: the task check refuses it";
}

}  // namespace
}  // namespace crane::dispatch
