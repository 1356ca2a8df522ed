// The controller's states and a move's end: crane::to_string, and the one mapping core <-> IDL
// (crane/dds/convert.h), round-tripped for every enumerator.

#include <gtest/gtest.h>

#include <array>
#include <set>
#include <string>

#include "crane/model/crane_states.h"
#include "crane/dds/convert.h"

namespace crane {
namespace {

constexpr std::array kStates = {ControllerState::kIdle,     ControllerState::kTracking, ControllerState::kSettling,
                                ControllerState::kDone,     ControllerState::kStopping, ControllerState::kStopped,
                                ControllerState::kFault,    ControllerState::kEmergencyStop};
constexpr std::array kEnds = {MoveEnd::kNone, MoveEnd::kCompleted, MoveEnd::kStopped, MoveEnd::kAbandoned};

TEST(CraneStates, EveryStateRoundTripsThroughTheIdl) {
  std::set<crane_dds::ControllerState> seen;
  for (const ControllerState state : kStates) {
    const crane_dds::ControllerState idl = dds::to_idl(state);
    EXPECT_TRUE(seen.insert(idl).second) << to_string(state);
    EXPECT_EQ(dds::from_idl(idl), state) << to_string(state);
    // The IDL's own name is the core's.
    EXPECT_EQ(std::string(dds::to_string(idl)), to_string(state));
  }
  EXPECT_EQ(seen.size(), kStates.size());
}

TEST(CraneStates, EveryMoveEndRoundTripsThroughTheIdl) {
  std::set<crane_dds::MoveEnd> seen;
  for (const MoveEnd end : kEnds) {
    const crane_dds::MoveEnd idl = dds::to_idl(end);
    EXPECT_TRUE(seen.insert(idl).second) << to_string(end);
    EXPECT_EQ(dds::from_idl(idl), end) << to_string(end);
  }
  EXPECT_EQ(seen.size(), kEnds.size());
}

TEST(CraneStates, IdlValuesOutsideTheEnumAreRefused) {
  EXPECT_FALSE(dds::from_idl(static_cast<crane_dds::ControllerState>(crane_dds::CONTROLLER_EMERGENCY_STOP + 1)));
  EXPECT_FALSE(dds::from_idl(static_cast<crane_dds::MoveEnd>(crane_dds::MOVE_END_ABANDONED + 1)));
}

TEST(CraneStates, Names) {
  EXPECT_STREQ(to_string(ControllerState::kIdle), "idle");
  EXPECT_STREQ(to_string(ControllerState::kEmergencyStop), "emergency_stop");
  EXPECT_STREQ(to_string(MoveEnd::kCompleted), "completed");
  EXPECT_STREQ(to_string(MoveEnd::kAbandoned), "abandoned");
  std::set<std::string> names;
  for (const ControllerState state : kStates) names.insert(to_string(state));
  EXPECT_EQ(names.size(), kStates.size());
}

}  // namespace
}  // namespace crane
