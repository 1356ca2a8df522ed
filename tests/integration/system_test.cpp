// End-to-end tests of the DDS system: dispatcher, planner, controller and simulator as real
// processes on a loopback DDS domain of their own, driven by an in-process MES client.
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

#include <cmath>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <numbers>
#include <sstream>

#include "crane/dds/convert.h"
#include "system_fixture.h"

namespace crane::it {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
using crane_dds::JobStatus;

/// Waits until the job's newest status is `state`.
bool reaches(const client::CraneClient& c, const std::string& job_id, crane_dds::JobState state,
             double timeout_s) {
  const auto s = c.wait_status(
      job_id, [&](const JobStatus& st) { return st.state() == state; }, timeout_s);
  return s && s->state() == state;
}


double max_gap_s(const std::vector<crane_dds::Telemetry>& samples) {
  double gap = 0.0;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    gap = std::max(gap, (samples[i].stamp_ns() - samples[i - 1].stamp_ns()) * 1e-9);
  }
  return gap;
}

}  // namespace

// The paper's experiment: x0 0 -> 0.6 m, cable 0.4 m, Vmax 0.3 m/s, alpha 5, PD kp 700 kd 200.
TEST_F(CraneSystemTest, PaperExperimentSucceedsWithinTolerances) {
  TelemetryLog log(*mes_);
  ASSERT_TRUE(mes_->submit(job("experiment", 0.6, 0.4, 0.3, 5.0)));
  const auto final_status = mes_->wait_final("experiment", 40.0);
  ASSERT_TRUE(final_status.has_value()) << "no status for the job";
  ASSERT_EQ(final_status->state(), crane_dds::JOB_SUCCEEDED)
      << final_status->reason_code().to_string() << ": " << final_status->reason_text().to_string();

  const auto& plan = final_status->plan();
  const auto& outcome = final_status->outcome();
  ASSERT_TRUE(plan.valid());
  ASSERT_TRUE(outcome.valid());
  EXPECT_NEAR(plan.duration_s(), 2.96, 0.1);
  EXPECT_NEAR(plan.peak_swing_rad(), 0.068, 0.01);
  EXPECT_LT(outcome.final_position_error_m(), 0.002);
  EXPECT_LT(outcome.residual_swing_rad(), 0.5 * kDeg);
  EXPECT_LE(outcome.max_swing_rad(), 1.10 * plan.peak_swing_rad());
  EXPECT_LE(outcome.max_speed_mps(), 0.3 * 1.05);

  // Telemetry for the whole move: on the MES's side every sample, no gap longer than 50 ms; on
  // the dispatcher's side the monitor stream (every monitor_every()-th sample, well below the full
  // rate), no gap longer than five of its periods.
  const double expected =
      (plan.duration_s() + config_.controller.settle_s) * config_.simulator.telemetry_rate_hz;
  const int every = config_.simulator.monitor_every();
  EXPECT_GE(outcome.telemetry_samples(), 0.9 * expected / every);
  EXPECT_LT(outcome.telemetry_samples(), 0.5 * expected)
      << "the dispatcher reads the down-sampled monitor stream, not every sample";
  EXPECT_LT(outcome.telemetry_gap_max_s(), 5.0 * every / config_.simulator.telemetry_rate_hz);
  const auto seen = log.between(final_status->started_ns(), final_status->finished_ns());
  EXPECT_GE(seen.size(), 0.9 * expected);
  EXPECT_LT(max_gap_s(seen), 0.05);

  // Every state change was published, in order.
  std::vector<crane_dds::JobState> states;
  for (const auto& s : mes_->history("experiment")) {
    if (states.empty() || states.back() != s.state()) states.push_back(s.state());
  }
  const std::vector<crane_dds::JobState> expected_states = {
      crane_dds::JOB_QUEUED, crane_dds::JOB_PLANNING, crane_dds::JOB_EXECUTING, crane_dds::JOB_SUCCEEDED};
  EXPECT_EQ(states, expected_states);
}

