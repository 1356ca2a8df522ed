// crane_dds_bench: latency of the DDS system over loopback (a benchmark, not a test).
//   * job submit -> EXECUTING status at the MES (validation, queueing, planning, hand-over to
//     the controller, status back), for --jobs short moves run one after the other;
//   * telemetry latency, publication (stamp_ns in the sample) -> arrival at the MES, at the
//     simulator's 1 kHz, for the whole run (idle and during the moves), with the loss count
//     (sequence gaps in sample_number).
// Each is measured with the bus open and/or secured (DDS Security: PKI-DH authentication,
// access control, AES-GCM-GMAC on every topic, as deploy/security/make-plant-certs.sh's governance
// asks). For the secured run the bench issues a plant CA and the role files into a temporary
// directory with make-plant-certs.sh (removed afterwards), and points $CRANE_SECURITY_DIR at it
// for the four services (each takes its own role) and for its own client (the mes role); the open
// run clears $CRANE_SECURITY_DIR. Each run starts the four services afresh on
// $CRANE_DOMAIN_ID (default 79) with lab-crane-bench.yaml and stops them at its end.
// Prints p50 / p99 / max per run and, with both runs, a table: open, secured, difference.
//   crane_dds_bench [--jobs N] [--idle-seconds S] [--security on|off|both]   (default both)
// Exit codes (crane::ExitCode): 0 every job succeeded and every service exited cleanly,
// 1 otherwise, 3 plant file, 4 usage, 5 services not reachable or certificates not issued.
#include <stdlib.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "crane/dds/convert.h"
#include "crane/util/text.h"
#include "system_fixture.h"

namespace {

namespace fs = std::filesystem;
using crane::ExitCode;
using crane::text::number;
constexpr auto kFixed = crane::text::Notation::kFixed;

struct Stats {
  std::size_t n = 0;
  double p50 = 0, p99 = 0, max = 0;
};

/// The figures of one run (one security mode).
struct RunResult {
  std::string mode;  ///< "open" or "secured"
  int code = ExitCode::kOk;
  std::string error;  ///< why the run did not measure ("" when it did)
  int jobs = 0;
  int failed = 0;                     ///< jobs that did not succeed in time
  std::vector<std::string> failures;  ///< per such job: id, final state and reason
  Stats submit_ms;
  Stats telemetry_ms;
  std::uint64_t received = 0;
  std::uint64_t lost = 0;
};

struct Options {
  int jobs = 20;
  double idle_s = 5.0;
  bool open = true;
  bool secured = true;
};

constexpr double kReachTimeoutS = 30.0;         // services up and matched (secured: handshakes)
constexpr double kTelemetryTimeoutS = 10.0;     // first telemetry sample after matching
constexpr double kJobTimeoutS = 30.0;           // one job to its final state
constexpr double kStopTimeoutS = 10.0;          // one service's exit after SIGTERM
constexpr double kCertificatesTimeoutS = 60.0;  // make-plant-certs.sh

crane::Expected<Options> parse_options(int argc, char** argv);
std::optional<std::string> issue_certificates(std::string& error);
RunResult run(const std::string& mode, const std::string& config_file,
              const crane::config::PlantConfig& config, const Options& options,
              const std::string& security_dir);
void print_run(const RunResult& r, const crane::config::PlantConfig& config);
void print_comparison(const RunResult& open, const RunResult& secured);

}  // namespace

