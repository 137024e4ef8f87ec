// Real images no one here made (docs/calibration.md "Real data"): the Pose2Sim
// demo's intrinsics images (7 checkerboard views per camera, 4x7 inner
// corners, 60 mm squares), calibrated per camera and compared with the
// Qualisys calibration shipped beside them. Skips without ../shared.

#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>

#include "core/calibration/calibrate.h"
#include "core/calibration/detect.h"
#include "core/rig_io.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;

TEST(CalibratePose2Sim, IntrinsicsAgreeWithTheQualisysCalibration) {
  const std::string shared = hb::testing::SharedDataDir();
  const fs::path dir = fs::path(shared) / "pose2sim_demo/calibration";
  if (shared.empty() || !fs::exists(dir / "Calib_qualisys.toml"))
    GTEST_SKIP() << "no ../shared/data/pose2sim_demo/calibration";
  const Rig qualisys = ReadRig((dir / "Calib_qualisys.toml").string());
  BoardOptions board;
  board.type = "checkerboard";
  board.squares_x = 5;  // 4 inner corners
  board.squares_y = 8;  // 7 inner corners
  board.square_m = 0.060;
  CalibrationOptions options;
  options.lens_model = "OPENCV4";  // 7 views: the model Qualisys reports
  DetectionOptions detection;
  detection.progress = false;
  for (int i = 1; i <= 4; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "cam%02d", i);
    const fs::path images = dir / "intrinsics" / (std::string("int_") + name + "_img");
    const BoardObservations obs =
        DetectInRecordings(board, {{name, images.string()}}, detection, nullptr);
    const CalibrationResult r = Calibrate(obs, options);
    const std::vector<double>& ours = r.rig[0].intrinsics();
    const std::vector<double>& theirs = qualisys[i - 1].intrinsics();
    std::printf("%s: %d views, RMS %.3f px, fx %.1f (Qualisys %.1f, %+.2f%%), fy %.1f (%.1f), "
                "cx %.1f (%.1f), cy %.1f (%.1f)\n",
                name, r.cameras[0].views, r.rms_px, ours[0], theirs[0],
                100 * (ours[0] / theirs[0] - 1), ours[1], theirs[1], ours[2], theirs[2], ours[3],
                theirs[3]);
    SCOPED_TRACE(name);
    EXPECT_GE(r.cameras[0].views, 6);  // OpenCV finds the board in 6 or 7 of the 7 images
    EXPECT_LT(r.rms_px, 0.5);
    EXPECT_NEAR(ours[0] / theirs[0], 1, 0.01);
    EXPECT_NEAR(ours[1] / theirs[1], 1, 0.01);
    EXPECT_NEAR(ours[2], theirs[2], 60);
    EXPECT_NEAR(ours[3], theirs[3], 60);
  }
}

}  // namespace
}  // namespace hb
