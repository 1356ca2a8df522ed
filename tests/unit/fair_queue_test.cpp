// crane::plan::FairQueue: the planner's queue serves cranes in turn.
#include "crane/plan/fair_queue.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace crane::plan {
namespace {

std::vector<std::string> drain(FairQueue<std::string>& q) {
  std::vector<std::string> out;
  while (auto item = q.pop()) out.push_back(*item);
  return out;
}

TEST(FairQueue, ServesEachCraneInTurnNotInArrivalOrder) {
  FairQueue<std::string> q;
  // Crane a sends a burst of four before b and c send one each.
  for (int i = 1; i <= 4; ++i) q.push("a", "a" + std::to_string(i), "a" + std::to_string(i));
  q.push("b", "b1", "b1");
  q.push("c", "c1", "c1");
  EXPECT_EQ(q.size(), 6u);
  EXPECT_EQ(q.lanes(), 3u);
  // b and c wait behind one of a's requests, not behind all four.
  EXPECT_EQ(drain(q), (std::vector<std::string>{"a1", "b1", "c1", "a2", "a3", "a4"}));
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.lanes(), 0u);
}

TEST(FairQueue, ANewerAttemptOfAQueuedJobReplacesItInPlace) {
  FairQueue<std::string> q;
  q.push("a", "job-1", "job-1 attempt 1");
  q.push("a", "job-2", "job-2 attempt 1");
  q.push("a", "job-1", "job-1 attempt 2");
  EXPECT_EQ(q.size(), 2u);
  EXPECT_EQ(drain(q), (std::vector<std::string>{"job-1 attempt 2", "job-2 attempt 1"}));
}

TEST(FairQueue, ALaneThatRanDryJoinsAtTheBack) {
  FairQueue<std::string> q;
  q.push("a", "a1", "a1");
  q.push("b", "b1", "b1");
  q.push("b", "b2", "b2");
  EXPECT_EQ(*q.pop(), "a1");  // a has nothing left and is forgotten
  q.push("a", "a2", "a2");    // a comes back after b, which still waits
  EXPECT_EQ(drain(q), (std::vector<std::string>{"b1", "a2", "b2"}));
}

}  // namespace
}  // namespace crane::plan