// Jobs submitted while another runs are queued in order, then each is planned from where the
// previous one ended (here also from the rail end, where the trolley settles a hair beyond
// the limit); a repeated job id gets its status back and is not run again.
TEST_F(CraneSystemTest, QueuedJobsStartWhereThePreviousOneEnded) {
  ASSERT_TRUE(mes_->submit(job("first", 0.6)));
  ASSERT_TRUE(reaches(*mes_, "first", crane_dds::JOB_EXECUTING, 20.0));
  ASSERT_TRUE(mes_->submit(job("second", 0.0)));
  const auto queued = mes_->wait_status(
      "second", [](const JobStatus&) { return true; }, 10.0);
  ASSERT_TRUE(queued.has_value());
  EXPECT_EQ(queued->state(), crane_dds::JOB_QUEUED);
  EXPECT_EQ(queued->queue_position(), 1);
  ASSERT_TRUE(mes_->submit(job("third", 0.3)));
  const auto third_queued = mes_->wait_status(
      "third", [](const JobStatus&) { return true; }, 10.0);
  ASSERT_TRUE(third_queued.has_value());
  EXPECT_EQ(third_queued->state(), crane_dds::JOB_QUEUED);
  EXPECT_EQ(third_queued->queue_position(), 2);
  EXPECT_FALSE(crane::dds::is_final(mes_->status("first")->state())) << "first job must still be running";

  std::optional<JobStatus> previous;
  for (const char* id : {"first", "second", "third"}) {
    const auto s = mes_->wait_final(id, 40.0);
    ASSERT_TRUE(s.has_value()) << id;
    ASSERT_EQ(s->state(), crane_dds::JOB_SUCCEEDED)
        << id << ": " << s->reason_code().to_string() << ": " << s->reason_text().to_string();
    EXPECT_LT(s->outcome().final_position_error_m(), 0.002) << id;
    if (previous) {
      EXPECT_NEAR(s->start_position_m(), previous->outcome().final_position_m(), 0.002) << id;
      EXPECT_GE(s->started_ns(), previous->finished_ns()) << id;
    }
    previous = s;
  }

  // Idempotent: the same id again (even with other values) answers the stored final status.
  const auto first = mes_->status("first");
  const std::size_t answers = mes_->history("first").size();
  ASSERT_TRUE(mes_->submit(job("first", 0.9)));
  ASSERT_TRUE(eventually([&] { return mes_->history("first").size() > answers; }, 10.0));
  const auto again = mes_->status("first");
  EXPECT_EQ(again->state(), crane_dds::JOB_SUCCEEDED);
  EXPECT_DOUBLE_EQ(again->target_position_m(), 0.6);
  EXPECT_EQ(again->started_ns(), first->started_ns());
  const auto t = mes_->latest_telemetry(config_.crane.id);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(t->trolley_position_m(), 0.3, 0.002);
  EXPECT_LT(std::abs(t->trolley_speed_mps()), 0.005);
}

// Bad jobs are rejected with their reason while the running job goes on unaffected.
TEST_F(CraneSystemTest, InvalidJobsAreRejectedWithoutDisturbingTheRunningJob) {
  ASSERT_TRUE(mes_->submit(job("good", 0.6)));
  ASSERT_TRUE(reaches(*mes_, "good", crane_dds::JOB_EXECUTING, 20.0));

  struct Case {
    std::string id;
    crane_dds::JobRequest request;
    std::string reason;
  };
  std::vector<Case> cases;
  cases.push_back({"beyond-rail", job("beyond-rail", 1.5), "beyond_rail"});
  // Refused at the DDS boundary (dds::validate), before the plant checks.
  cases.push_back({"nan-target", job("nan-target", std::numeric_limits<double>::quiet_NaN()), "bad_field"});
  auto unknown = job("unknown-crane", 0.3);
  unknown.crane_id("no-such-crane");
  cases.push_back({"unknown-crane", unknown, "unknown_crane"});
  cases.push_back({"too-fast", job("too-fast", 0.3, 0.4, 0.5), "bad_speed_limit"});
  cases.push_back({"cable-too-long", job("cable-too-long", 0.3, 2.0), "cable_out_of_range"});
  auto heavy = job("overload", 0.3);
  heavy.payload_mass_kg(config_.crane.payload_max_kg * 2.0);  // twice the rated load
  cases.push_back({"overload", heavy, "overload"});
  auto sideways = job("no-bridge", 0.3);
  sideways.target_bridge_position_m(0.5);  // this crane has no bridge (interface version 6)
  cases.push_back({"no-bridge", sideways, "no_bridge"});
  for (const auto& c : cases) ASSERT_TRUE(mes_->submit(c.request));
  for (const auto& c : cases) {
    const auto s = mes_->wait_final(c.id, 10.0);
    ASSERT_TRUE(s.has_value()) << c.id << ": no status";
    EXPECT_EQ(s->state(), crane_dds::JOB_REJECTED) << c.id;
    EXPECT_EQ(s->reason_code().to_string(), c.reason) << c.id << ": " << s->reason_text().to_string();
    EXPECT_FALSE(s->reason_text().to_string().empty()) << c.id;
  }
  EXPECT_EQ(mes_->status("good")->state(), crane_dds::JOB_EXECUTING) << "the running job must go on";
  const auto good = mes_->wait_final("good", 40.0);
  ASSERT_TRUE(good.has_value());
  EXPECT_EQ(good->state(), crane_dds::JOB_SUCCEEDED) << good->reason_code().to_string() << ": " << good->reason_text().to_string();
  EXPECT_LT(good->outcome().final_position_error_m(), 0.002);
}

