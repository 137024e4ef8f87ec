// Board detection from recordings (docs/calibration.md "Pipeline"): a video
// and an image folder of rendered ChArUco views, frame subsampling and the
// progress bar.

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "core/calibration/detect.h"
#include "synthetic/calibration_scene.h"
#include "synthetic/charuco.h"
#include "synthetic/rigs.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;

TEST(DetectInRecordings, AVideoAndAnImageFolderWithSubsampling) {
  RigPresetOptions ro;
  ro.preset = "ring";
  ro.num_cameras = 2;
  ro.width = 480;
  ro.height = 360;
  ro.focal_px = 420;
  ro.radius_m = 1.2;
  ro.height_m = 1.0;
  const SyntheticRig rig = MakeRig(ro);
  CharucoBoardOptions bo;
  bo.pixels_per_square = 40;
  const CharucoBoard charuco(bo);
  CalibrationSceneOptions so;
  so.frames = 6;
  so.spread_m = 0.05;
  so.max_tilt_deg = 10;
  so.seed = 1;  // the board faces each camera in some of frames 0, 2, 4
  const auto poses = CalibrationBoardPoses(rig.rig, bo.board, rig.target_in_world, so);
  const RigidTransform ours_from_opencv(Eigen::Vector3d::Zero(), Eigen::Vector3d(-0.11, -0.11, 0));
  hb::testing::TempDir dir;
  fs::create_directories(dir.File("cam1"));
  cv::VideoWriter video(dir.File("cam0.avi"), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10,
                        cv::Size(ro.width, ro.height), false);
  ASSERT_TRUE(video.isOpened());
  CharucoRenderOptions render;
  render.supersample = 2;
  for (size_t f = 0; f < poses.size(); ++f) {
    video.write(charuco.Render(rig.rig[0], poses[f] * ours_from_opencv, render).image);
    char name[32];
    std::snprintf(name, sizeof(name), "cam1/%03zu.png", f);
    cv::imwrite(dir.File(name), charuco.Render(rig.rig[1], poses[f] * ours_from_opencv, render).image);
  }
  video.release();
  DetectionOptions options;
  options.every_nth_frame = 2;
  std::ostringstream log;
  const BoardObservations obs = DetectInRecordings(
      bo.board, {{"cam0", dir.File("cam0.avi")}, {"cam1", dir.File("cam1")}}, options, &log);
  EXPECT_EQ(obs.frame_names, (std::vector<std::string>{"000000", "000002", "000004"}));
  EXPECT_EQ(obs.image_sizes[0], Eigen::Vector2i(ro.width, ro.height));
  // Detected wherever the true corners say the camera sees the board.
  const BoardObservations truth = ProjectBoardViews(rig.rig, bo.board, poses, so);
  int seen[2] = {0, 0};
  for (int c = 0; c < 2; ++c)
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(obs.views[c][i].empty(), truth.views[c][2 * i].empty()) << c << " " << i;
      seen[c] += !obs.views[c][i].empty();
    }
  EXPECT_GT(seen[0], 0) << "no detection from the video";
  EXPECT_GT(seen[1], 0) << "no detection from the image folder";
  EXPECT_NE(log.str().find("detecting ["), std::string::npos) << log.str();
  EXPECT_NE(log.str().find("3/3"), std::string::npos) << log.str();
}

}  // namespace
}  // namespace hb
