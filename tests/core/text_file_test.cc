#include "core/text_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/calibration/board.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;
using testing::ErrorOf;

TEST(ReadTextFile, ReadsAFileAndRefusesWhatIsNotOne) {
  testing::TempDir dir;
  WriteTextFileAtomically(dir.File("a.txt"), "one\ntwo\n");
  EXPECT_EQ(ReadTextFile(dir.File("a.txt")), "one\ntwo\n");
  EXPECT_THAT(ErrorOf([&] { ReadTextFile(dir.File("none.txt")); }), HasSubstr("no such file"));
  EXPECT_THAT(ErrorOf([&] { ReadTextFile(dir.path()); }), HasSubstr("is a directory"));
  // A device would be read forever (a config naming /dev/zero as its
  // board file hung the calibrate-config fuzzer's reader).
  EXPECT_THAT(ErrorOf([] { ReadTextFile("/dev/zero"); }),
              HasSubstr("/dev/zero: is not a regular file"));
}

// A board side is bounded (a million corners at most), so that a typo cannot
// overflow the corner count.
TEST(BoardOptions, SquareCountsAreBounded) {
  BoardOptions b;
  b.squares_x = 1000;
  b.Check();
  b.squares_x = 1001;
  EXPECT_THAT(ErrorOf([&] { b.Check(); }),
              HasSubstr("BoardOptions::squares_x = 1001. Violated constraint: 3 <= squares_x <= 1000"));
}

}  // namespace
}  // namespace hb
