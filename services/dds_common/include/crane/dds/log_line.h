#pragma once
// One log line, written to stderr with one write(2), with its level and, where they apply, the
// crane and the job (the format and the level filter: crane/dds/logging.h).
//
// The services log from several threads (DDS listeners, timers, the job-store writer), and Fast
// DDS logs from its own thread. A line streamed piece by piece into std::cerr (unit-buffered:
// one write per piece) can be cut in two by another thread's line, which makes the log
// unreadable and defeats anyone who counts its lines. LogLine collects the pieces and writes the
// whole line at once, when the statement that built it ends:
//
//   dds::LogLine() << "job '" << id << "': planning";                         // info
//   dds::LogLine(dds::Level::kWarn).crane(crane_id).job(id) << "plan ignored";
//
// The logger adds the timestamp, the level and "crane-<service>: "; a trailing newline is
// dropped. A line below the configured level is not built (operator<< does nothing).

#include <sstream>
#include <string>
#include <string_view>

#include "crane/dds/logging.h"

namespace crane::dds {

/// Writes `line` to the log's file descriptor (stderr) with as few write(2) calls as the kernel
/// allows (one for a log line; a pipe takes up to PIPE_BUF = 4096 bytes at once); never throws.
void write_log_line(std::string_view line) noexcept;
/// Points the log at `fd` instead of stderr (tests capture lines in a file); returns the old one.
int set_log_fd(int fd) noexcept;

class LogLine {
 public:
  explicit LogLine(Level level = Level::kInfo) : level_(level), enabled_(log_enabled(level)) {}
  LogLine(const LogLine&) = delete;
  LogLine& operator=(const LogLine&) = delete;
  ~LogLine() {
    if (enabled_) write_log(level_, crane_, job_, text_.view());
  }

  /// The crane the line is about (a plant crane id; "" for none).
  LogLine& crane(std::string_view id) noexcept { return field(crane_, id); }
  /// The job the line is about (a job id; "" for none).
  LogLine& job(std::string_view id) noexcept { return field(job_, id); }

  template <typename T>
  LogLine& operator<<(const T& value) {
    if (enabled_) text_ << value;  // a stream sets badbit, it does not throw
    return *this;
  }

 private:
  LogLine& field(std::string& to, std::string_view id) noexcept {
    try {
      if (enabled_) to.assign(id);
    } catch (...) {  // out of memory: the line goes without the field
    }
    return *this;
  }

  Level level_;
  bool enabled_;
  std::string crane_;
  std::string job_;
  std::ostringstream text_;
};

}  // namespace crane::dds