int main(int argc, char** argv) {
  using namespace crane;
  auto options = parse_options(argc, argv);
  if (!options) {
    std::cerr << "crane_dds_bench: " << options.error().message
              << "\nusage: crane_dds_bench [--jobs N] [--idle-seconds S] [--security on|off|both]\n";
    return ExitCode::kUsageError;
  }
  if (std::getenv("CRANE_DOMAIN_ID") == nullptr) setenv("CRANE_DOMAIN_ID", "79", 1);
  setenv("SKIP_DEFAULT_XML_FILE", "1", 1);
  const std::string config_file = CRANE_IT_SOURCE_DIR "/lab-crane-bench.yaml";
  auto config = config::load_plant_config(config_file);
  if (!config) {
    std::cerr << config.error().message << "\n";
    return ExitCode::kConfigError;
  }

  std::vector<RunResult> results;
  if (options->open) results.push_back(run("open", config_file, *config, *options, ""));
  if (options->secured) {
    std::string error;
    if (auto dir = issue_certificates(error)) {
      results.push_back(run("secured", config_file, *config, *options, *dir));
      std::error_code ec;
      fs::remove_all(*dir, ec);  // holds the CA key
    } else {
      RunResult r;
      r.mode = "secured";
      r.code = ExitCode::kNoSystem;
      r.error = error;
      results.push_back(r);
    }
  }

  int code = ExitCode::kOk;
  for (const auto& r : results) {
    print_run(r, *config);
    code = std::max(code, r.code);
  }
  if (results.size() == 2) print_comparison(results[0], results[1]);
  return code;
}

namespace {

crane::Expected<Options> parse_options(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; i += 2) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return crane::Error{"usage", a + " needs a value"};
    const std::string v = argv[i + 1];
    char* end = nullptr;
    if (a == "--jobs") {
      const long n = std::strtol(v.c_str(), &end, 10);
      if (end == v.c_str() || *end != '\0' || n < 1 || n > 100000)
        return crane::Error{"usage", "--jobs: '" + v + "' is not a count in 1..100000"};
      o.jobs = static_cast<int>(n);
    } else if (a == "--idle-seconds") {
      const double s = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !(s >= 0.0) || s > 3600.0)
        return crane::Error{"usage", "--idle-seconds: '" + v + "' is not a time in 0..3600 s"};
      o.idle_s = s;
    } else if (a == "--security") {
      if (v != "on" && v != "off" && v != "both")
        return crane::Error{"usage", "--security: '" + v + "' is not on, off or both"};
      o.open = v != "on";
      o.secured = v != "off";
    } else {
      return crane::Error{"usage", "unknown option '" + a + "'"};
    }
  }
  return o;
}

/// Issues a plant CA and the role files into a new temporary directory; its path, or nullopt with
/// `error` set.
std::optional<std::string> issue_certificates(std::string& error) {
  std::string pattern = (fs::temp_directory_path() / "crane-bench-security-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    error = "cannot create a temporary directory for the certificates";
    return std::nullopt;
  }
  const std::string script = CRANE_IT_SOURCE_DIR "/../../deploy/security/make-plant-certs.sh";
  std::string output;
  const int code =
      crane::it::run_to_completion("/bin/bash", {script, pattern}, output, kCertificatesTimeoutS);
  if (code != 0) {
    error = "make-plant-certs.sh exited " + std::to_string(code) + ":\n" + output;
    std::error_code ec;
    fs::remove_all(pattern, ec);
    return std::nullopt;
  }
  return pattern;
}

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

