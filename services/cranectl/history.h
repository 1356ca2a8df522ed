#pragma once
// cranectl history: the dispatcher's job store (SQLite), read-only, as a table or JSON lines.
//
//   cranectl history [--config PLANT | --store FILE] [--state S] [--crane ID] [--since TIME]
//                    [--until TIME] [--limit N] [--format table|json]
//
// TIME is UTC: 2026-12-17, 2026-12-17T04:30, 2026-12-17T04:30:00Z, or a time ago: 90s, 15m, 6h,
// 7d. Newest jobs first. Safe while the dispatcher runs (WAL readers never block it).

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>

namespace cranectl {

struct HistoryOptions {
  std::string config_file;  ///< the plant file (its dispatcher.job_store), or
  std::string store_file;   ///< the store itself
  std::string state, crane_id, since, until;
  int limit = 100;
  std::string format = "table";
};

void add_history_command(CLI::App& app, HistoryOptions& options, CLI::App** command);
int run_history(const HistoryOptions& options);

/// UNIX-epoch ns of a TIME (see above) at `now_ns`, or nullopt when it is not one.
std::optional<std::int64_t> parse_time(const std::string& text, std::int64_t now_ns);

}  // namespace cranectl
