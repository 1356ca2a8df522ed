// crane_soak_bench: a soak of the DDS system (a benchmark, not a test; issue 11, part 6).
// Pushes --jobs jobs through the four real services over loopback on a fast simulated plant
// (tests/integration/lab-crane-it.yaml with controller.settle_s 0, written to the log folder),
// a mix of executed and rejected jobs, and watches the dispatcher while it works:
//   * every --executed-every-th job is a zero-travel move at the crane's park position (planned,
//     handed over, tracked for 0 s, SUCCEEDED); the others ask for a target beyond the rail and
//     are REJECTED at once;
//   * at most --window jobs are in flight at once (the oldest one's final status is awaited,
//     with kJobTimeoutS, before the next is submitted), so the crane's queue never fills; after
//     the first job that never ends nothing more is submitted and the jobs in flight share one
//     last kJobTimeoutS;
//   * every --report-every jobs a table row: jobs done, elapsed s, throughput over the last rows'
//     jobs [jobs/s], the dispatcher's RSS [MB] (VmRSS), its job store's size [MB] (main file +
//     -wal), and its CPU time per job over the row [ms] (utime + stime from /proc/<pid>/stat).
// At the end: final states by count, total throughput, RSS after the first 1000 jobs, final RSS,
// growth and the verdict against kRssGrowthTargetMb, store size per 1000 jobs, CPU time per job.
// The bench's own client keeps the statuses of up to 20 000 final jobs (CraneClient::
// kHistoryJobs; it has no call to forget a job), so its own RSS is no measure of the system.
//   crane_soak_bench [--jobs N] [--executed-every K] [--window W] [--report-every R]
// Services run on $CRANE_DOMAIN_ID (default 48), logs and the store in
// <build>/tests/integration/logs/soak/.
// Exit codes (crane::ExitCode): 0 every job reached a final state (whatever the RSS
// verdict, which is printed), 1 a job never ended or a service did not exit cleanly, 3 plant
// file, 4 usage, 5 services not reachable.
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "crane/dds/convert.h"
#include "crane/util/text.h"
#include "system_fixture.h"

namespace {

namespace fs = std::filesystem;
using crane::ExitCode;
using crane::text::number;
constexpr auto kFixed = crane::text::Notation::kFixed;

struct Options {
  int jobs = 20000;
  int executed_every = 10;
  int window = 50;  ///< must stay below dispatcher.queue_limit (checked once the plant is loaded)
  int report_every = 1000;
};

/// One look at the dispatcher process and its store.
struct Sample {
  int jobs_done = 0;
  double elapsed_s = 0.0;
  double rss_mb = 0.0;
  double store_mb = 0.0;  ///< main file + -wal
  double store_main_mb = 0.0;
  double cpu_s = 0.0;  ///< dispatcher utime + stime since it started
};

constexpr double kReachTimeoutS = 30.0;      // services up and matched
constexpr double kTelemetryTimeoutS = 10.0;  // first telemetry sample after matching
constexpr double kJobTimeoutS = 30.0;        // one job to its final state, once it is the oldest
constexpr double kStopTimeoutS = 10.0;       // one service's exit after SIGTERM
constexpr int kBaselineJobs = 1000;          // RSS growth is measured from here
constexpr double kRssGrowthTargetMb = 5.0;   // issue 11: growth after the first 1000 jobs
constexpr double kMb = 1024.0 * 1024.0;

crane::Expected<Options> parse_options(int argc, char** argv);
std::optional<std::string> write_fast_plant(const std::string& logs);
Sample sample(pid_t dispatcher, const std::string& store, int jobs_done, double elapsed_s);
void print_header();
void print_row(const Sample& s, const Sample& previous);

}  // namespace

