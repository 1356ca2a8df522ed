#include "crane/dds/logging.h"

#include <spdlog/logger.h>
#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/sink.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <vector>

#include "crane/util/text.h"
#include "crane/dds/log_line.h"

namespace crane::dds {
namespace {

constexpr std::array<std::string_view, 6> kLevelNames = {"trace", "debug", "info", "warn", "error", "off"};

// The timestamp and the level come from spdlog's pattern; the rest of the line is the payload
// (built by write_log for the current format).
constexpr const char* kTextPattern = "%Y-%m-%dT%H:%M:%S.%eZ %* %v";
constexpr const char* kJsonPattern = R"({"ts":"%Y-%m-%dT%H:%M:%S.%eZ","level":"%*",%v})";

spdlog::level::level_enum to_spdlog(Level level) {
  switch (level) {
    case Level::kTrace:
      return spdlog::level::trace;
    case Level::kDebug:
      return spdlog::level::debug;
    case Level::kInfo:
      return spdlog::level::info;
    case Level::kWarn:
      return spdlog::level::warn;
    case Level::kError:
      return spdlog::level::err;
    case Level::kOff:
      return spdlog::level::off;
  }
  return spdlog::level::off;
}

Level from_spdlog(spdlog::level::level_enum level) {
  switch (level) {
    case spdlog::level::trace:
      return Level::kTrace;
    case spdlog::level::debug:
      return Level::kDebug;
    case spdlog::level::info:
      return Level::kInfo;
    case spdlog::level::warn:
      return Level::kWarn;
    case spdlog::level::err:
    case spdlog::level::critical:
      return Level::kError;
    default:
      return Level::kOff;
  }
}

/// The %* flag: our level names (spdlog's own say "warning"), padded to five in text.
class LevelFlag final : public spdlog::custom_flag_formatter {
 public:
  explicit LevelFlag(bool padded) : padded_(padded) {}
  void format(const spdlog::details::log_msg& msg, const std::tm&, spdlog::memory_buf_t& dest) override {
    const std::string_view name = name_of(from_spdlog(msg.level));
    dest.append(name.data(), name.data() + name.size());
    for (std::size_t n = name.size(); padded_ && n < 5; ++n) dest.push_back(' ');
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<LevelFlag>(padded_);
  }

 private:
  bool padded_;
};

std::unique_ptr<spdlog::formatter> make_formatter(bool json) {
  auto formatter = std::make_unique<spdlog::pattern_formatter>(spdlog::pattern_time_type::utc, "\n");
  formatter->add_flag<LevelFlag>('*', !json).set_pattern(json ? kJsonPattern : kTextPattern);
  return formatter;
}

/// Formats a line whole, then writes it with one write(2) (write_log_line) outside the lock.
class LineSink final : public spdlog::sinks::sink {
 public:
  LineSink() : formatter_(make_formatter(false)) {}
  void log(const spdlog::details::log_msg& msg) override {
    spdlog::memory_buf_t line;
    {
      std::lock_guard lock(mutex_);
      formatter_->format(msg, line);
    }
    write_log_line(std::string_view(line.data(), line.size()));
  }
  void flush() override {}
  void set_pattern(const std::string& pattern) override {
    auto formatter =
        std::make_unique<spdlog::pattern_formatter>(pattern, spdlog::pattern_time_type::utc, "\n");
    set_formatter(std::move(formatter));
  }
  void set_formatter(std::unique_ptr<spdlog::formatter> formatter) override {
    std::lock_guard lock(mutex_);
    formatter_ = std::move(formatter);
  }

 private:
  std::mutex mutex_;
  std::unique_ptr<spdlog::formatter> formatter_;
};

/// What the payload needs: immutable once published, so a line read on any thread sees one
/// consistent set (configure_logging publishes a new one and keeps the old ones alive).
struct Format {
  std::string service;  ///< "crane-<service>"
  bool json = false;
};

struct Logger {
  std::shared_ptr<LineSink> sink = std::make_shared<LineSink>();
  spdlog::logger logger{"crane", sink};
  std::mutex configure_mutex;
  std::vector<std::unique_ptr<const Format>> formats;  // every one published, never freed
  std::atomic<const Format*> format{nullptr};