/// Starts the four services (secured with `security_dir` when not ""), measures, stops them.
RunResult run(const std::string& mode, const std::string& config_file,
              const crane::config::PlantConfig& config, const Options& options,
              const std::string& security_dir) {
  using namespace crane;
  RunResult result;
  result.mode = mode;
  result.jobs = options.jobs;
  // Children inherit the environment (fork/exec): this secures (or opens) services and client.
  if (security_dir.empty()) {
    unsetenv("CRANE_SECURITY_DIR");
  } else {
    setenv("CRANE_SECURITY_DIR", security_dir.c_str(), 1);
  }

  const std::string logs = CRANE_IT_BINARY_DIR "/logs/bench/" + mode;
  fs::create_directories(logs);
  it::remove_job_stores(logs);
  std::vector<std::unique_ptr<it::ServiceProcess>> services;
  for (const char* name : {"simulator", "controller", "planner", "dispatcher"}) {
    services.push_back(std::make_unique<it::ServiceProcess>(name, it::executable(name),
                                                            std::vector<std::string>{"--config", config_file},
                                                            logs + "/" + name + ".log"));
  }
  auto stop_services = [&] {
    for (auto it = services.rbegin(); it != services.rend(); ++it) {
      if ((*it)->stop(kStopTimeoutS) != 0) {
        result.code = std::max<int>(result.code, ExitCode::kJobFailed);
        result.error += (result.error.empty() ? "" : "; ") + (*it)->name() + " did not exit cleanly (log " +
                        (*it)->log_file() + ")";
      }
    }
  };

  auto made = client::CraneClient::create(config);
  if (!made) {
    result.code = ExitCode::kNoSystem;
    result.error = made.error().message;
    stop_services();
    return result;
  }
  auto mes = std::move(made).value();
  if (!mes->wait_for_dispatcher(kReachTimeoutS) || !mes->wait_for_telemetry(kTelemetryTimeoutS)) {
    result.code = ExitCode::kNoSystem;
    result.error = "services not reachable (logs in " + logs + ")";
    mes.reset();
    stop_services();
    return result;
  }
  // The services say how their participant is set up; a secured run must be secured throughout.
  for (const auto& s : services) {
    const std::string expected = security_dir.empty() ? "unsecured" : "secured as " + s->name();
    const bool logged = it::eventually(
        [&] { return it::read_file(s->log_file()).find(expected) != std::string::npos; }, kTelemetryTimeoutS);
    if (!logged) {
      result.code = ExitCode::kNoSystem;
      result.error = s->name() + " does not report '" + expected + "' (log " + s->log_file() + ")";
      mes.reset();
      stop_services();
      return result;
    }
  }

  std::mutex mutex;
  std::vector<double> telemetry_ms;
  std::uint64_t last_number = 0;
  mes->on_telemetry([&](const crane_dds::Telemetry& t) {
    const double ms = (crane::dds::wall_ns() - t.stamp_ns()) * 1e-6;
    std::lock_guard lock(mutex);
    telemetry_ms.push_back(ms);
    ++result.received;
    if (last_number != 0 && t.sample_number() > last_number + 1)
      result.lost += t.sample_number() - last_number - 1;
    last_number = t.sample_number();
  });
  std::map<std::string, std::int64_t> executing_at;
  mes->on_status([&](const crane_dds::JobStatus& s) {
    if (s.state() != crane_dds::JOB_EXECUTING) return;
    std::lock_guard lock(mutex);
    executing_at.emplace(s.job_id().to_string(), crane::dds::wall_ns());
  });

  std::this_thread::sleep_for(std::chrono::duration<double>(options.idle_s));  // idle telemetry sample
  std::vector<double> submit_ms;
  for (int i = 0; i < options.jobs; ++i) {
    crane_dds::JobRequest r;
    r.job_id("bench-" + mode + "-" + std::to_string(i));
    r.crane_id(config.crane.id);
    r.target_position_m(i % 2 == 0 ? 0.3 : 0.0);
    r.cable_travel_m(0.4);
    r.cable_drop_m(0.4);
    r.submitter("crane_dds_bench");
    const std::int64_t t0 = crane::dds::wall_ns();
    mes->submit(r);
    const auto final_status = mes->wait_final(r.job_id().to_string(), kJobTimeoutS);
    if (!final_status || final_status->state() != crane_dds::JOB_SUCCEEDED) {
      ++result.failed;
      result.failures.push_back(r.job_id().to_string() + ": " +
                                (final_status
                                     ? std::string(crane::dds::to_string(final_status->state())) + " " +
                                           final_status->reason_code().to_string() + " (" +
                                           final_status->reason_text().to_string() + ")"
                                     : "no final status within " + number(kJobTimeoutS, 0, kFixed) + " s"));
      continue;
    }
    std::lock_guard lock(mutex);
    if (auto it = executing_at.find(r.job_id().to_string()); it != executing_at.end())
      submit_ms.push_back((it->second - t0) * 1e-6);
  }
  mes->on_telemetry({});
  mes->on_status({});
  {
    std::lock_guard lock(mutex);
    result.submit_ms = stats(submit_ms);
    result.telemetry_ms = stats(telemetry_ms);
  }
  if (result.failed > 0) result.code = ExitCode::kJobFailed;
  mes.reset();
  stop_services();
  return result;
}

