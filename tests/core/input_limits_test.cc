#include "core/input_limits.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <new>
#include <stdexcept>

#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using testing::ErrorOf;

TEST(ParseInteger, ReadsDecimalIntegersInRangeOnly) {
  EXPECT_EQ(ParseInteger("42", 0, 100), 42);
  EXPECT_EQ(ParseInteger("-7", -10, 10), -7);
  EXPECT_EQ(ParseInteger("+7", -10, 10), 7);
  EXPECT_EQ(ParseInteger("9223372036854775807", 0, std::numeric_limits<int64_t>::max()),
            std::numeric_limits<int64_t>::max());
  for (const char* bad : {"", "-", "+", " 1", "1 ", "1.5", "1e3", "0x10", "abc", "12a",
                          "9223372036854775808", "99999999999999999999999"})
    EXPECT_EQ(ParseInteger(bad, std::numeric_limits<int64_t>::min(),
                           std::numeric_limits<int64_t>::max()),
              std::nullopt)
        << bad;
  // No narrowing: 99999999999 is refused for a 32-bit field, not wrapped.
  EXPECT_EQ(ParseInteger("99999999999", 0, std::numeric_limits<int32_t>::max()), std::nullopt);
  EXPECT_EQ(ParseInteger("101", 0, 100), std::nullopt);
}

TEST(ParseInteger, ErrorsNameWhereAndTheRange) {
  EXPECT_THAT(
      ErrorOf([] { ParseIntegerOrThrow("1e12", 0, 100, "f.csv:3: frame", "a frame index"); }),
              AllOf(HasSubstr("f.csv:3: frame = '1e12'"), HasSubstr("a frame index"),
                    HasSubstr("[0, 100]")));
  EXPECT_EQ(WholeNumberOrThrow(640, 1, 1000000, "w"), 640);
  for (double bad : {640.5, 0.0, 99999999999.0, 1e300, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()})
    EXPECT_THAT(ErrorOf([&] { WholeNumberOrThrow(bad, 1, 1000000, "rig.toml: size"); }),
                AllOf(HasSubstr("rig.toml: size = "), HasSubstr("[1, 1000000]")))
        << bad;
}

TEST(NodeBudget, RefusesMoreNodesThanItsBound) {
  NodeBudget budget("bomb.yaml", 3);
  budget.Take();
  budget.Take();
  budget.Take();
  EXPECT_THAT(ErrorOf([&] { budget.Take(); }),
              AllOf(HasSubstr("bomb.yaml"), HasSubstr("more than 3 nodes")));
}

TEST(ReadingInput, NamesTheInputOfAnyOtherException) {
  EXPECT_EQ(ReadingInput("a.json", [] { return 5; }), 5);
  EXPECT_THAT(ErrorOf([] {
                ReadingInput("a.json", []() -> int { throw std::out_of_range("stoul"); });
              }),
              AllOf(HasSubstr("a.json: internal error while reading it"), HasSubstr("stoul")));
  EXPECT_THAT(ErrorOf([] { ReadingInput("b.yml", []() -> int { throw std::bad_alloc(); }); }),
              HasSubstr("b.yml: out of memory while reading it"));
  // hb::Error passes unchanged.
  EXPECT_EQ(ErrorOf([] { ReadingInput("c.csv", []() -> int { HB_THROW("c.csv:2: bad"); }); }),
            "c.csv:2: bad");
}

}  // namespace
}  // namespace hb
