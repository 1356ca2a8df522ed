// crane_scale_bench: a whole plant on one box (a benchmark, not a test; issue 12, part 5).
// N lab cranes (each a 1 m rail, park at 0) hosted by one crane-simulator and one
// crane-controller process (`--cranes all`), with one dispatcher and one planner; one job per
// crane (0 -> 0.6 m, cable 0.4 m) submitted at once from one client. Reports:
//   * jobs succeeded, and how the others ended;
//   * residual swing over the cranes (p50, max), from each job's measured outcome;
//   * control-tick lateness (p99, max) over every crane's ticks from the first submission to the
//     last final status, from the controller's crane_control_tick_lateness_seconds histogram
//     (read from its --metrics endpoint before and after; a figure is the upper bound of its
//     histogram bucket);
//   * the share of ticks later than one control period during the moves (from the same
//     histogram; p99 lateness is below one period when it is below 1 %);
//   * the largest telemetry gap during a move (the dispatcher's monitor stream, per job outcome)
//     and the most late ticks any controller reported;
//   * CPU per crane of each process (utime + stime over the run / wall time / N).
// With --bridge every crane runs on a bridge (runway 0-1.5 m, 0.2 m/s, 20 kg, as
// configs/lab-crane-3d.yaml) and its job is the diagonal (0, 0) -> (0.6, 0.8) m, on the 3-D
// crane model; the residual swing is then the total swing.
// `--sweep N1,N2,...` runs each N in turn and reports the largest that holds: every job
// succeeds, residual swing below kSwingTargetDeg, tick lateness p99 below one control period
// (under 1 % of the ticks more than a period late).
//   crane_scale_bench [--cranes N | --sweep N,N,...] [--control-hz HZ] [--telemetry-hz HZ]
//                     [--monitor-hz HZ] [--bridge] [--check]
// With --check (the CTest run) the exit code is 1 unless every job succeeds with residual swing
// below kCheckSwingDeg (lenient, and without the lateness bound: CI runs other tests alongside). Services run on $CRANE_DOMAIN_ID (default
// 47), logs in <build>/tests/bench/logs/scale-<N>/.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <regex>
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
  std::vector<int> cranes{20};
  double control_hz = 1000.0;
  double telemetry_hz = 500.0;
  double monitor_hz = 50.0;
  bool check = false;
  bool bridge = false;  ///< cranes with a bridge, diagonal jobs
};

struct Result {
  int cranes = 0;
  int succeeded = 0;
  std::map<std::string, int> others;  // "failed simulator_lost" -> count
  std::vector<double> residual_deg;   // succeeded jobs
  double lateness_p99_s = 0.0, lateness_max_s = 0.0;
  double gap_max_s = 0.0;
  unsigned late_ticks_max = 0;
  double late_fraction = 0.0;  // ticks more than one period late during the moves, over all ticks
  std::map<std::string, double> cpu_per_crane;  // process -> CPU share per crane [%]
  double move_s = 0.0;                          // first submit to last final status
  bool reached = false;                         // services up, every crane seen
};

constexpr double kReachTimeoutS = 60.0;
constexpr double kJobTimeoutS = 90.0;
constexpr double kSwingTargetDeg = 0.05;  // issue 12's target (nominal model)
constexpr double kCheckSwingDeg = 0.5;    // --check on a loaded CI machine
constexpr double kPi = 3.14159265358979323846;

std::optional<Options> parse_options(int argc, char** argv, std::string& error);
std::optional<std::string> write_plant(const std::string& dir, int n, const Options& o);
std::string http_get(std::uint16_t port, const std::string& path);
double quantile(std::vector<double> v, double q);

std::string crane_id(int i) {
  std::ostringstream s;
  s << "bay-" << std::setw(2) << std::setfill('0') << i + 1;
  return s.str();
}

/// The port a service's --metrics 127.0.0.1:0 chose, read from its log (0 when not yet there).
std::uint16_t metrics_port(const std::string& log_file) {
  static const std::regex re("metrics at http://127\\.0\\.0\\.1:([0-9]+)/metrics");
  std::smatch m;
  const std::string text = crane::it::read_file(log_file);
  return std::regex_search(text, m, re) ? static_cast<std::uint16_t>(std::stoi(m[1])) : 0;
}