  Logger() {
    logger.set_level(spdlog::level::info);
    logger.set_error_handler([](const std::string&) {});  // a line that cannot be written is dropped
    formats.push_back(std::make_unique<const Format>(Format{"crane-dds", false}));
    format.store(formats.back().get());
  }
};

/// Never destroyed: a thread may still log while the process exits.
Logger& logger() {
  static Logger* const instance = new Logger();
  return *instance;
}

bool is_bare(std::string_view value) {
  for (const char c : value) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    std::string_view("._-:/@+").find(c) != std::string_view::npos;
    if (!ok) return false;
  }
  return !value.empty();
}

void append_field(std::string& out, std::string_view key, std::string_view value) {
  if (value.empty()) return;
  out += key;
  out += '=';
  if (is_bare(value)) {
    out += value;
  } else {
    out += '"';
    for (const char c : text::printable(value, value.size())) {
      if (c == '"') out += '\\';
      out += c;
    }
    out += '"';
  }
  out += ' ';
}

std::string json_string(std::string_view s) {
  return nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string text_payload(const Format& format, std::string_view crane, std::string_view job,
                         std::string_view message) {
  std::string out;
  append_field(out, "crane", crane);
  append_field(out, "job", job);
  out += format.service;
  out += ": ";
  if (text::is_clean_text(message, message.size())) {
    out += message;
  } else {
    out += text::printable(message, message.size());
  }
  return out;
}

std::string json_payload(const Format& format, std::string_view crane, std::string_view job,
                         std::string_view message) {
  std::string out = "\"service\":" + json_string(format.service);
  if (!crane.empty()) out += ",\"crane\":" + json_string(crane);
  if (!job.empty()) out += ",\"job\":" + json_string(job);
  out += ",\"msg\":" + json_string(message);
  return out;
}

}  // namespace

std::optional<Level> level_from_name(std::string_view name) {
  for (std::size_t i = 0; i < kLevelNames.size(); ++i) {
    if (kLevelNames[i] == name) return static_cast<Level>(i);
  }
  return std::nullopt;
}

std::string_view name_of(Level level) { return kLevelNames.at(static_cast<std::size_t>(level)); }

void configure_logging(const LogSettings& settings) {
  Logger& l = logger();
  std::lock_guard lock(l.configure_mutex);
  l.formats.push_back(std::make_unique<const Format>(Format{"crane-" + settings.service, settings.json}));
  l.sink->set_formatter(make_formatter(settings.json));
  l.format.store(l.formats.back().get());
  l.logger.set_level(to_spdlog(settings.level));
}

bool log_enabled(Level level) noexcept {
  return level != Level::kOff && logger().logger.should_log(to_spdlog(level));
}

void write_log(Level level, std::string_view crane, std::string_view job, std::string_view message) noexcept {
  if (!log_enabled(level)) return;
  while (!message.empty() && message.back() == '\n') message.remove_suffix(1);
  try {
    Logger& l = logger();
    const Format& format = *l.format.load();
    const std::string payload =
        format.json ? json_payload(format, crane, job, message) : text_payload(format, crane, job, message);
    l.logger.log(to_spdlog(level), spdlog::string_view_t(payload.data(), payload.size()));
  } catch (...) {
    // Out of memory while building the line: it is dropped, the caller goes on.
  }
}

Level level_of(Severity severity) {
  switch (severity) {
    case Severity::kDebug:
      return Level::kDebug;
    case Severity::kInfo:
      return Level::kInfo;
    case Severity::kWarn:
      return Level::kWarn;
    case Severity::kError:
      return Level::kError;
  }
  return Level::kError;  // not an enumerator: shown rather than dropped
}

}  // namespace crane::dds
