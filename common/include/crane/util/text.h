#pragma once
// Text that arrives from outside (the DDS bus, the job store, a plant file, a command line) checked and made
// safe before it reaches a log line, a JSON document or a reply.
//
// is_clean_text(): valid UTF-8 (no overlong forms, no surrogates, nothing above U+10FFFF), at most
// `max_bytes` bytes, and free of control characters (U+0000–U+001F and U+007F). The reason it is
// not is named by text_problem() ("empty", "too_long", "invalid_utf8", "control_character").
// printable(): any byte string made fit for a log line or a JSON string: invalid UTF-8 bytes and
// control characters become \xNN escapes, and text beyond `max_bytes` is cut with "…".

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace crane::text {

/// Why `s` is not clean text within `max_bytes`, or nullopt when it is. `allow_empty` false makes
/// the empty string a problem ("empty").
std::optional<std::string> text_problem(std::string_view s, std::size_t max_bytes, bool allow_empty = true);
inline bool is_clean_text(std::string_view s, std::size_t max_bytes, bool allow_empty = true) {
  return !text_problem(s, max_bytes, allow_empty).has_value();
}
/// True when `s` is valid UTF-8 (whatever its length and characters).
bool is_valid_utf8(std::string_view s);

/// `s` with invalid UTF-8 and control characters escaped as \xNN (and a backslash as \\), cut
/// after `max_bytes` bytes of input with "…" appended. Always valid UTF-8.
std::string printable(std::string_view s, std::size_t max_bytes = 256);

/// How number() writes a value.
enum class Notation {
  kShortest,  ///< `digits` significant digits, the shortest form (printf %.*g: "0.3", "1e-09")
  kFixed,     ///< `digits` digits after the point (printf %.*f: "0.300", "12.0"), for columns
};

/// A number for people: by default `digits` significant digits, the shortest form ("0.3",
/// "1e-09", "nan"); with Notation::kFixed, `digits` decimals ("3.142"). The one number formatter
/// of messages, logs, tables and CSV files.
std::string number(double v, int digits = 6, Notation notation = Notation::kShortest);

/// `s` cut to at most `max_bytes` bytes at a UTF-8 character boundary (for a bounded IDL string
/// that we write ourselves: a reason text built from several parts). `s` must be valid UTF-8.
std::string fit(std::string_view s, std::size_t max_bytes);

}  // namespace crane::text
