// cranectl history: the times its --since / --until take.

#include <gtest/gtest.h>

#include "history.h"

namespace cranectl {
namespace {

constexpr std::int64_t kNow = 1'781'668'800'000'000'000;  // 2026-06-17T04:00:00Z

TEST(HistoryTime, DatesAndTimesAreUtc) {
  EXPECT_EQ(parse_time("2026-06-17", kNow), kNow - 4 * 3600'000'000'000LL);
  EXPECT_EQ(parse_time("2026-06-17T04:00", kNow), kNow);
  EXPECT_EQ(parse_time("2026-06-17T04:00:30Z", kNow), kNow + 30'000'000'000LL);
  EXPECT_EQ(parse_time("2026-06-17 04:00:30", kNow), kNow + 30'000'000'000LL);
}

TEST(HistoryTime, DurationsAreTimesAgo) {
  EXPECT_EQ(parse_time("90s", kNow), kNow - 90'000'000'000LL);
  EXPECT_EQ(parse_time("15m", kNow), kNow - 900'000'000'000LL);
  EXPECT_EQ(parse_time("6h", kNow), kNow - 6 * 3600'000'000'000LL);
  EXPECT_EQ(parse_time("7d", kNow), kNow - 7 * 86400'000'000'000LL);
  EXPECT_EQ(parse_time("0.5h", kNow), kNow - 1800'000'000'000LL);
}

TEST(HistoryTime, AnythingElseIsRefused) {
  for (const char* bad : {"", "yesterday", "2026-13-01", "2026-06-17T25:00", "7w", "-1h", "2026-6-1", "1h ago"}) {
    EXPECT_FALSE(parse_time(bad, kNow).has_value()) << bad;
  }
}

}  // namespace
}  // namespace cranectl