/// The tick-lateness histogram summed over every crane: bucket bound -> ticks at most that late.
std::map<double, double> lateness_buckets(const std::string& metrics) {
  static const std::regex re(
      "crane_control_tick_lateness_seconds_bucket\\{crane=\"[^\"]*\",le=\"([^\"]+)\"\\} ([0-9.e+]+)");
  std::map<double, double> cumulative;
  for (auto it = std::sregex_iterator(metrics.begin(), metrics.end(), re); it != std::sregex_iterator(); ++it) {
    const std::string le = (*it)[1];
    const double bound = le == "+Inf" ? INFINITY : std::stod(le);
    cumulative[bound] += std::stod((*it)[2]);
  }
  return cumulative;
}

/// p99 and max of the tick lateness between two readings of the histogram (the moves only), and
/// the share of ticks later than `period_s` (counted from the largest bucket bound not above it:
/// exact when the period is a bound, as 1, 2, 4 and 10 ms are).
void tick_lateness(const std::map<double, double>& before, std::map<double, double> cumulative, double period_s,
                   Result& r) {
  for (auto& [bound, count] : cumulative) {
    if (const auto b = before.find(bound); b != before.end()) count -= b->second;
  }
  if (cumulative.empty()) return;
  const double total = cumulative.rbegin()->second;
  double on_time = 0.0;
  for (const auto& [bound, count] : cumulative) {
    if (bound <= period_s * (1.0 + 1e-9)) on_time = count;
  }
  r.late_fraction = total > 0.0 ? 1.0 - on_time / total : 0.0;
  double previous = 0.0;
  bool p99 = false;
  for (const auto& [bound, count] : cumulative) {
    if (!p99 && count >= 0.99 * total) {
      r.lateness_p99_s = bound;
      p99 = true;
    }
    if (count > previous) r.lateness_max_s = std::isinf(bound) ? INFINITY : bound;
    previous = count;
  }
}

