// crane_dds_bench: latency of the DDS system over loopback (a benchmark, not a test).
//   * job submit -> EXECUTING status at the MES (validation, queueing, planning, hand-over to
//     the controller, status back), for --jobs short moves run one after the other;
//   * telemetry latency, publication (stamp_ns in the sample) -> arrival at the MES, at the
//     simulator's 1 kHz, for the whole run (idle and during the moves), with the loss count.
// Prints p50 / p99 / max. Starts the four services itself on $CRANE_DOMAIN_ID (default 79).
//   crane_dds_bench [--jobs N] [--idle-seconds S]
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "crane_dds/convert.h"
#include "system_fixture.h"

namespace {

struct Stats {
  std::size_t n = 0;
  double p50 = 0, p99 = 0, max = 0;
};

Stats stats(std::vector<double> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5))];
  };
  s.p50 = at(0.50);
  s.p99 = at(0.99);
  s.max = v.back();
  return s;
}

void print(const std::string& name, const Stats& s, const std::string& unit) {
  std::cout << std::fixed << std::setprecision(3) << name << ": n " << s.n << ", p50 " << s.p50 << " " << unit
            << ", p99 " << s.p99 << " " << unit << ", max " << s.max << " " << unit << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace crane;
  int jobs = 20;
  double idle_s = 5.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--jobs") jobs = std::atoi(argv[i + 1]);
    if (a == "--idle-seconds") idle_s = std::atof(argv[i + 1]);
  }
  if (std::getenv("CRANE_DOMAIN_ID") == nullptr) setenv("CRANE_DOMAIN_ID", "79", 1);
  setenv("SKIP_DEFAULT_XML_FILE", "1", 1);
  const std::string config_file = CRANE_IT_SOURCE_DIR "/lab-crane-bench.yaml";
  auto config = config::load_plant_config(config_file);
  if (!config) {
    std::cerr << config.error().message << "\n";
    return 3;
  }
  std::vector<std::unique_ptr<it::ServiceProcess>> services;
  const std::string logs = CRANE_IT_BINARY_DIR "/logs/bench";
  std::filesystem::create_directories(logs);
  for (const char* name : {"simulator", "controller", "planner", "dispatcher"}) {
    services.push_back(std::make_unique<it::ServiceProcess>(name, it::executable(name),
                                                            std::vector<std::string>{"--config", config_file},
                                                            logs + "/" + name + ".log"));
  }
  auto made = client::CraneClient::create(*config);
  if (!made) {
    std::cerr << made.error().message << "\n";
    return 5;
  }
  auto& mes = **made;
  if (!mes.wait_for_dispatcher(15.0) || !mes.wait_for_telemetry(10.0)) {
    std::cerr << "services not reachable\n";
    return 5;
  }

  std::mutex mutex;
  std::vector<double> telemetry_ms;
  std::uint64_t received = 0, lost = 0, last_number = 0;
  mes.on_telemetry([&](const crane_dds::Telemetry& t) {
    const double ms = (crane::dds::wall_ns() - t.stamp_ns()) * 1e-6;
    std::lock_guard lock(mutex);
    telemetry_ms.push_back(ms);
    ++received;
    if (last_number != 0 && t.sample_number() > last_number + 1) lost += t.sample_number() - last_number - 1;
    last_number = t.sample_number();
  });
  std::map<std::string, std::int64_t> executing_at;
  mes.on_status([&](const crane_dds::JobStatus& s) {
    if (s.state() != crane_dds::JOB_EXECUTING) return;
    std::lock_guard lock(mutex);
    executing_at.emplace(s.job_id(), crane::dds::wall_ns());
  });

  std::this_thread::sleep_for(std::chrono::duration<double>(idle_s));  // idle telemetry sample
  std::vector<double> submit_ms;
  int failed = 0;
  for (int i = 0; i < jobs; ++i) {
    crane_dds::JobRequest r;
    r.job_id("bench-" + std::to_string(i));
    r.crane_id(config->crane.id);
    r.target_position_m(i % 2 == 0 ? 0.3 : 0.0);
    r.cable_travel_m(0.4);
    r.cable_drop_m(0.4);
    r.submitter("crane_dds_bench");
    const std::int64_t t0 = crane::dds::wall_ns();
    mes.submit(r);
    const auto final_status = mes.wait_final(r.job_id(), 30.0);
    if (!final_status || final_status->state() != crane_dds::JOB_SUCCEEDED) {
      ++failed;
      continue;
    }
    std::lock_guard lock(mutex);
    if (auto it = executing_at.find(r.job_id()); it != executing_at.end())
      submit_ms.push_back((it->second - t0) * 1e-6);
  }
  mes.on_telemetry({});
  mes.on_status({});

  std::cout << "crane_dds_bench: " << jobs << " jobs (" << failed << " not succeeded), telemetry at "
            << config->simulator.telemetry_rate_hz << " Hz, control at " << config->controller.rate_hz
            << " Hz, loopback (UDPv4 127.0.0.1)\n";
  print("job submit -> executing", stats(submit_ms), "ms");
  {
    std::lock_guard lock(mutex);
    print("telemetry publish -> receive", stats(telemetry_ms), "ms");
    std::cout << "telemetry samples received " << received << ", lost (sequence gaps) " << lost << "\n";
  }
  int code = failed == 0 ? 0 : 1;
  for (auto it = services.rbegin(); it != services.rend(); ++it) {
    if ((*it)->stop(10.0) != 0) code = 1;
  }
  return code;
}
