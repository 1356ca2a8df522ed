#include "crane/util/text.h"

#include <cstdint>
#include <sstream>

namespace crane::text {
namespace {

/// Length of the valid UTF-8 sequence starting at s[i] (1–4), or 0 when it is not valid there.
std::size_t utf8_sequence(std::string_view s, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<std::uint8_t>(s[k]); };
  const std::uint8_t b0 = byte(i);
  if (b0 < 0x80) return 1;
  std::size_t n = 0;
  std::uint32_t cp = 0;
  if ((b0 & 0xE0) == 0xC0) {
    n = 2;
    cp = b0 & 0x1F;
  } else if ((b0 & 0xF0) == 0xE0) {
    n = 3;
    cp = b0 & 0x0F;
  } else if ((b0 & 0xF8) == 0xF0) {
    n = 4;
    cp = b0 & 0x07;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (byte(i + k) & 0x3F);
  }
  static constexpr std::uint32_t kMin[] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < kMin[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;  // overlong, surrogate
  return n;
}

bool control(std::uint8_t b) { return b < 0x20 || b == 0x7F; }

}  // namespace

bool is_valid_utf8(std::string_view s) {
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t n = utf8_sequence(s, i);
    if (n == 0) return false;
    i += n;
  }
  return true;
}

std::optional<std::string> text_problem(std::string_view s, std::size_t max_bytes, bool allow_empty) {
  if (s.empty()) return allow_empty ? std::nullopt : std::optional<std::string>("empty");
  if (s.size() > max_bytes) return "too_long";
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t n = utf8_sequence(s, i);
    if (n == 0) return "invalid_utf8";
    if (n == 1 && control(static_cast<std::uint8_t>(s[i]))) return "control_character";
    i += n;
  }
  return std::nullopt;
}

std::string printable(std::string_view s, std::size_t max_bytes) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  const std::size_t end = s.size() < max_bytes ? s.size() : max_bytes;
  out.reserve(end + 8);
  for (std::size_t i = 0; i < end;) {
    const std::size_t n = utf8_sequence(s, i);
    const auto b = static_cast<std::uint8_t>(s[i]);
    if (n == 0 || (n == 1 && control(b)) || i + n > end) {
      out += "\\x";
      out += kHex[b >> 4];
      out += kHex[b & 0xF];
      ++i;
    } else if (b == '\\') {
      out += "\\\\";
      ++i;
    } else {
      out.append(s.substr(i, n));
      i += n;
    }
  }
  if (s.size() > max_bytes) out += "…";
  return out;
}

std::string number(double v, int digits, Notation notation) {
  std::ostringstream out;
  if (notation == Notation::kFixed) out << std::fixed;
  out.precision(digits);
  out << v;
  return out.str();
}

std::string fit(std::string_view s, std::size_t max_bytes) {
  if (s.size() <= max_bytes) return std::string(s);
  std::size_t end = max_bytes;
  while (end > 0 && (static_cast<std::uint8_t>(s[end]) & 0xC0) == 0x80) --end;  // not inside a character
  return std::string(s.substr(0, end));
}

}  // namespace crane::text