// Cancel mid-move: the trolley comes to rest short of the target, swing-free (the plan's own
// deceleration with the cruise cut short), the job ends cancelled, and the next job runs.
TEST_F(CraneSystemTest, CancelMidMoveStopsTheTrolley) {
  TelemetryLog log(*mes_);
  ASSERT_TRUE(mes_->wait_for_stop_readers(2, 10.0)) << "dispatcher and controller must read stop commands";
  ASSERT_TRUE(mes_->submit(job("to-cancel", 0.6)));
  ASSERT_TRUE(reaches(*mes_, "to-cancel", crane_dds::JOB_EXECUTING, 20.0));
  ASSERT_TRUE(eventually(
      [&] {
        const auto t = mes_->latest_telemetry(config_.crane.id);
        return t && t->trolley_position_m() > 0.2;
      },
      10.0))
      << "the trolley did not start moving";
  ASSERT_TRUE(mes_->cancel("to-cancel", "integration-test"));
  const auto s = mes_->wait_final("to-cancel", 20.0);
  ASSERT_TRUE(s.has_value());
  ASSERT_EQ(s->state(), crane_dds::JOB_CANCELLED) << s->reason_code().to_string() << ": " << s->reason_text().to_string();
  EXPECT_EQ(s->reason_code().to_string(), "cancelled");
  ASSERT_TRUE(s->outcome().valid());
  EXPECT_LT(s->outcome().final_position_m(), 0.55) << "stopped short of the target";
  EXPECT_LE(s->outcome().max_swing_rad(), 1.10 * s->plan().peak_swing_rad());

  // At rest: the last 200 ms of telemetry before the final status show a still trolley and
  // almost no swing.
  const auto tail = log.between(s->finished_ns() - 200000000, s->finished_ns());
  ASSERT_FALSE(tail.empty());
  for (const auto& t : tail) {
    EXPECT_LT(std::abs(t.trolley_speed_mps()), 0.005);
    EXPECT_LT(std::abs(t.swing_rad()), 0.5 * kDeg);
  }
  // ... it stays there, and the crane takes the next job from where it stopped.
  ASSERT_TRUE(
      eventually([&] { return log.between(s->finished_ns() + 500000000, dds::wall_ns()).size() > 10; }, 5.0));
  const auto after = mes_->latest_telemetry(config_.crane.id);
  EXPECT_NEAR(after->trolley_position_m(), s->outcome().final_position_m(), 0.002);
  EXPECT_LT(std::abs(after->trolley_speed_mps()), 0.005);
  ASSERT_TRUE(mes_->submit(job("after-cancel", 0.1)));
  const auto next = mes_->wait_final("after-cancel", 30.0);
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(next->state(), crane_dds::JOB_SUCCEEDED) << next->reason_code().to_string() << ": " << next->reason_text().to_string();
  EXPECT_NEAR(next->start_position_m(), s->outcome().final_position_m(), 0.002);
}

