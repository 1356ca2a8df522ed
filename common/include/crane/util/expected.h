#pragma once
// A value or the reason it could not be produced. Expected failures (an infeasible job, a bad
// configuration value) travel as values of this type; exceptions are kept for process boundaries.

#include <string>
#include <utility>
#include <variant>

namespace crane {

/// Why something could not be done: a stable machine-readable code plus a text for people.
struct Error {
  std::string code;     ///< e.g. "speed_limit", "beyond_rail", "config"
  std::string message;  ///< human-readable, names the offending quantity and its value
};

template <typename T>
class Expected {
 public:
  Expected(T value) : data_(std::move(value)) {}            // NOLINT(google-explicit-constructor)
  Expected(Error error) : data_(std::move(error)) {}        // NOLINT(google-explicit-constructor)

  bool ok() const { return std::holds_alternative<T>(data_); }
  explicit operator bool() const { return ok(); }
  const T& value() const& { return std::get<T>(data_); }
  T& value() & { return std::get<T>(data_); }
  T&& value() && { return std::get<T>(std::move(data_)); }
  const T* operator->() const { return &std::get<T>(data_); }
  T* operator->() { return &std::get<T>(data_); }
  const T& operator*() const { return std::get<T>(data_); }
  const Error& error() const { return std::get<Error>(data_); }

 private:
  std::variant<T, Error> data_;
};

}  // namespace crane
