// dds::Writer::write_once: a writer of per-job instances (plan requests, plans) must not run out
// of instances after max_instances (20 000) job ids. A real Fast DDS participant on loopback,
// DDS domain 55, no reader.

#include <gtest/gtest.h>

#include <cstdlib>

#include "crane/config/plant_config.h"
#include "crane_dds/cranePubSubTypes.h"
#include "crane/dds/participant.h"
#include "crane/dds/topics.h"

namespace crane::dds {
namespace {

constexpr int kMoreThanMaxInstances = 20001;

std::unique_ptr<Participant> participant() {
  ::setenv("CRANE_DOMAIN_ID", "55", 1);
  ::setenv("SKIP_DEFAULT_XML_FILE", "1", 1);
  auto config = config::load_plant_config(CRANE_CONFIG_DIR "/lab-crane.yaml");
  EXPECT_TRUE(config.ok());
  if (!config.ok()) return nullptr;
  auto p = Participant::create(*config, "crane-instances-test", "dispatcher");
  EXPECT_TRUE(p.ok()) << (p.ok() ? "" : p.error().message);
  return p.ok() ? std::move(p).value() : nullptr;
}

crane_dds::PlanRequest request(int i) {
  crane_dds::PlanRequest r;
  r.job_id("job-" + std::to_string(i));
  r.crane_id("lab-crane");
  return r;
}

TEST(DdsInstances, APlainWriterRunsOutOfInstancesAndWriteOnceDoesNot) {
  auto p = participant();
  ASSERT_NE(p, nullptr);
  {
    // What Fast DDS 2.9 does to a writer that never unregisters: the 20 001st job id is refused.
    Writer<crane_dds::PlanRequestPubSubType> plain(*p, kPlanRequestTopic);
    int written = 0;
    for (int i = 0; i < kMoreThanMaxInstances; ++i) written += plain.write(request(i)) ? 1 : 0;
    EXPECT_EQ(written, kMoreThanMaxInstances - 1);
  }
  Writer<crane_dds::PlanRequestPubSubType> once(*p, kPlanRequestTopic);
  int written = 0;
  // Each job id twice (a second plan attempt), as the dispatcher does.
  for (int i = 0; i < kMoreThanMaxInstances + 100; ++i) {
    written += once.write_once(request(i)) ? 1 : 0;
    if (i % 10 == 0) once.write_once(request(i));
    if (i % 1000 == 0) once.retire_acknowledged();  // a node's tick
  }
  EXPECT_EQ(written, kMoreThanMaxInstances + 100) << "write_once must free each job id's instance";
  // No reader: everything written counts as acknowledged, so every queued instance goes.
  EXPECT_GT(once.retiring(), 0u);
  once.retire_acknowledged();
  EXPECT_EQ(once.retiring(), 0u);
}

}  // namespace
}  // namespace crane::dds
