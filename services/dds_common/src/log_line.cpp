#include "crane/dds/log_line.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>

namespace crane::dds {
namespace {

std::atomic<int> log_fd{STDERR_FILENO};

}  // namespace

int set_log_fd(int fd) noexcept { return log_fd.exchange(fd); }

void write_log_line(std::string_view line) noexcept {
  const char* at = line.data();
  std::size_t left = line.size();
  const int fd = log_fd.load();
  while (left > 0) {
    const ssize_t n = ::write(fd, at, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return;  // stderr is gone: nothing better to do with a log line
    }
    at += n;
    left -= static_cast<std::size_t>(n);
  }
}

}  // namespace crane::dds
