// libFuzzer target: mrcal's corners.vnl (the calibration's corner cache), for
// a 3x3-square checkerboard (2x2 inner corners) seen by cameras "a" and "b".
#include "core/calibration/board.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const hb::BoardOptions board = [] {
    hb::BoardOptions b;
    b.type = "checkerboard";
    b.squares_x = 3;
    b.squares_y = 3;
    b.square_m = 0.05;
    return b;
  }();
  const std::string path = hb::fuzz::WriteInput(data, size, "corners.vnl");
  return hb::fuzz::ExpectOnlyHbErrors([&] {
    hb::ReadCornersVnl(path, board, {"a", "b"}, {hb::CornersVnlGlob("a"), hb::CornersVnlGlob("b")},
                       {{640, 480}, {640, 480}});
  });
}