double loss_percent(const RunResult& r) {
  const double total = static_cast<double>(r.received + r.lost);
  return total > 0 ? 100.0 * static_cast<double>(r.lost) / total : 0.0;
}

void print_stats(const std::string& name, const Stats& s, const std::string& unit) {
  std::cout << "  " << name << ": n " << s.n << ", p50 " << number(s.p50, 3, kFixed) << " " << unit
            << ", p99 " << number(s.p99, 3, kFixed) << " " << unit << ", max " << number(s.max, 3, kFixed)
            << " " << unit << "\n";
}

void print_run(const RunResult& r, const crane::config::PlantConfig& config) {
  std::cout << "crane_dds_bench [" << r.mode << "]: ";
  if (r.received == 0 && !r.error.empty()) {
    std::cout << "not measured: " << r.error << "\n";
    return;
  }
  std::cout << r.jobs << " jobs (" << r.failed << " not succeeded), telemetry at "
            << config.simulator.telemetry_rate_hz << " Hz, control at " << config.controller.rate_hz
            << " Hz, loopback (UDPv4 127.0.0.1)" << (r.mode == "secured" ? ", DDS Security on" : "") << "\n";
  print_stats("job submit -> executing", r.submit_ms, "ms");
  print_stats("telemetry publish -> receive", r.telemetry_ms, "ms");
  std::cout << "  telemetry samples received " << r.received << ", lost (sequence gaps) " << r.lost << " ("
            << number(loss_percent(r), 3, kFixed) << " %)\n";
  for (const auto& f : r.failures) std::cout << "  not succeeded: " << f << "\n";
  if (!r.error.empty()) std::cout << "  note: " << r.error << "\n";
}

void print_comparison(const RunResult& open, const RunResult& secured) {
  if (open.received == 0 || secured.received == 0) {
    std::cout << "comparison: not available (a run did not measure)\n";
    return;
  }
  struct Row {
    std::string name;
    double open, secured;
    std::string unit;
  };
  const std::vector<Row> rows{
      {"submit -> executing p50", open.submit_ms.p50, secured.submit_ms.p50, "ms"},
      {"submit -> executing p99", open.submit_ms.p99, secured.submit_ms.p99, "ms"},
      {"submit -> executing max", open.submit_ms.max, secured.submit_ms.max, "ms"},
      {"telemetry p50", open.telemetry_ms.p50, secured.telemetry_ms.p50, "ms"},
      {"telemetry p99", open.telemetry_ms.p99, secured.telemetry_ms.p99, "ms"},
      {"telemetry max", open.telemetry_ms.max, secured.telemetry_ms.max, "ms"},
      {"telemetry lost", static_cast<double>(open.lost), static_cast<double>(secured.lost), "samples"},
      {"telemetry loss", loss_percent(open), loss_percent(secured), "%"},
  };
  std::cout << "\nopen vs secured (difference = secured - open)\n"
            << std::left << std::setw(26) << "" << std::right << std::setw(12) << "open" << std::setw(12)
            << "secured" << std::setw(12) << "difference"
            << "  unit\n";
  for (const auto& row : rows) {
    const int precision = row.unit == "samples" ? 0 : 3;
    std::cout << std::left << std::setw(26) << row.name << std::right << std::setw(12)
              << number(row.open, precision, kFixed) << std::setw(12)
              << number(row.secured, precision, kFixed) << std::setw(12)
              << ((row.secured >= row.open ? "+" : "") + number(row.secured - row.open, precision, kFixed))
              << "  " << row.unit << "\n";
  }
}

}  // namespace
