// Discovery on one host with more participants than one process per crane used to need: the
// loopback profile's initial peers must reach participants beyond the first 32 participant ids
// (maxInitialPeersRange). Real Fast DDS participants on loopback, DDS domain 56, all in this
// process (they take participant ids 0, 1, 2, ... as processes on one host would).

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <memory>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane_dds/cranePubSubTypes.h"
#include "crane/dds/participant.h"
#include "crane/dds/topics.h"

namespace crane::dds {
namespace {

// Participants of a plant of 20 cranes run one process per crane and service (two per crane),
// plus a dispatcher, a planner and MES clients.
constexpr int kParticipants = 48;

TEST(DdsDiscovery, ParticipantsBeyondTheFirst32FindEachOther) {
  ::setenv("CRANE_DOMAIN_ID", "56", 1);
  ::setenv("SKIP_DEFAULT_XML_FILE", "1", 1);
  auto config = config::load_plant_config(CRANE_CONFIG_DIR "/lab-crane.yaml");
  ASSERT_TRUE(config.ok()) << config.error().message;
  std::vector<std::unique_ptr<Participant>> participants;
  for (int i = 0; i < kParticipants; ++i) {
    auto p = Participant::create(*config, "crane-discovery-test-" + std::to_string(i), "mes");
    ASSERT_TRUE(p.ok()) << p.error().message;
    participants.push_back(std::move(p).value());
  }
  // The last two: both beyond id 32, so each finds the other only if the probe range covers it.
  Writer<crane_dds::DispatcherStatusPubSubType> writer(*participants[kParticipants - 2], kDispatcherStatusTopic);
  Reader<crane_dds::DispatcherStatusPubSubType> reader(*participants[kParticipants - 1], kDispatcherStatusTopic,
                                                       [](const crane_dds::DispatcherStatus&) {});
  EXPECT_TRUE(writer.wait_matched(1, std::chrono::seconds(15)))
      << "participants " << kParticipants - 2 << " and " << kParticipants - 1 << " did not discover each other";
  EXPECT_TRUE(reader.wait_matched(1, std::chrono::seconds(5)));
}

}  // namespace
}  // namespace crane::dds