Result run(int n, const Options& o) {
  using namespace crane;
  Result r;
  r.cranes = n;
  const std::string logs = CRANE_BENCH_BINARY_DIR "/logs/scale-" + std::to_string(n);
  fs::create_directories(logs);
  it::remove_job_stores(logs);
  const auto plant = write_plant(logs, n, o);
  if (!plant) {
    std::cerr << "crane_scale_bench: cannot write the plant file into " << logs << "\n";
    return r;
  }
  auto config = config::load_plant_config(*plant);
  if (!config) {
    std::cerr << config.error().message << "\n";
    return r;
  }
  std::vector<std::unique_ptr<it::ServiceProcess>> services;
  const std::vector<std::pair<std::string, std::vector<std::string>>> layout{
      {"simulator", {"--cranes", "all"}},
      {"controller", {"--cranes", "all", "--metrics", "127.0.0.1:0"}},
      {"planner", {}},
      {"dispatcher", {}}};
  for (const auto& [name, extra] : layout) {
    std::vector<std::string> args{"--config", *plant};
    args.insert(args.end(), extra.begin(), extra.end());
    services.push_back(
        std::make_unique<it::ServiceProcess>(name, it::executable(name), args, logs + "/" + name + ".log"));
  }
  auto stop_all = [&] {
    for (auto s = services.rbegin(); s != services.rend(); ++s) {
      if ((*s)->stop(10.0) != 0) std::cout << "  " << (*s)->name() << " did not exit cleanly (" << (*s)->log_file() << ")\n";
    }
  };
  auto made = client::CraneClient::create(*config);
  if (!made) {
    std::cerr << "crane_scale_bench: " << made.error().message << "\n";
    stop_all();
    return r;
  }
  auto mes = std::move(made).value();
  // Up: the dispatcher matched, every crane's telemetry and controller heard.
  r.reached = mes->wait_for_dispatcher(kReachTimeoutS) && it::eventually(
                                                              [&] {
                                                                for (int i = 0; i < n; ++i) {
                                                                  if (!mes->latest_telemetry(crane_id(i)) ||
                                                                      !mes->controller_status(crane_id(i)))
                                                                    return false;
                                                                }
                                                                return true;
                                                              },
                                                              kReachTimeoutS);
  if (!r.reached) {
    std::cerr << "crane_scale_bench: services not reachable with " << n << " cranes (logs in " << logs << ")\n";
    mes.reset();
    stop_all();
    return r;
  }
  std::map<std::string, double> cpu0;
  for (const auto& s : services) cpu0[s->name()] = crane::it::process_cpu_s(s->pid());

  const std::uint16_t port = metrics_port(services[1]->log_file());
  const auto lateness_before = port != 0 ? lateness_buckets(http_get(port, "/metrics")) : std::map<double, double>{};
  const double t0 = it::now_s();
  for (int i = 0; i < n; ++i) {
    crane_dds::JobRequest j;
    j.job_id("scale-" + crane_id(i));
    j.crane_id(crane_id(i));
    j.target_position_m(0.6);
    if (o.bridge) j.target_bridge_position_m(0.8);
    j.cable_travel_m(0.4);
    j.cable_drop_m(0.4);
    j.max_speed_mps(0.3);
    j.alpha_s_per_rad(5.0);
    j.submitter("crane_scale_bench");
    mes->submit(j);
  }
  for (int i = 0; i < n; ++i) {
    const std::string id = "scale-" + crane_id(i);
    const double left = std::max(0.0, t0 + kJobTimeoutS - it::now_s());
    const auto s = mes->wait_final(id, left);
    if (!s || !crane::dds::is_final(s->state())) {
      ++r.others["never ended"];
      continue;
    }
    r.gap_max_s = std::max(r.gap_max_s, s->outcome().telemetry_gap_max_s());
    if (s->state() == crane_dds::JOB_SUCCEEDED) {
      ++r.succeeded;
      r.residual_deg.push_back(s->outcome().residual_swing_rad() * 180.0 / kPi);
    } else {
      ++r.others[std::string(crane::dds::to_string(s->state())) + " " + s->reason_code().to_string()];
    }
  }
  r.move_s = it::now_s() - t0;
  for (const auto& s : services) {
    r.cpu_per_crane[s->name()] = (crane::it::process_cpu_s(s->pid()) - cpu0[s->name()]) / r.move_s / n * 100.0;
  }
  for (int i = 0; i < n; ++i) {
    if (const auto c = mes->controller_status(crane_id(i))) r.late_ticks_max = std::max(r.late_ticks_max, c->late_ticks());
  }
  if (port != 0) tick_lateness(lateness_before, lateness_buckets(http_get(port, "/metrics")), 1.0 / o.control_hz, r);
  mes.reset();
  stop_all();
  return r;
}

/// The run holds: every job succeeded with residual swing below `swing_deg` and, unless
/// `lateness` is off, the control ticks were late by less than one period at p99.
bool holds(const Result& r, double swing_deg, double period_s, bool lateness = true) {
  const double worst = r.residual_deg.empty() ? INFINITY : *std::max_element(r.residual_deg.begin(), r.residual_deg.end());
  (void)period_s;
  return r.reached && r.succeeded == r.cranes && worst < swing_deg && (!lateness || r.late_fraction < 0.01);
}

