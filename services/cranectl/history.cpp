#include "history.h"

#include <ctime>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <regex>

#include "crane/config/plant_config.h"
#include "crane/store/job_store.h"
#include "crane/util/text.h"
#include "offline.h"

namespace cranectl {
namespace {

using crane::text::number;
constexpr auto kFixed = crane::text::Notation::kFixed;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// "2026-12-17T04:30:00.123Z" (UTC), or "-" for 0.
std::string iso(std::int64_t ns) {
  if (ns == 0) return "-";
  const std::time_t s = static_cast<std::time_t>(ns / 1'000'000'000);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char text[96];
  std::snprintf(text, sizeof text, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>((ns / 1'000'000) % 1000));
  return text;
}

nlohmann::json to_json(const crane::store::JobRow& r) {
  nlohmann::json j = {{"job_id", r.job_id},
                      {"crane_id", r.crane_id},
                      {"submitter", r.submitter},
                      {"state", r.state},
                      {"reason_code", r.reason_code},
                      {"reason_text", r.reason_text},
                      {"target_position_m", r.target_position_m},
                      {"submitted", iso(r.submitted_ns)},
                      {"submitted_ns", r.submitted_ns},
                      {"started_ns", r.started_ns},
                      {"finished_ns", r.finished_ns}};
  if (r.plan_duration_s > 0.0) j["plan_duration_s"] = r.plan_duration_s;
  if (r.outcome) {
    j["outcome"] = {{"final_position_m", r.final_position_m},
                    {"final_position_error_m", r.final_position_error_m},
                    {"max_swing_rad", r.max_swing_rad},
                    {"residual_swing_rad", r.residual_swing_rad},
                    {"telemetry_samples", r.telemetry_samples}};
  }
  return j;
}

void print_table(const std::vector<crane::store::JobRow>& rows) {
  std::printf("%-24s  %-24s  %-12s  %-10s  %8s  %9s  %10s  %s\n", "SUBMITTED (UTC)", "JOB", "CRANE", "STATE",
              "TARGET_M", "ERROR_MM", "RESID_DEG", "REASON");
  for (const auto& r : rows) {
    const std::string reason = r.reason_code.empty() ? "" : r.reason_code + ": " + r.reason_text;
    std::printf(
        "%-24s  %-24s  %-12s  %-10s  %8s  %9s  %10s  %s\n", iso(r.submitted_ns).c_str(), r.job_id.c_str(),
        r.crane_id.c_str(), r.state.c_str(), number(r.target_position_m, 3, kFixed).c_str(),
        r.outcome ? number(r.final_position_error_m * 1e3, 2, kFixed).c_str() : "-",
        r.outcome ? number(r.residual_swing_rad * 180.0 / 3.14159265358979323846, 4, kFixed).c_str() : "-",
        reason.c_str());
  }
  std::printf("(%zu job%s, newest first)\n", rows.size(), rows.size() == 1 ? "" : "s");
}

}  // namespace

std::optional<std::int64_t> parse_time(const std::string& text, std::int64_t now) {
  std::smatch m;
  static const std::regex ago(R"(^(\d+(?:\.\d+)?)(s|m|h|d)$)");
  if (std::regex_match(text, m, ago)) {
    const double n = std::stod(m[1]);
    const double unit = m[2] == "s" ? 1.0 : m[2] == "m" ? 60.0 : m[2] == "h" ? 3600.0 : 86400.0;
    return now - static_cast<std::int64_t>(n * unit * 1e9);
  }
  static const std::regex date(R"(^(\d{4})-(\d{2})-(\d{2})(?:[T ](\d{2}):(\d{2})(?::(\d{2}))?)?Z?$)");
  if (!std::regex_match(text, m, date)) return std::nullopt;
  std::tm tm{};
  tm.tm_year = std::stoi(m[1]) - 1900;
  tm.tm_mon = std::stoi(m[2]) - 1;
  tm.tm_mday = std::stoi(m[3]);
  tm.tm_hour = m[4].matched ? std::stoi(m[4]) : 0;
  tm.tm_min = m[5].matched ? std::stoi(m[5]) : 0;
  tm.tm_sec = m[6].matched ? std::stoi(m[6]) : 0;
  if (tm.tm_mon > 11 || tm.tm_mday < 1 || tm.tm_mday > 31 || tm.tm_hour > 23 || tm.tm_min > 59 || tm.tm_sec > 60) {
    return std::nullopt;
  }
  return static_cast<std::int64_t>(timegm(&tm)) * 1'000'000'000;
}

void add_history_command(CLI::App& app, HistoryOptions& o, CLI::App** command) {
  auto* h = app.add_subcommand("history", "List jobs from the dispatcher's job store (read-only; safe while it runs)");
  auto* config = h->add_option("--config", o.config_file, "Plant YAML file (its dispatcher.job_store)")
                     ->check(CLI::ExistingFile);
  h->add_option("--store", o.store_file, "The job store file itself")->excludes(config);
  h->add_option("--state", o.state, "Only jobs in this state")
      ->check(CLI::IsMember({"queued", "executing", "succeeded", "failed", "rejected", "cancelled"}, CLI::ignore_case));
  h->add_option("--crane", o.crane_id, "Only this crane's jobs");
  h->add_option("--since", o.since, "Submitted at or after TIME (UTC 2026-12-17[T04:30[:00]][Z], or 90s, 15m, 6h, 7d ago)");
  h->add_option("--until", o.until, "Submitted before TIME");
  h->add_option("--limit", o.limit, "At most this many jobs, newest first")->check(CLI::Range(1, 10'000'000));
  h->add_option("--format", o.format, "table (default) or json (one object per job and line)")
      ->check(CLI::IsMember({"table", "json"}));
  *command = h;
}

int run_history(const HistoryOptions& o) {
  std::string store = o.store_file;
  if (store.empty()) {
    if (o.config_file.empty()) {
      std::cerr << "history: give --config PLANT (its dispatcher.job_store) or --store FILE\n";
      return kUsageError;
    }
    auto config = crane::config::load_plant_config(o.config_file);
    if (!config) {
      std::cerr << "history: " << config.error().message << "\n";
      return kUsageError;
    }
    store = crane::store::resolve_job_store(config->dispatcher.job_store);
    if (store.empty()) {
      std::cerr << "history: " << o.config_file << " keeps no job store (dispatcher.job_store: none)\n";
      return kUsageError;
    }
  }
  crane::store::HistoryQuery q;
  q.state = o.state;
  q.crane_id = o.crane_id;
  q.limit = o.limit;
  const std::int64_t now = now_ns();
  for (auto [text, out, name] : {std::tuple{&o.since, &q.since_ns, "--since"}, std::tuple{&o.until, &q.until_ns, "--until"}}) {
    if (text->empty()) continue;
    const auto t = parse_time(*text, now);
    if (!t) {
      std::cerr << "history: " << name << " '" << *text
                << "' is not a time (UTC 2026-12-17, 2026-12-17T04:30, 2026-12-17T04:30:00Z, or 90s, 15m, 6h, 7d ago)\n";
      return kUsageError;
    }
    *out = *t;
  }
  const auto rows = crane::store::JobStore::history(store, q);
  if (!rows) {
    std::cerr << "history: " << rows.error().message << "\n";
    return 1;
  }
  if (o.format == "json") {
    for (const auto& r : rows.value()) std::cout << to_json(r).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else {
    print_table(rows.value());
  }
  return 0;
}

}  // namespace cranectl
