#include "core/median.h"

#include <gtest/gtest.h>

namespace hb {
namespace {

TEST(Median, OddEvenAndSingle) {
  EXPECT_EQ(Median({3, 1, 2}), 2);
  EXPECT_EQ(Median({4, 1, 3, 2}), 2.5);  // numpy.median([4, 1, 3, 2])
  EXPECT_EQ(Median({7}), 7);
  EXPECT_EQ(Median({1, 1000, 2, 3, 2}), 2);  // an outlier does not move it
}

TEST(Median, InPlaceReordersButKeepsTheValues) {
  std::vector<double> v = {5, 4, 3, 2, 1, 0};
  EXPECT_EQ(MedianInPlace(&v), 2.5);
  std::sort(v.begin(), v.end());
  EXPECT_EQ(v, (std::vector<double>{0, 1, 2, 3, 4, 5}));
}

TEST(MedianDeathTest, EmptySetIsAProgrammingError) {
  EXPECT_DEATH(Median({}), "Median of an empty set");
}

}  // namespace
}  // namespace hb