// Queue order is priority first, then submission; an emergency stop cancels the running job
// and every queued one with reason emergency_stop, and stops the trolley.
TEST_F(CraneSystemTest, EmergencyStopCancelsRunningAndQueuedJobs) {
  ASSERT_TRUE(mes_->wait_for_stop_readers(2, 10.0));
  ASSERT_TRUE(mes_->submit(job("running", 0.6)));
  ASSERT_TRUE(reaches(*mes_, "running", crane_dds::JOB_EXECUTING, 20.0));
  ASSERT_TRUE(mes_->submit(job("waiting", 0.1)));
  ASSERT_TRUE(reaches(*mes_, "waiting", crane_dds::JOB_QUEUED, 10.0));
  auto urgent = job("urgent", 0.2);
  urgent.priority(5);
  ASSERT_TRUE(mes_->submit(urgent));
  ASSERT_TRUE(reaches(*mes_, "urgent", crane_dds::JOB_QUEUED, 10.0));
  const auto urgent_status =
      mes_->wait_status("urgent", [](const JobStatus& s) { return s.queue_position() == 1; }, 5.0);
  ASSERT_TRUE(urgent_status.has_value());
  EXPECT_EQ(urgent_status->queue_position(), 1) << "the higher priority runs next";
  EXPECT_TRUE(eventually([&] { return mes_->status("waiting")->queue_position() == 2; }, 5.0));

  // At full speed (the cruise), so that the abrupt stop leaves the payload swinging.
  ASSERT_TRUE(mes_->wait_status(
      "running", [](const JobStatus& s) { return s.state() == crane_dds::JOB_EXECUTING && s.progress() > 0.45; },
      20.0));
  std::mutex m;
  double swing_rad = 0.0;  // largest swing after the stop
  mes_->on_telemetry([&](const crane_dds::Telemetry& t) {
    std::lock_guard lock(m);
    swing_rad = std::max(swing_rad, std::abs(t.swing_rad()));
  });
  // The callback uses this scope's mutex: it goes before the scope does, also when an assertion
  // returns early (the DDS thread would lock a destroyed mutex).
  struct Unhook {
    client::CraneClient& c;
    ~Unhook() { c.on_telemetry({}); }
  } unhook{*mes_};
  ASSERT_TRUE(mes_->emergency_stop(config_.crane.id, "integration-test"));
  for (const char* id : {"running", "waiting", "urgent"}) {
    const auto s = mes_->wait_final(id, 20.0);
    ASSERT_TRUE(s.has_value()) << id;
    EXPECT_EQ(s->state(), crane_dds::JOB_CANCELLED) << id;
    EXPECT_EQ(s->reason_code().to_string(), "emergency_stop") << id;
  }
  ASSERT_TRUE(eventually(
      [&] {
        const auto t = mes_->latest_telemetry(config_.crane.id);
        return t && std::abs(t->trolley_speed_mps()) < 0.005;
      },
      5.0));
  // The abrupt stop left the payload swinging. The stop latches: the crane stays braked until a
  // reset; then the idle hold damps the swing, so the crane comes to rest by itself and the next
  // job runs (the dispatcher waits for rest before it plans).
  {
    std::lock_guard lock(m);
    std::cerr << "[ MEASURE  ] max_swing_after_emergency_stop_rad = " << swing_rad << "\n";
    EXPECT_GT(swing_rad, config_.dispatcher.rest_swing_rad) << "the stop left no swing to damp";
  }
  ASSERT_TRUE(mes_->wait_crane(
      config_.crane.id, [](const auto& s, const auto&) { return s && s->trolley_at_rest(); }, 10.0));
  ASSERT_FALSE(mes_->open_resets());
  ASSERT_TRUE(mes_->wait_for_reset_readers(2, 10.0));
  ASSERT_TRUE(mes_->reset(config_.crane.id, "integration-test"));
  ASSERT_TRUE(mes_->wait_crane(
      config_.crane.id,
      [](const auto& s, const auto& d) {
        return s && s->state() != crane_dds::CONTROLLER_EMERGENCY_STOP && d && d->emergency_stopped_cranes().empty();
      },
      10.0))
      << "the reset did not take effect";
  ASSERT_TRUE(mes_->submit(job("after-stop", 0.3)));
  const auto after = mes_->wait_final("after-stop", 30.0);
  ASSERT_TRUE(after.has_value());
  EXPECT_EQ(after->state(), crane_dds::JOB_SUCCEEDED) << after->reason_code().to_string() << ": " << after->reason_text().to_string();
  mes_->on_telemetry({});
}

// `cranectl submit --wait` returns 0 on success with the final status as JSON, and an MES that
// starts after the job finished still reads its final status (transient-local job status).
TEST_F(CraneSystemTest, LateMesReadsFinalStatus) {
  std::ostringstream out, err;
  client::SubmitOptions submit;
  submit.config_file = config_path();
  submit.job_id = "before-mes";
  submit.target_m = 0.5;
  submit.cable_travel_m = 0.4;
  submit.wait = true;
  submit.timeout_s = 40.0;
  submit.out = &out;
  submit.err = &err;
  ASSERT_EQ(client::cmd_submit(submit), client::kOk) << out.str() << err.str();
  const auto printed = nlohmann::json::parse(out.str());
  EXPECT_EQ(printed["state"], "succeeded");
  EXPECT_LT(printed["outcome"]["final_position_error_m"].get<double>(), 0.002);

  mes_.reset();  // no MES on the bus any more
  auto late = connect();
  ASSERT_NE(late, nullptr);
  const auto s = late->wait_final("before-mes", 10.0);
  ASSERT_TRUE(s.has_value()) << "a late MES must read the stored status";
  EXPECT_EQ(s->state(), crane_dds::JOB_SUCCEEDED);
  EXPECT_TRUE(s->outcome().valid());

  std::ostringstream status_out, status_err;
  client::StatusOptions status;
  status.config_file = config_path();
  status.job_id = "before-mes";
  status.out = &status_out;
  status.err = &status_err;
  ASSERT_EQ(client::cmd_status(status), client::kOk) << status_err.str();
  EXPECT_EQ(nlohmann::json::parse(status_out.str())["state"], "succeeded");
}

