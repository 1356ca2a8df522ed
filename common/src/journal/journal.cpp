#include "crane/journal/journal.h"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

namespace crane::journal {
namespace {

constexpr char kMagic[4] = {'C', 'J', 'R', '1'};
constexpr std::size_t kHeaderBytes = 12;

std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}

void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
}

std::uint32_t get_u32(const char* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}

Error os_error(const std::string& what, const std::string& path) {
  return Error{"journal", path + ": " + what + ": " + std::strerror(errno)};
}

/// Writes all of `data` to `fd`, retrying on short writes and EINTR.
bool write_all(int fd, std::string_view data) {
  while (!data.empty()) {
    const ssize_t n = ::write(fd, data.data(), data.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

/// fsyncs the directory holding `path`, so a created or renamed file survives a crash.
bool sync_directory(const std::string& path) {
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) dir = ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  ::close(fd);
  return ok;
}

}  // namespace

std::uint32_t crc32(std::string_view data) {
  static const auto table = make_crc_table();
  std::uint32_t c = 0xFFFFFFFFu;
  for (const char ch : data) c = table[(c ^ static_cast<unsigned char>(ch)) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::string frame(std::string_view payload) {
  std::string out(kMagic, sizeof kMagic);
  put_u32(out, static_cast<std::uint32_t>(payload.size()));
  put_u32(out, crc32(payload));
  out.append(payload);
  return out;
}

Expected<Replay> replay(const std::string& path) {
  Replay out;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (!std::filesystem::exists(path)) return out;
    return os_error("cannot read journal", path);
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string data = buffer.str();
  std::size_t pos = 0;
  while (pos < data.size()) {
    const auto damaged = [&](const std::string& why) {
      out.warnings.push_back(path + ": " + why + " at byte " + std::to_string(pos) + "; " +
                             std::to_string(data.size() - pos) + " trailing bytes skipped");
    };
    if (data.size() - pos < kHeaderBytes) {
      damaged("truncated record header");
      break;
    }
    if (std::memcmp(data.data() + pos, kMagic, sizeof kMagic) != 0) {
      damaged("bad record marker");
      break;
    }
    const std::uint32_t length = get_u32(data.data() + pos + 4);
    const std::uint32_t checksum = get_u32(data.data() + pos + 8);
    if (length > kMaxRecordBytes) {
      damaged("record length " + std::to_string(length) + " beyond limit");
      break;
    }
    if (data.size() - pos - kHeaderBytes < length) {
      damaged("truncated record");
      break;
    }
    std::string payload = data.substr(pos + kHeaderBytes, length);
    if (crc32(payload) != checksum) {
      damaged("checksum mismatch");
      break;
    }
    out.records.push_back(std::move(payload));
    pos += kHeaderBytes + length;
  }
  out.valid_bytes = pos;
  return out;
}

Expected<Journal> Journal::open(const std::string& path, Replay* replayed) {
  auto read = replay(path);
  if (!read) return read.error();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return os_error("cannot open journal for appending", path);
  if (::ftruncate(fd, static_cast<off_t>(read->valid_bytes)) != 0 || ::fdatasync(fd) != 0 ||
      !sync_directory(path)) {
    const Error error = os_error("cannot prepare journal", path);
    ::close(fd);
    return error;
  }
  const std::uint64_t size = read->valid_bytes;
  if (replayed) *replayed = std::move(read).value();
  return Journal(path, fd, size);
}

Journal::Journal(Journal&& other) noexcept : path_(std::move(other.path_)), fd_(other.fd_), size_(other.size_) {
  other.fd_ = -1;
}

Journal& Journal::operator=(Journal&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    fd_ = other.fd_;
    size_ = other.size_;
    other.fd_ = -1;
  }
  return *this;
}

Journal::~Journal() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<Error> Journal::append(std::string_view payload) {
  if (payload.size() > kMaxRecordBytes) {
    return Error{"journal", path_ + ": record of " + std::to_string(payload.size()) + " bytes beyond limit"};
  }
  const std::string bytes = frame(payload);
  if (!write_all(fd_, bytes) || ::fdatasync(fd_) != 0) return os_error("cannot append to journal", path_);
  size_ += bytes.size();
  return std::nullopt;
}

std::optional<Error> Journal::rewrite(const std::vector<std::string>& records) {
  const std::string temp = path_ + ".tmp";
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return os_error("cannot create", temp);
  std::uint64_t size = 0;
  for (const auto& record : records) {
    const std::string bytes = frame(record);
    if (!write_all(fd, bytes)) {
      const Error error = os_error("cannot write", temp);
      ::close(fd);
      return error;
    }
    size += bytes.size();
  }
  if (::fsync(fd) != 0) {
    const Error error = os_error("cannot sync", temp);
    ::close(fd);
    return error;
  }
  ::close(fd);
  if (::rename(temp.c_str(), path_.c_str()) != 0 || !sync_directory(path_)) {
    return os_error("cannot replace journal with", temp);
  }
  const int appender = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (appender < 0) return os_error("cannot reopen journal", path_);
  if (fd_ >= 0) ::close(fd_);
  fd_ = appender;
  size_ = size;
  return std::nullopt;
}

}  // namespace crane::journal
