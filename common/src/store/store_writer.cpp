#include "crane/store/store_writer.h"

#include <string_view>
#include <vector>

namespace crane::store {

StoreWriter::StoreWriter(std::unique_ptr<Backend> store, std::function<void(const Done&)> on_done)
    : store_(std::move(store)), on_done_(std::move(on_done)), thread_([this] { run(); }) {}

StoreWriter::~StoreWriter() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

std::uint64_t StoreWriter::submit(Op op) {
  std::uint64_t seq = 0;
  {
    std::lock_guard lock(mutex_);
    seq = next_seq_++;
    pending_.emplace_back(seq, std::move(op));
  }
  wake_.notify_one();
  return seq;
}

void StoreWriter::run() {
  for (;;) {
    std::vector<std::pair<std::uint64_t, Op>> batch;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !pending_.empty(); });
      if (pending_.empty()) return;  // stopping, and everything submitted is done
      // Every append up to the next other op (one transaction), or that one op alone.
      do {
        batch.push_back(std::move(pending_.front()));
        pending_.pop_front();
      } while (batch.front().second.kind == Op::Kind::kAppend && !pending_.empty() &&
               pending_.front().second.kind == Op::Kind::kAppend);
    }
    const Op& first = batch.front().second;
    std::optional<Error> error;
    std::optional<dispatch::StoredJob> found;
    std::size_t purged = 0;
    if (first.kind == Op::Kind::kAppend) {
      std::vector<std::string_view> records;
      records.reserve(batch.size());
      for (const auto& [seq, op] : batch) records.emplace_back(op.text);
      error = store_->append_all(records);
    } else if (first.kind == Op::Kind::kLookup) {
      auto result = store_->lookup(first.text);
      if (result) {
        found = std::move(result).value();
      } else {
        error = result.error();
      }
    } else {
      auto result = store_->purge(first.before_ns);
      if (result) {
        purged = result.value();
      } else {
        error = result.error();
      }
    }
    const std::uint64_t size = store_->size_bytes();
    for (const auto& [seq, op] : batch) {
      Done done;
      done.seq = seq;
      done.kind = op.kind;
      done.error = error;
      if (op.kind == Op::Kind::kLookup) {
        done.job_id = op.text;
        done.found = found;
      }
      done.purged = purged;
      done.size_bytes = size;
      if (on_done_) on_done_(done);
    }
  }
}

}  // namespace crane::store
