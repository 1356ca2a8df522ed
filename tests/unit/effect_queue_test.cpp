// The EffectQueue that keeps a slow job store off the dispatcher's event loop: a lane's effects
// wait for its durable records, other lanes' effects and the caller never do.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "crane/dispatch/effect_queue.h"
#include "crane/store/store_writer.h"

namespace crane::dispatch {
namespace {

/// A job store whose appends take `delay` (a stalled disk).
class SlowStore : public store::Backend {
 public:
  explicit SlowStore(std::chrono::milliseconds delay) : delay_(delay) {}
  std::optional<Error> append_all(const std::vector<std::string_view>& payloads) override {
    std::this_thread::sleep_for(delay_);
    appended_ += payloads.size();
    return std::nullopt;
  }
  Expected<std::optional<StoredJob>> lookup(const std::string&) override { return std::optional<StoredJob>(); }
  Expected<std::size_t> purge(std::int64_t) override { return std::size_t{0}; }
  std::uint64_t size_bytes() const override { return 0; }
  std::atomic<std::size_t> appended_{0};

 private:
  std::chrono::milliseconds delay_;
};

TEST(EffectQueue, ASlowStoreHoldsOnlyItsLaneAndNeverTheCaller) {
  using Clock = std::chrono::steady_clock;
  std::mutex m;
  std::condition_variable cv;
  std::vector<std::uint64_t> completions;  // posted back by the writer thread
  store::StoreWriter writer(std::make_unique<SlowStore>(std::chrono::milliseconds(400)), [&](const store::Done& d) {
    std::lock_guard lock(m);
    completions.push_back(d.seq);
    cv.notify_all();
  });
  std::vector<std::string> applied;
  EffectQueue queue({[&](const Effect& e) {
                       if (const auto* s = std::get_if<PublishStatus>(&e.action)) applied.push_back(s->status.job_id);
                       if (const auto* h = std::get_if<HandOverPlan>(&e.action)) applied.push_back("handover:" + h->job_id);
                       if (std::holds_alternative<SendStop>(e.action)) applied.push_back("stop");
                     },
                     [&](const Effect& e) {
                       return writer.submit(store::Op{store::Op::Kind::kAppend,
                                                      std::get<StoreAppend>(e.action).record});
                     }});
  JobStatus a_status, b_status;
  a_status.job_id = "a-job";
  b_status.job_id = "b-job";
  const auto t0 = Clock::now();
  queue.push({{"a", StoreAppend{"start of a-job"}},
              {"a", HandOverPlan{"a-job", "a", {}}},
              {"a", PublishStatus{a_status}},
              {"b", PublishStatus{b_status}},
              {"a", SendStop{}}});
  const double push_s = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_LT(push_s, 0.05) << "the event loop (and its heartbeat) must not wait for the disk";
  EXPECT_EQ(applied, (std::vector<std::string>{"b-job", "stop"})) << "another crane's effects do not wait";
  EXPECT_EQ(queue.held(), 2u);
  // A heartbeat-like tick meanwhile keeps running: the writer is still busy.
  for (int i = 0; i < 3; ++i) {
    const auto t = Clock::now();
    queue.push({{"b", PublishStatus{b_status}}});
    EXPECT_LT(std::chrono::duration<double>(Clock::now() - t).count(), 0.01);
  }
  {
    std::unique_lock lock(m);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(5), [&] { return !completions.empty(); }));
  }
  queue.store_done(completions.front());
  EXPECT_EQ(applied, (std::vector<std::string>{"b-job", "stop", "b-job", "b-job", "b-job", "handover:a-job",
                                               "a-job"}))
      << "the hand-over follows its durable start record";
  EXPECT_EQ(queue.held(), 0u);
}

TEST(EffectQueue, StoreOpsAreSubmittedInTheCoresOrderAcrossLanes) {
  std::vector<std::string> submitted;
  std::uint64_t seq = 0;
  EffectQueue queue({[](const Effect&) {},
                     [&](const Effect& e) {
                       if (const auto* a = std::get_if<StoreAppend>(&e.action)) submitted.push_back(a->record);
                       if (std::holds_alternative<LookupJob>(e.action)) submitted.push_back("lookup");
                       return ++seq;
                     }});
  queue.push({{"a", StoreAppend{"1"}}, {"a", PublishStatus{}}, {"a", StoreAppend{"2"}}});
  queue.push({{"b", StoreAppend{"3"}}, {"", LookupJob{"x"}}, {"a", StoreAppend{"4"}}});
  EXPECT_EQ(submitted, (std::vector<std::string>{"1", "2", "3", "lookup", "4"}));
}

}  // namespace
}  // namespace crane::dispatch
