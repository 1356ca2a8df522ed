// fuzz_topic_seeds DIR: writes a seed corpus for every topic fuzzer, DIR/<Type>/<name>: valid
// samples serialised as Fast DDS sends them (encapsulation header, little endian), one of each
// type also big endian. deploy/run-fuzzers.sh runs it before the topic fuzzers.

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "crane_dds/cranePubSubTypes.h"
#include "crane/dds/validate.h"
#include "topic_samples.h"

namespace {

namespace fs = std::filesystem;
using namespace crane;

/// A seed must be a sample every reader accepts: a valid sample that survives the wire.
template <typename Sample>
void check(const std::string& name, const Sample& sample) {
  if (auto error = crane::dds::validate(sample)) {
    std::cerr << "fuzz_topic_seeds: seed " << name << " is invalid: " << error->message << "\n";
    std::exit(1);
  }
}

template <typename PubSub>
void write(const fs::path& dir, const std::string& name, const typename PubSub::type& sample) {
  check(name, sample);
  PubSub type;
  auto copy = sample;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  if (!type.serialize(&copy, &payload)) {
    std::cerr << "fuzz_topic_seeds: cannot serialise " << name << "\n";
    std::exit(1);
  }
  std::ofstream(dir / name, std::ios::binary)
      .write(reinterpret_cast<const char*>(payload.data), payload.length);
}

template <typename Sample>
void write_big_endian(const fs::path& dir, const std::string& name, const Sample& sample) {
  check(name, sample);
  std::vector<char> buffer(Sample::getCdrSerializedSize(sample) + 64);
  eprosima::fastcdr::FastBuffer fast(buffer.data(), buffer.size());
  eprosima::fastcdr::Cdr cdr(fast, eprosima::fastcdr::Cdr::BIG_ENDIANNESS, eprosima::fastcdr::Cdr::DDS_CDR);
  cdr.serialize_encapsulation();
  sample.serialize(cdr);
  std::ofstream(dir / name, std::ios::binary)
      .write(buffer.data(), static_cast<std::streamsize>(cdr.getSerializedDataLength()));
}

fs::path topic_dir(const fs::path& root, const char* type) {
  const fs::path dir = root / type;
  fs::create_directories(dir);
  return dir;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_topic_seeds DIR\n";
    return 2;
  }
  const fs::path root(argv[1]);
  using namespace crane_dds;

  auto d = topic_dir(root, "JobRequest");
  write<JobRequestPubSubType>(d, "job", fuzz::job_request("job-1", 0.6));
  write<JobRequestPubSubType>(d, "utf8", fuzz::job_request("auftrag-\xc3\xa4\xc3\xb6\xc3\xbc", 0.1));
  write_big_endian(d, "big-endian", fuzz::job_request("job-be", 0.9));
  auto diagonal = fuzz::job_request("job-y", 0.9);
  diagonal.crane_id("bridge-crane");
  diagonal.target_bridge_position_m(1.3);
  write<JobRequestPubSubType>(d, "bridge", diagonal);
  crane_dds::JobRequest order = fuzz::job_request("order-1", 0.0);
  order.crane_id("bridge-crane");
  order.cable_travel_m(0.0);
  order.cable_drop_m(0.0);
  order.from_location("bay-a");
  order.to_location("bay-b");
  order.load_height_m(0.1);
  write<JobRequestPubSubType>(d, "order", order);

  d = topic_dir(root, "JobStatus");
  write<JobStatusPubSubType>(d, "succeeded", fuzz::job_status());
  crane_dds::JobStatus order_status = fuzz::job_status();
  order_status.from_location("bay-a");
  order_status.to_location("bay-b");
  order_status.step(crane_dds::STEP_RELEASE);
  order_status.load_on_hook(true);
  for (auto step : {crane_dds::STEP_TO_PICK, crane_dds::STEP_ATTACH, crane_dds::STEP_CARRY}) {
    crane_dds::StepReport report;
    report.step(step);
    report.finished_ns(order_status.finished_ns());
    if (step != crane_dds::STEP_ATTACH) {
      report.plan(order_status.plan());
      report.outcome(order_status.outcome());
    }
    order_status.steps().push_back(report);
  }
  write<JobStatusPubSubType>(d, "order", order_status);
  write_big_endian(d, "big-endian", fuzz::job_status());