int main(int argc, char** argv) {
  using namespace crane;
  auto options = parse_options(argc, argv);
  if (!options) {
    std::cerr
        << "crane_soak_bench: " << options.error().message
        << "\nusage: crane_soak_bench [--jobs N] [--executed-every K] [--window W] [--report-every R]\n";
    return ExitCode::kUsageError;
  }
  if (std::getenv("CRANE_DOMAIN_ID") == nullptr) setenv("CRANE_DOMAIN_ID", "48", 1);
  setenv("SKIP_DEFAULT_XML_FILE", "1", 1);

  const std::string logs = CRANE_IT_BINARY_DIR "/logs/soak";
  fs::create_directories(logs);
  it::remove_job_stores(logs);
  const auto plant_file = write_fast_plant(logs);
  if (!plant_file) {
    std::cerr << "crane_soak_bench: cannot write the plant file into " << logs << "\n";
    return ExitCode::kConfigError;
  }
  auto config = config::load_plant_config(*plant_file);
  if (!config) {
    std::cerr << config.error().message << "\n";
    return ExitCode::kConfigError;
  }
  if (options->window >= config->dispatcher.queue_limit) {
    std::cerr << "crane_soak_bench: --window " << options->window
              << " must stay below dispatcher.queue_limit (" << config->dispatcher.queue_limit << ")\n";
    return ExitCode::kUsageError;
  }

  std::vector<std::unique_ptr<it::ServiceProcess>> services;
  for (const char* name : {"simulator", "controller", "planner", "dispatcher"}) {
    services.push_back(std::make_unique<it::ServiceProcess>(name, it::executable(name),
                                                            std::vector<std::string>{"--config", *plant_file},
                                                            logs + "/" + name + ".log"));
  }
  const it::ServiceProcess& dispatcher = *services.back();
  const char* store_env = std::getenv("CRANE_JOB_STORE");
  const std::string store = store_env != nullptr
                                ? std::string(store_env)
                                : it::ServiceProcess::job_store_path(dispatcher.log_file(), "dispatcher");
  int code = ExitCode::kOk;
  auto stop_services = [&] {
    for (auto s = services.rbegin(); s != services.rend(); ++s) {
      if ((*s)->stop(kStopTimeoutS) != 0) {
        std::cout << (*s)->name() << " did not exit cleanly (log " << (*s)->log_file() << ")\n";
        code = std::max<int>(code, ExitCode::kJobFailed);
      }
    }
  };

  auto made = client::CraneClient::create(*config);
  if (!made) {
    std::cerr << "crane_soak_bench: " << made.error().message << "\n";
    stop_services();
    return ExitCode::kNoSystem;
  }
  auto mes = std::move(made).value();
  const auto park = mes->wait_for_dispatcher(kReachTimeoutS) && mes->wait_for_telemetry(kTelemetryTimeoutS)
                        ? mes->latest_telemetry(config->crane.id)
                        : std::nullopt;
  if (!park) {
    std::cerr << "crane_soak_bench: services not reachable (logs in " << logs << ")\n";
    mes.reset();
    stop_services();
    return ExitCode::kNoSystem;
  }

  // Executed: zero travel, same cable (a 0 s move). Rejected: a target 1 m beyond the rail.
  auto job = [&](int i) {
    const bool executed = i % options->executed_every == 0;
    crane_dds::JobRequest r;
    r.job_id("soak-" + std::to_string(i));
    r.crane_id(config->crane.id);
    r.target_position_m(executed ? park->trolley_position_m() : config->crane.limits.rail_max_m + 1.0);
    r.cable_travel_m(park->cable_length_m());
    r.cable_drop_m(park->cable_length_m());
    r.max_speed_mps(config->crane.limits.trolley_speed_max_mps);
    r.alpha_s_per_rad(config->planner.alpha);
    r.submitter("crane_soak_bench");
    return r;
  };

  std::cout << "crane_soak_bench: " << options->jobs << " jobs, every " << options->executed_every
            << "th a zero-travel move, the others rejected (target beyond the rail); window "
            << options->window << ", domain " << std::getenv("CRANE_DOMAIN_ID") << ", plant " << *plant_file
            << " (settle_s 0), store " << store << "\n";
  const double t0 = it::now_s();
  const Sample start = sample(dispatcher.pid(), store, 0, 0.0);
  std::cout << "at start: dispatcher RSS " << number(start.rss_mb, 1, kFixed) << " MB, store "
            << number(start.store_mb, 3, kFixed) << " MB\n";
  print_header();

  std::map<std::string, int> by_state;  // "succeeded", "rejected beyond_rail", ...
  std::vector<std::string> unexpected;  // executed jobs that did not succeed, and vice versa
  std::vector<std::string> lost;        // no final status within kJobTimeoutS
  std::deque<int> in_flight;            // submitted, final status not yet awaited, oldest first
  std::optional<Sample> baseline;       // after the first kBaselineJobs
  Sample previous = start;
  int next = 0, done = 0;
  // After the first job that never ends the system is broken: nothing more is submitted, and the
  // jobs in flight share one deadline (not kJobTimeoutS each).
  std::optional<double> give_up_at;
  while (!in_flight.empty() || (!give_up_at && next < options->jobs)) {
    if (!give_up_at && next < options->jobs && static_cast<int>(in_flight.size()) < options->window) {
      mes->submit(job(next));
      in_flight.push_back(next++);
      continue;
    }
    const int i = in_flight.front();
    in_flight.pop_front();
    const std::string id = "soak-" + std::to_string(i);
    const double timeout_s = give_up_at ? std::max(0.0, *give_up_at - it::now_s()) : kJobTimeoutS;
    const auto s = mes->wait_final(id, timeout_s);
    ++done;
    if (!s || !crane::dds::is_final(s->state())) {
      lost.push_back(
          id + (s ? std::string(" last ") + crane::dds::to_string(s->state()) : std::string(" no status")));
      if (!give_up_at) {
        give_up_at = it::now_s() + kJobTimeoutS;
        std::cout << id << " did not end within " << number(kJobTimeoutS, 0, kFixed)
                  << " s: no more jobs submitted" << std::endl;
      }
    } else {
      const std::string state = crane::dds::to_string(s->state());
      ++by_state[state + " " + s->reason_code().to_string()];
      const bool executed = i % options->executed_every == 0;
      const auto expected = executed ? crane_dds::JOB_SUCCEEDED : crane_dds::JOB_REJECTED;
      if (s->state() != expected && unexpected.size() < 10) {
        unexpected.push_back(id + ": " + state + " " + s->reason_code().to_string() + " (" +
                             s->reason_text().to_string() + ")");
      }
    }
    const bool last = in_flight.empty() && (give_up_at || next == options->jobs);
    const bool row = done % options->report_every == 0 || last;
    if (!row && done != kBaselineJobs) continue;
    const Sample now = sample(dispatcher.pid(), store, done, it::now_s() - t0);
    if (done == std::min(kBaselineJobs, options->jobs)) baseline = now;
    if (row) {
      print_row(now, previous);
      previous = now;
    }
  }
  const double elapsed_s = it::now_s() - t0;
  const Sample end = sample(dispatcher.pid(), store, done, elapsed_s);
  if (!baseline) baseline = end;  // the run ended before kBaselineJobs
  const long own_rss_kb = [] {
    std::ifstream in("/proc/self/statm");
    long pages = 0, resident = 0;
    in >> pages >> resident;
    return resident * sysconf(_SC_PAGESIZE) / 1024;
  }();
  mes.reset();
  stop_services();

  std::cout << "\nfinal states:\n";
  for (const auto& [state, n] : by_state)
    std::cout << "  " << std::left << std::setw(36) << state << n << "\n";
  for (const auto& u : unexpected) std::cout << "  unexpected: " << u << "\n";
  for (const auto& l : lost) std::cout << "  never ended: " << l << "\n";
  const double growth_mb = end.rss_mb - baseline->rss_mb;
  const bool pass = growth_mb < kRssGrowthTargetMb;
  std::cout << "jobs                          " << done << " submitted and awaited, " << lost.size()
            << " never ended\n"
            << "elapsed                       " << number(elapsed_s, 1, kFixed) << " s\n"
            << "throughput                    " << number(done / elapsed_s, 1, kFixed) << " jobs/s\n"
            << "dispatcher RSS at start       " << number(start.rss_mb, 2, kFixed) << " MB\n"
            << "dispatcher RSS after " << std::left << std::setw(9) << baseline->jobs_done << std::right
            << number(baseline->rss_mb, 2, kFixed) << " MB\n"
            << "dispatcher RSS final          " << number(end.rss_mb, 2, kFixed) << " MB\n"
            << "growth after the first " << std::left << std::setw(7) << baseline->jobs_done << std::right
            << (growth_mb >= 0 ? "+" : "") << number(growth_mb, 2, kFixed) << " MB (target < "
            << number(kRssGrowthTargetMb, 0, kFixed) << " MB)\n"
            << "job store                     " << number(end.store_mb, 3, kFixed) << " MB (main file "
            << number(end.store_main_mb, 3, kFixed) << " MB + -wal "
            << number(end.store_mb - end.store_main_mb, 3, kFixed) << " MB), "
            << number(done > 0 ? end.store_mb / done * 1000.0 : 0.0, 3, kFixed) << " MB per 1000 jobs\n"
            << "store growth per 1000 jobs    "
            << number(done > baseline->jobs_done ? (end.store_main_mb - baseline->store_main_mb) /
                                                       (done - baseline->jobs_done) * 1000.0
                                                 : 0.0,
                      3, kFixed)
            << " MB (main file, after the first " << baseline->jobs_done << " jobs)\n"
            << "dispatcher CPU                " << number(end.cpu_s - start.cpu_s, 2, kFixed) << " s, "
            << number(done > 0 ? (end.cpu_s - start.cpu_s) / done * 1e3 : 0.0, 3, kFixed) << " ms per job\n"
            << "bench client RSS              " << number(own_rss_kb / 1024.0, 1, kFixed)
            << " MB (keeps every job's statuses, up to 20000 jobs: not measured)\n"
            << "verdict                       ";
  if (!lost.empty()) {
    std::cout << "none: " << lost.size() << " jobs never ended (logs in " << logs << ")\n";
  } else {
    std::cout << (pass ? "PASS" : "FAIL") << ": RSS growth " << number(growth_mb, 2, kFixed) << " MB "
              << (pass ? "<" : ">=") << " " << number(kRssGrowthTargetMb, 0, kFixed) << " MB\n";
  }
  if (!lost.empty()) code = std::max<int>(code, ExitCode::kJobFailed);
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
    const long n = std::strtol(v.c_str(), &end, 10);
    const bool count = end != v.c_str() && *end == '\0' && n >= 1 && n <= 10000000;
    int* target = a == "--jobs"             ? &o.jobs
                  : a == "--executed-every" ? &o.executed_every
                  : a == "--window"         ? &o.window
                  : a == "--report-every"   ? &o.report_every
                                            : nullptr;
    if (target == nullptr) return crane::Error{"usage", "unknown option '" + a + "'"};
    if (!count) return crane::Error{"usage", a + ": '" + v + "' is not a count in 1..10000000"};
    *target = static_cast<int>(n);
  }
  return o;
}