// The planner answers a job it cannot plan with a plan that says why; the dispatcher rejects
// the job with that reason. (Here the planner's plant allows almost no swing.)
class InfeasiblePlanTest : public CraneSystemTest {
 protected:
  void SetUp() override {
    std::ifstream in(config_path());
    std::stringstream text;
    text << in.rdbuf();
    std::string yaml = text.str();
    const std::string limit = "swing_limit_rad: 0.2";
    ASSERT_NE(yaml.find(limit), std::string::npos);
    yaml.replace(yaml.find(limit), limit.size(), "swing_limit_rad: 0.00001");
    const std::string profile = "../../configs/loopback-profile.xml";
    ASSERT_NE(yaml.find(profile), std::string::npos);
    yaml.replace(yaml.find(profile), profile.size(),
                 CRANE_IT_SOURCE_DIR "/../../configs/loopback-profile.xml");
    const std::string path = std::string(CRANE_IT_BINARY_DIR) + "/planner-tiny-swing.yaml";
    std::ofstream(path) << yaml;
    service_config_["planner"] = path;
    CraneSystemTest::SetUp();
  }
};

TEST_F(InfeasiblePlanTest, InfeasibleJobIsRejectedWithThePlannersReason) {
  ASSERT_TRUE(mes_->submit(job("infeasible", 0.6)));
  const auto s = mes_->wait_final("infeasible", 20.0);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->state(), crane_dds::JOB_REJECTED);
  EXPECT_EQ(s->reason_code().to_string(), "infeasible");
  EXPECT_NE(s->reason_text().to_string().find("swing_limit"), std::string::npos) << s->reason_text().to_string();
  // The crane never moved.
  const auto t = mes_->latest_telemetry(config_.crane.id);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(t->trolley_position_m(), 0.0, 1e-6);
}

// A bad plant file stops a service at start-up with file:line: key: reason and exit code 2.
TEST(ServiceStartup, BadConfigStopsWithFileLineKeyReason) {
  const std::string path = std::string(CRANE_IT_BINARY_DIR) + "/bad-plant.yaml";
  {
    std::ofstream f(path);
    f << "crane:\n  id: lab-crane\ncontroller:\n  kp_npm: -3\n";
  }
  for (const char* service : {"dispatcher", "planner", "controller", "simulator"}) {
    std::string output;
    EXPECT_EQ(run_to_completion(executable(service), {"--config", path}, output), 2)
        << service << ": " << output;
    EXPECT_NE(output.find("bad-plant.yaml:4: controller.kp_npm:"), std::string::npos)
        << service << ": " << output;
  }
}

// The default DDS settings keep a participant on loopback: no built-in transports, UDPv4
// white-listed to 127.0.0.1, no shared memory, unicast initial peer 127.0.0.1.
TEST(LoopbackDefault, ParticipantUsesOnlyLoopbackTransports) {
  for (const bool from_file : {false, true}) {
    config::PlantConfig config = config::default_config();
    if (from_file) {
      auto loaded = config::load_plant_config(config_path());
      ASSERT_TRUE(loaded.ok());
      config = *loaded;
    }
    auto participant = dds::Participant::create(config, "loopback-check", "mes");
    ASSERT_TRUE(participant.ok()) << participant.error().message;
    const auto qos = (*participant)->get()->get_qos();
    EXPECT_FALSE(qos.transport().use_builtin_transports);
    bool udp_loopback_only = false, shm = false;
    for (const auto& t : qos.transport().user_transports) {
      if (auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t)) {
        udp_loopback_only = udp->interfaceWhiteList == std::vector<std::string>{"127.0.0.1"};
      }
      if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) shm = true;
    }
    EXPECT_TRUE(udp_loopback_only) << (from_file ? "profile file" : "built-in profile");
    EXPECT_FALSE(shm) << "no SHM: a killed service's stale ports cut off its restart (loopback-profile.xml)";
    const auto& peers = qos.wire_protocol().builtin.initialPeersList;
    ASSERT_FALSE(peers.empty());
    for (const auto& locator : peers) {
      EXPECT_EQ(eprosima::fastrtps::rtps::IPLocator::toIPv4string(locator), "127.0.0.1");
    }
  }
}

}  // namespace crane::it