  d = topic_dir(root, "StopCommand");
  write<StopCommandPubSubType>(d, "cancel", fuzz::stop_command(STOP_CANCEL_JOB));
  write<StopCommandPubSubType>(d, "emergency", fuzz::stop_command(STOP_EMERGENCY));
  write_big_endian(d, "big-endian", fuzz::stop_command(STOP_EMERGENCY));

  d = topic_dir(root, "ResetCommand");
  write<ResetCommandPubSubType>(d, "operator", fuzz::reset_command());
  d = topic_dir(root, "LoadHandling");
  write<LoadHandlingPubSubType>(d, "attached", fuzz::load_handling(true));
  write<LoadHandlingPubSubType>(d, "released", fuzz::load_handling(false));
  write_big_endian(d, "big-endian", fuzz::reset_command());

  d = topic_dir(root, "PlanRequest");
  write<PlanRequestPubSubType>(d, "lab", fuzz::plan_request("lab-crane", 0.0, 0.6, 0.4, 0.4, 0.4));
  write<PlanRequestPubSubType>(d, "lab-hoist", fuzz::plan_request("lab-crane", 0.2, 0.8, 0.5, 0.3, 0.6));
  write<PlanRequestPubSubType>(d, "open", fuzz::plan_request("open-crane", -50.0, 200.0, 3.0, 1.5, 3.0));
  write<PlanRequestPubSubType>(d, "hoist-only", fuzz::plan_request("open-crane", 1.0, 1.0, 3.0, 1.0, 1.0));
  // Found by this fuzzer: a subnormal travel with subnormal cables kept plan_move busy for
  // seconds (the planner node now plans a travel below a nanometre as none).
  write<PlanRequestPubSubType>(d, "subnormal-travel",
                               fuzz::plan_request("open-crane", 0.0, 1.6e-314, 1.8e-307, 7.8e-62, 3.0));
  write_big_endian(d, "big-endian", fuzz::plan_request("lab-crane", 0.0, 0.6, 0.4, 0.4, 0.4));
  write<PlanRequestPubSubType>(d, "bridge-diagonal", fuzz::bridge_plan_request(0.1, 0.1, 0.9, 1.3));
  write<PlanRequestPubSubType>(d, "bridge-only", fuzz::bridge_plan_request(0.5, 0.1, 0.5, 1.4));

  d = topic_dir(root, "Plan");
  write<PlanPubSubType>(d, "symmetric", fuzz::plan(0.6, 0.4));
  write<PlanPubSubType>(d, "lowering", fuzz::plan(0.3, 0.6));
  write<PlanPubSubType>(d, "hoist-only", fuzz::plan(0.0, 0.6));
  write_big_endian(d, "big-endian", fuzz::plan(0.6, 0.4));
  write<PlanPubSubType>(d, "along-path", fuzz::bridge_plan(0.9, 1.3));

  d = topic_dir(root, "Telemetry");
  write<TelemetryPubSubType>(d, "moving", fuzz::telemetry(0.4, 0));
  write<TelemetryPubSubType>(d, "end-stop", fuzz::telemetry(1.02, 1));
  write_big_endian(d, "big-endian", fuzz::telemetry(0.4, 0));
  write<TelemetryPubSubType>(d, "bridge", fuzz::bridge_telemetry(0.7, 0));
  write<TelemetryPubSubType>(d, "runway-end-stop", fuzz::bridge_telemetry(1.52, 1));

  d = topic_dir(root, "ActuatorCommand");
  write<ActuatorCommandPubSubType>(d, "drive", fuzz::actuator_command(12.0, false));
  write<ActuatorCommandPubSubType>(d, "brake", fuzz::actuator_command(0.0, true));
  write_big_endian(d, "big-endian", fuzz::actuator_command(-3.0, false));

  d = topic_dir(root, "ControllerStatus");
  write<ControllerStatusPubSubType>(d, "tracking", fuzz::controller_status());
  write_big_endian(d, "big-endian", fuzz::controller_status());

  d = topic_dir(root, "PlannerStatus");
  write<PlannerStatusPubSubType>(d, "beat", fuzz::planner_status());
  write_big_endian(d, "big-endian", fuzz::planner_status());

  d = topic_dir(root, "DispatcherStatus");
  write<DispatcherStatusPubSubType>(d, "none-stopped", fuzz::dispatcher_status(0));
  write<DispatcherStatusPubSubType>(d, "three-stopped", fuzz::dispatcher_status(3));
  write_big_endian(d, "big-endian", fuzz::dispatcher_status(2));
  return 0;
}