void report(const Result& r, const Options& o) {
  const double period_s = 1.0 / o.control_hz;
  std::cout << "\n" << r.cranes << (o.bridge ? " cranes with a bridge (diagonal jobs)" : " cranes") << ", control "
            << o.control_hz << " Hz, telemetry " << o.telemetry_hz << " Hz (monitor " << o.monitor_hz << " Hz)\n";
  if (!r.reached) {
    std::cout << "  services not reachable\n";
    return;
  }
  std::cout << "  jobs succeeded           " << r.succeeded << " of " << r.cranes << " (all final after "
            << number(r.move_s, 1, kFixed) << " s)\n";
  for (const auto& [what, count] : r.others) std::cout << "    " << what << ": " << count << "\n";
  if (!r.residual_deg.empty()) {
    std::cout << "  residual swing           p50 " << number(quantile(r.residual_deg, 0.5), 4, kFixed)
              << "°, max "
              << number(*std::max_element(r.residual_deg.begin(), r.residual_deg.end()), 4, kFixed)
              << "° (target < " << kSwingTargetDeg << "°)\n";
  }
  std::cout << "  control-tick lateness    p99 ≤ " << number(r.lateness_p99_s * 1e3, 3, kFixed)
            << " ms, max ≤ " << number(r.lateness_max_s * 1e3, 3, kFixed) << " ms (period "
            << number(period_s * 1e3, 3, kFixed) << " ms; histogram bucket bounds, during the moves)\n"
            << "  ticks over a period late " << number(r.late_fraction * 100.0, 2, kFixed)
            << "% during the moves (p99 < one period when below 1%); more than two periods late, per crane"
               " since start: at most "
            << r.late_ticks_max << "\n"
            << "  largest telemetry gap    " << number(r.gap_max_s * 1e3, 1, kFixed)
            << " ms (the dispatcher's monitor stream during the moves)\n"
            << "  CPU per crane            ";
  for (const auto& [name, pct] : r.cpu_per_crane) std::cout << name << " " << number(pct, 2, kFixed) << "%  ";
  std::cout << "\n  verdict                  "
            << (holds(r, kSwingTargetDeg, period_s) ? "holds" : "does not hold") << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::string error;
  const auto options = parse_options(argc, argv, error);
  if (!options) {
    std::cerr << "crane_scale_bench: " << error
              << "\nusage: crane_scale_bench [--cranes N | --sweep N,N,...] [--control-hz HZ] [--telemetry-hz HZ] "
                 "[--monitor-hz HZ] [--bridge] [--check]\n";
    return ExitCode::kUsageError;
  }
  if (std::getenv("CRANE_DOMAIN_ID") == nullptr) setenv("CRANE_DOMAIN_ID", "47", 1);
  setenv("SKIP_DEFAULT_XML_FILE", "1", 1);
  std::optional<int> largest;
  bool all_hold = true;
  for (const int n : options->cranes) {
    const Result r = run(n, *options);
    report(r, *options);
    // --check (CTest, on a machine busy with other tests) asks for the moves, not the timing.
    const bool ok = options->check ? holds(r, kCheckSwingDeg, 1.0 / options->control_hz, false)
                                   : holds(r, kSwingTargetDeg, 1.0 / options->control_hz);
    all_hold = all_hold && ok;
    if (ok) largest = std::max(largest.value_or(0), n);
  }
  if (options->cranes.size() > 1) {
    std::cout << "\nlargest N that holds at control " << options->control_hz << " Hz, telemetry "
              << options->telemetry_hz << " Hz: " << (largest ? std::to_string(*largest) : std::string("none"))
              << "\n";
  }
  return options->check && !all_hold ? ExitCode::kJobFailed : ExitCode::kOk;
}

namespace {

std::optional<Options> parse_options(int argc, char** argv, std::string& error) {
  Options o;
  auto rate = [&](const std::string& flag, const std::string& v, double& out) {
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (end == v.c_str() || *end != '\0' || !(x >= 10.0 && x <= 10000.0)) {
      error = flag + ": '" + v + "' is not a rate in 10..10000 Hz";
      return false;
    }
    out = x;
    return true;
  };
  auto counts = [&](const std::string& flag, const std::string& v) {
    o.cranes.clear();
    std::stringstream in(v);
    std::string item;
    while (std::getline(in, item, ',')) {
      char* end = nullptr;
      const long x = std::strtol(item.c_str(), &end, 10);
      if (end == item.c_str() || *end != '\0' || x < 1 || x > 99) {
        error = flag + ": '" + item + "' is not a crane count in 1..99";
        return false;
      }
      o.cranes.push_back(static_cast<int>(x));
    }
    if (o.cranes.empty()) error = flag + " needs a count";
    return !o.cranes.empty();
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--check") {
      o.check = true;
      continue;
    }
    if (a == "--bridge") {
      o.bridge = true;
      continue;
    }
    if (i + 1 >= argc) {
      error = a + " needs a value";
      return std::nullopt;
    }
    const std::string v = argv[++i];
    bool ok = false;
    if (a == "--cranes" || a == "--sweep") {
      ok = counts(a, v);
    } else if (a == "--control-hz") {
      ok = rate(a, v, o.control_hz);
    } else if (a == "--telemetry-hz") {
      ok = rate(a, v, o.telemetry_hz);
    } else if (a == "--monitor-hz") {
      ok = rate(a, v, o.monitor_hz);
    } else {
      error = "unknown option '" + a + "'";
    }
    if (!ok) return std::nullopt;
  }
  if (o.monitor_hz > o.telemetry_hz) {
    error = "--monitor-hz must not exceed --telemetry-hz";
    return std::nullopt;
  }
  return o;
}

