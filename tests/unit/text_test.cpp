// text::number, the one number formatter (crane/util/text.h): the shortest form as it always
// was, and fixed notation exactly as printf's %.*f.

#include "crane/util/text.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

namespace crane::text {
namespace {

TEST(TextNumber, ShortestFormKeepsItsBehaviour) {
  EXPECT_EQ(number(0.3), "0.3");
  EXPECT_EQ(number(1e-9), "1e-09");
  EXPECT_EQ(number(1234567.0), "1.23457e+06");
  EXPECT_EQ(number(0.123456789, 9), "0.123456789");
  EXPECT_EQ(number(2.0, 9), "2");
  EXPECT_EQ(number(std::nan("")), "nan");
  EXPECT_EQ(number(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(TextNumber, FixedNotationIsPrintfsF) {
  constexpr auto kFixed = Notation::kFixed;
  for (double v : {0.0, 0.3, -1.25, 12.3456789, 1e-9, 123456.5, -0.0005, 2.675}) {
    for (int decimals : {0, 1, 2, 3, 4, 9}) {
      char expected[64];
      std::snprintf(expected, sizeof expected, "%.*f", decimals, v);
      EXPECT_EQ(number(v, decimals, kFixed), expected) << v << " with " << decimals << " decimals";
    }
  }
  EXPECT_EQ(number(0.3, 3, kFixed), "0.300");
  EXPECT_EQ(number(20.0, 0, kFixed), "20");
}

}  // namespace
}  // namespace crane::text
