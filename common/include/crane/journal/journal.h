#pragma once
// An append-only, fsync'ed record journal: what the dispatcher writes so that no job is lost
// when it dies. Each record is framed as
//
//     "CJR1" | payload length (u32, little endian) | CRC-32 of the payload (u32) | payload
//
// and is on disk (fdatasync) before append() returns. Replay reads records front to back and
// stops at the first frame that is truncated or fails its checksum — the torn write of a crash —
// reporting it as a warning; opening for append cuts the file back to the last good record so
// new records never follow garbage. The payload is opaque here (the dispatcher stores JSON).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "crane/util/expected.h"

namespace crane::journal {

struct Replay {
  std::vector<std::string> records;  ///< every intact record, in order
  std::vector<std::string> warnings; ///< e.g. "journal.log: corrupt record at byte 4096 skipped (...)"
  std::uint64_t valid_bytes = 0;     ///< length of the intact prefix
};

/// Reads every intact record of `path`. A missing file is an empty journal.
Expected<Replay> replay(const std::string& path);

class Journal {
 public:
  /// Opens `path` for appending (creating it and its directory entry durably), after cutting
  /// any damaged tail found by replay(). The replay is returned through `replayed`.
  static Expected<Journal> open(const std::string& path, Replay* replayed = nullptr);

  Journal(Journal&& other) noexcept;
  Journal& operator=(Journal&& other) noexcept;
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;
  ~Journal();

  /// Appends one record and waits until it is on disk.
  std::optional<Error> append(std::string_view payload);

  /// Replaces the journal's content by `records` atomically (write a temporary file, fsync,
  /// rename over, fsync the directory) and keeps appending to the new file.
  std::optional<Error> rewrite(const std::vector<std::string>& records);

  const std::string& path() const { return path_; }
  std::uint64_t size_bytes() const { return size_; }

 private:
  Journal(std::string path, int fd, std::uint64_t size) : path_(std::move(path)), fd_(fd), size_(size) {}
  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

/// CRC-32 (IEEE 802.3) of `data`.
std::uint32_t crc32(std::string_view data);

/// Frames one payload as it is stored on disk.
std::string frame(std::string_view payload);

/// Largest payload accepted (a job record is a few hundred bytes).
inline constexpr std::uint32_t kMaxRecordBytes = 1u << 20;

}  // namespace crane::journal