/// tests/integration/lab-crane-it.yaml with N cranes (bay-01 ...) instead of its one, the rates
/// asked for, settle_s 1 and the profile path made absolute, as <dir>/scale-plant.yaml.
std::optional<std::string> write_plant(const std::string& dir, int n, const Options& o) {
  std::string text = crane::it::read_file(crane::it::config_path());
  const auto begin = text.find("crane:\n");
  const auto end = text.find("\nsimulator:");
  if (begin == std::string::npos || end == std::string::npos) return std::nullopt;
  std::ostringstream cranes;
  cranes << "cranes:\n";
  for (int i = 0; i < n; ++i) {
    cranes << "  - id: " << crane_id(i)
           << "\n    rail_min_m: 0.0\n    rail_max_m: 1.0\n    cable_min_m: 0.2\n    cable_max_m: 0.8\n"
              "    trolley_speed_max_mps: 0.3\n    hoist_speed_max_mps: 0.3\n    swing_limit_rad: 0.2\n"
              "    park_position_m: 0.0\n    park_cable_m: 0.4\n    payload_max_kg: 2.0\n";
    if (o.bridge) cranes << "    bridge: {runway_min_m: 0.0, runway_max_m: 1.5, speed_max_mps: 0.2, mass_kg: 20.0}\n";
  }
  text.replace(begin, end - begin, cranes.str());
  const std::vector<std::pair<std::string, std::string>> edits{
      {"  telemetry_rate_hz: 500\n", "  telemetry_rate_hz: " + number(o.telemetry_hz, 1, kFixed) +
                                         "\n  monitor_rate_hz: " + number(o.monitor_hz, 1, kFixed) + "\n"},
      {"\n  rate_hz: 1000\n", "\n  rate_hz: " + number(o.control_hz, 1, kFixed) + "\n"},
      {"settle_s: 2.0", "settle_s: 1.0"},
      {"profile_file: ../../configs/", "profile_file: " CRANE_BENCH_SOURCE_DIR "/../../configs/"}};
  for (const auto& [from, to] : edits) {
    const auto at = text.find(from);
    if (at == std::string::npos) return std::nullopt;
    text.replace(at, from.size(), to);
  }
  const std::string path = dir + "/scale-plant.yaml";
  std::ofstream out(path);
  out << text;
  if (!out) return std::nullopt;
  return path;
}

/// The body of GET http://127.0.0.1:port/path ("" on any failure; 5 s receive timeout).
std::string http_get(std::uint16_t port, const std::string& path) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return "";
  timeval timeout{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string response;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) {
    const std::string request = "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
    if (::send(fd, request.data(), request.size(), 0) == static_cast<ssize_t>(request.size())) {
      char buffer[65536];
      ssize_t got = 0;
      while ((got = ::recv(fd, buffer, sizeof buffer, 0)) > 0) response.append(buffer, static_cast<std::size_t>(got));
    }
  }
  ::close(fd);
  const auto body = response.find("\r\n\r\n");
  return body == std::string::npos ? "" : response.substr(body + 4);
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::min<double>(v.size() - 1, std::floor(q * (v.size() - 1) + 0.5)))];
}

}  // namespace
