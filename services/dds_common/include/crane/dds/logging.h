#pragma once
// The services' log (spdlog underneath): one line per event on stderr, with a UTC timestamp, a
// level, the service and, where they apply, the crane and the job. Call sites write lines with
// dds::LogLine (crane/dds/log_line.h); this header is the set-up (dds::service_main calls
// configure_logging from --log-level and --log-json) and the format.
//
// Text (the default), one line per event:
//
//   <ts> <level> [crane=<id>] [job=<id>] crane-<service>: <message>
//   2026-12-17T04:55:01.123Z info  crane=lab-crane crane-controller: job 'a': tracking 2.99 s move ...
//   2026-12-17T04:55:02.007Z warn  crane=lab-crane job=a crane-dispatcher: job 'a': plan not handed over ...
//
//   ts      UTC, ISO 8601 with milliseconds and a "Z"
//   level   trace, debug, info, warn or error, padded to five characters
//   crane   the plant crane id, left out when the line is about no one crane
//   job     the job id, left out when the line is about no one job
//   A crane or job value other than letters, digits and . _ - : / @ + is written in double quotes
//   ("\"" and "\\" escaped, control characters and invalid UTF-8 as \xNN).
//   "crane-<service>: <message>" runs unchanged to the end of the line, so a grep for a message
//   (": tracking", "running (config", "secured as") finds it as before. A message that is not
//   clean text (control characters, a newline inside, invalid UTF-8) is written with \xNN escapes
//   (text::printable), so a line is always one line of valid UTF-8.
//
// JSON (--log-json), one object per line, keys in this order, crane and job only when set:
//
//   {"ts":"2026-12-17T04:55:01.123Z","level":"info","service":"crane-controller",
//    "crane":"lab-crane","job":"a","msg":"job 'a': tracking 2.99 s move ..."}
//
//   Strings are JSON-escaped (quotes, backslashes, control characters as \n or \u00XX); bytes
//   that are not valid UTF-8 become U+FFFD, so every line is valid JSON.
//
// Levels: a line below the configured level (--log-level, default info) is not built at all;
// `off` logs nothing. Writes: each line is formatted whole and written with one write(2) (see
// crane/dds/log_line.h for why); formatting holds a mutex for a few microseconds (spdlog's
// pattern formatter caches the time of day), the write holds none. Logging never throws: a line
// that cannot be built (out of memory) is dropped. Fast DDS's own log (eprosima Log, its
// warnings and errors on stdout / stderr) keeps its own format.

#include <optional>
#include <string>
#include <string_view>

#include "crane/util/severity.h"

namespace crane::dds {

enum class Level { kTrace, kDebug, kInfo, kWarn, kError, kOff };

/// "trace", "debug", "info", "warn", "error" or "off"; nullopt for any other name.
std::optional<Level> level_from_name(std::string_view name);
/// The name of `level` (as level_from_name reads it).
std::string_view name_of(Level level);

struct LogSettings {
  std::string service = "dds";  ///< written as "crane-<service>"
  Level level = Level::kInfo;   ///< lines below it are dropped
  bool json = false;            ///< one JSON object per line instead of text
};

/// Sets the format and the filter of every following line. dds::service_main calls it before
/// its node (and any other thread) starts; until then the settings are LogSettings{}.
void configure_logging(const LogSettings& settings);

/// True when a line at `level` is written under the current settings.
bool log_enabled(Level level) noexcept;

/// Writes one line at `level` with the given crane and job fields ("" leaves a field out); a
/// trailing newline of `message` is dropped. Never throws. Call sites use dds::LogLine.
void write_log(Level level, std::string_view crane, std::string_view job, std::string_view message) noexcept;

/// The level a core's line of this severity is logged at (debug, info, warn, error).
Level level_of(Severity severity);

}  // namespace crane::dds
