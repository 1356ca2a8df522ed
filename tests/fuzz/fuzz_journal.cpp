// Fuzzes journal replay with arbitrary file content: every intact prefix is recovered, damage is
// reported as a warning, nothing crashes.

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "crane/journal/journal.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/crane-fuzz-journal-" + std::to_string(::getpid());
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  const auto replayed = crane::journal::replay(path);
  if (!replayed.ok()) std::abort();
  if (replayed->valid_bytes > size) std::abort();
  if (replayed->valid_bytes < size && replayed->warnings.empty()) std::abort();
  // Re-framing the recovered records reproduces the intact prefix byte for byte.
  std::string again;
  for (const auto& r : replayed->records) again += crane::journal::frame(r);
  if (again != std::string(reinterpret_cast<const char*>(data), replayed->valid_bytes)) std::abort();
  return 0;
}
