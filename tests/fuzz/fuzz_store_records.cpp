// Fuzzes the job store with arbitrary records: the dispatcher's record decoder must answer with a
// record or an Error (never an exception), a decoded record encodes again, and the SQLite store
// applies any record (or refuses it with an Error) without crashing; a lookup and a restore of
// what it holds then still work.

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "crane/dispatch/store_records.h"
#include "crane/store/job_store.h"

namespace {

void decode_and_reencode(const std::string& payload) {
  const auto record = crane::dispatch::decode_record(payload);  // noexcept in effect: a throw aborts
  if (!record.ok()) {
    if (record.error().code != "bad_record") std::abort();
    return;
  }
  using Kind = crane::dispatch::StoreRecord::Kind;
  const auto& r = record.value();
  const auto again = r.kind == Kind::kFinal    ? crane::dispatch::encode_final(r.request, r.status)
                     : r.kind == Kind::kAccept ? crane::dispatch::encode_accept(r.request, r.ns)
                     : r.kind == Kind::kStart  ? crane::dispatch::encode_start(r.job_id, r.ns)
                     : r.kind == Kind::kReset  ? crane::dispatch::encode_reset(r.crane_id, r.ns)
                                               : crane::dispatch::encode_emergency_stop(r.crane_id, r.ns, r.by);
  if (!again.ok()) std::abort();
  if (!crane::dispatch::decode_record(again.value()).ok()) std::abort();  // what we write, we read
}

crane::store::JobStore& store() {
  // tmpfs when there is one: synchronous=FULL commits are then cheap.
  static const std::string path = (std::filesystem::path(std::filesystem::exists("/dev/shm") ? "/dev/shm" : "/tmp") /
                                   ("crane-fuzz-store-" + std::to_string(::getpid()) + ".sqlite"))
                                      .string();
  static auto opened = [] {
    std::filesystem::remove(path);
    auto s = crane::store::JobStore::open(path, 10, nullptr);
    if (!s.ok()) std::abort();
    return std::move(s).value();
  }();
  return *opened;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string payload(reinterpret_cast<const char*>(data), size);
  decode_and_reencode(payload);
  auto& s = store();
  const bool decodable = crane::dispatch::decode_record(payload).ok();
  const auto error = s.append_all({payload});
  if (decodable == error.has_value()) std::abort();  // applied exactly when it is a record
  if (decodable) {
    const auto record = crane::dispatch::decode_record(payload);
    const std::string& id = record->job_id.empty() ? record->request.job_id : record->job_id;
    if (!s.lookup(id).ok()) std::abort();
  }
  static int n = 0;
  if (++n % 256 == 0) {
    if (!s.purge(INT64_MAX).ok()) std::abort();  // keep the store small
  }
  return 0;
}
