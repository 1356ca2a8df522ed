// dds::grid_tick / dds::next_tick: the loops of one process's cranes tick together, and a stalled
// loop skips ahead on the same grid instead of bursting.
#include <gtest/gtest.h>

#include <chrono>

#include "crane/dds/service.h"

namespace crane::dds {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::microseconds;

TEST(DdsTick, LoopsStartedApartShareOneGrid) {
  const auto period = std::chrono::duration_cast<Clock::duration>(microseconds(1000));
  const Clock::time_point a_start(microseconds(5'000'123));
  const Clock::time_point b_start(microseconds(5'000'777));  // started 654 µs later
  EXPECT_EQ(grid_tick(a_start, period), Clock::time_point(microseconds(5'001'000)));
  EXPECT_EQ(grid_tick(a_start, period), grid_tick(b_start, period));
  EXPECT_EQ(grid_tick(Clock::time_point(microseconds(5'001'000)), period),
            Clock::time_point(microseconds(5'001'000)));  // on the grid: that very tick
}

TEST(DdsTick, AStalledLoopSkipsAheadOnTheGrid) {
  const auto period = std::chrono::duration_cast<Clock::duration>(microseconds(1000));
  const Clock::time_point tick(microseconds(7'000'000));
  // On time, or a few periods late: one period on (the loop catches up).
  EXPECT_EQ(next_tick(tick, period, tick + microseconds(300)), tick + period);
  EXPECT_EQ(next_tick(tick, period, tick + microseconds(5'000)), tick + period);
  // Stalled for 50 periods: the next grid tick after now, not 50 ticks in a burst.
  EXPECT_EQ(next_tick(tick, period, tick + microseconds(50'400)), tick + microseconds(51'000));
}

}  // namespace
}  // namespace crane::dds