/// tests/integration/lab-crane-it.yaml with settle_s 0 (a zero-travel move ends at once) and the
/// profile path made absolute, as <logs>/soak-plant.yaml; its path, or nullopt.
std::optional<std::string> write_fast_plant(const std::string& logs) {
  std::string text = crane::it::read_file(crane::it::config_path());
  const std::vector<std::pair<std::string, std::string>> edits{
      {"settle_s: 2.0", "settle_s: 0.0"},
      {"profile_file: ../../configs/", "profile_file: " CRANE_IT_SOURCE_DIR "/../../configs/"}};
  for (const auto& [from, to] : edits) {
    const auto at = text.find(from);
    if (at == std::string::npos) return std::nullopt;
    text.replace(at, from.size(), to);
  }
  const std::string path = logs + "/soak-plant.yaml";
  std::ofstream out(path);
  out << text;
  if (!out) return std::nullopt;
  return path;
}

/// VmRSS [MB] of a process, 0 when unknown.
double rss_mb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return 0.0;
}

/// Size [MB] of a file, 0 when missing.
double file_mb(const std::string& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  return ec ? 0.0 : static_cast<double>(size) / kMb;
}

Sample sample(pid_t dispatcher, const std::string& store, int jobs_done, double elapsed_s) {
  const double main_mb = file_mb(store);
  return Sample{jobs_done,
                elapsed_s,
                rss_mb(dispatcher),
                main_mb + file_mb(store + "-wal"),
                main_mb,
                crane::it::process_cpu_s(dispatcher)};
}

void print_header() {
  std::cout << std::right << std::setw(10) << "jobs" << std::setw(11) << "elapsed_s" << std::setw(12)
            << "jobs_per_s" << std::setw(10) << "rss_mb" << std::setw(11) << "store_mb" << std::setw(16)
            << "cpu_ms_per_job" << std::endl;
}

void print_row(const Sample& s, const Sample& previous) {
  const int jobs = s.jobs_done - previous.jobs_done;
  const double dt = s.elapsed_s - previous.elapsed_s;
  std::cout << std::right << std::setw(10) << s.jobs_done << std::setw(11) << number(s.elapsed_s, 1, kFixed)
            << std::setw(12) << number(dt > 0 ? jobs / dt : 0.0, 1, kFixed) << std::setw(10)
            << number(s.rss_mb, 2, kFixed) << std::setw(11) << number(s.store_mb, 3, kFixed) << std::setw(16)
            << number(jobs > 0 ? (s.cpu_s - previous.cpu_s) / jobs * 1e3 : 0.0, 3, kFixed) << std::endl;
}

}  // namespace
