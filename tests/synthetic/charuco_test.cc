#include "synthetic/charuco.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/core/utility.hpp>

#include <cstdint>
#include <cstdio>

#include "core/error.h"
#include "synthetic/rigs.h"

namespace hb {
namespace {

// A 640x480 camera with strong barrel distortion (about 20 px at the corners).
Camera DistortedCamera(const RigidTransform& cam_from_world = RigidTransform()) {
  return Camera("dist", 640, 480, LensModel::FromName("OPENCV8"),
                {500, 502, 322.4, 236.9, -0.28, 0.09, 0.0008, -0.0006, -0.012, 0, 0, 0},
                cam_from_world);
}

Camera PinholeCamera() {
  return Camera("pin", 640, 480, LensModel::FromName("PINHOLE"), {500, 500, 319.5, 239.5},
                RigidTransform());
}

// world_from_board for a board whose centre is at `center` (world), rotated
// by the angles (radians) about world x, then y, then z from the pose where
// the board axes are the world's (printed face towards -z).
RigidTransform BoardPose(const CharucoBoard& board, const Eigen::Vector3d& center, double rx,
                         double ry, double rz) {
  const CharucoBoardOptions& o = board.options();
  const Eigen::Vector3d board_center(o.board.squares_x * o.board.square_m / 2,
                                     o.board.squares_y * o.board.square_m / 2, 0);
  const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(rz, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  return RigidTransform::FromRotationMatrix(rotation, center) *
         RigidTransform(Eigen::Vector3d::Zero(), -board_center);
}

TEST(CharucoBoard, TextureMatchesOpenCvBoardFrame) {
  const CharucoBoard board;
  const CharucoBoardOptions& o = board.options();
  EXPECT_EQ(board.corners_in_board().size(), 24u);  // (7-1) x (5-1)
  const int margin = static_cast<int>(std::lround(o.margin_m * o.pixels_per_square / o.board.square_m));
  EXPECT_EQ(board.texture().cols, 7 * 120 + 2 * margin);
  EXPECT_EQ(board.texture().rows, 5 * 120 + 2 * margin);
  // The top-left square is black, the margin white.
  EXPECT_EQ(board.texture().at<uint8_t>(margin + 5, margin + 5), 0);
  EXPECT_EQ(board.texture().at<uint8_t>(margin / 2, margin / 2), 255);
  // OpenCV finds the corners of the flat texture where TextureFromBoard puts them.
  const CharucoDetection detection = board.Detect(board.texture());
  ASSERT_EQ(detection.corner_ids.size(), 24u);
  for (size_t i = 0; i < detection.corner_ids.size(); ++i) {
    const Eigen::Vector3d& p = board.corners_in_board()[detection.corner_ids[i]];
    // Tolerance: cornerSubPix on a sharp binary image (measured about 0.01 px).
    EXPECT_LT((detection.corners_px[i] - board.TextureFromBoard(p.head<2>())).norm(), 0.1)
        << "corner " << detection.corner_ids[i] << " diff "
        << (detection.corners_px[i] - board.TextureFromBoard(p.head<2>())).transpose();
  }
  // And the markers: this checks the frame (a flipped y would be off by
  // hundreds of pixels). Tolerance: unrefined marker corners come from the
  // contour through boundary pixel centres, 1-1.6 px inside the true corner.
  const std::vector<int> ids = board.adapter().MarkerIds();
  const auto corners = board.adapter().MarkerCorners();
  ASSERT_EQ(detection.marker_ids.size(), ids.size());
  for (size_t m = 0; m < detection.marker_ids.size(); ++m) {
    const size_t index = std::find(ids.begin(), ids.end(), detection.marker_ids[m]) - ids.begin();
    ASSERT_LT(index, ids.size());
    for (int c = 0; c < 4; ++c)
      EXPECT_LT((detection.marker_corners_px[m][c] -
                 board.TextureFromBoard(corners[index][c].head<2>())).norm(), 2.0);
  }
}

struct PoseCase {
  Eigen::Vector3d center;
  double rx, ry, rz;
};

const std::vector<PoseCase>& Poses() {
  static const std::vector<PoseCase> kPoses = {
      {{0, 0, 1.3}, 0, 0, 0},
      {{0.1, -0.05, 1.2}, 0.6, -0.2, 0.3},
      {{-0.15, 0.1, 1.5}, -0.3, 0.7, -0.5},
      // Near a corner of the image, where the distortion is strongest.
      {{0.35, 0.25, 1.4}, 0.2, 0.3, 0.1},
  };
  return kPoses;
}

TEST(CharucoRender, DistortedCameraDetectionMatchesTruth) {
  const CharucoBoard board;
  const Camera camera = DistortedCamera();
  const Camera pinhole("p", 640, 480, LensModel::FromName("PINHOLE"),
                       {500, 502, 322.4, 236.9}, RigidTransform());
  double worst_lens_effect = 0;
  for (size_t k = 0; k < Poses().size(); ++k) {
    const PoseCase& pose = Poses()[k];
    const RigidTransform world_from_board =
        BoardPose(board, pose.center, pose.rx, pose.ry, pose.rz);
    CharucoRenderOptions options;
    options.seed = k;
    const CharucoView view = board.Render(camera, world_from_board, options);
    ASSERT_EQ(view.image.type(), CV_8UC1);
    ASSERT_GE(view.corner_ids.size(), 8u) << "pose " << k;
    for (size_t i = 0; i < view.corner_ids.size(); ++i)
      worst_lens_effect = std::max(
          worst_lens_effect,
          (view.corners_px[i] -
           pinhole.Project(world_from_board * board.corners_in_board()[view.corner_ids[i]]))
              .norm());

    const CharucoDetection detection = board.Detect(view.image);
    double rms = 0;
    const std::vector<double> errors = CornerErrors(detection, view, &rms);
    // Every detected corner is a true visible one, and most visible ones are found.
    EXPECT_EQ(errors.size(), detection.corner_ids.size()) << "pose " << k;
    EXPECT_GE(errors.size(), view.corner_ids.size() * 8 / 10) << "pose " << k;
    // Tolerance: blur 0.7 px and noise 2/255 through cornerSubPix (measured RMS
    // 0.04-0.08 px).
    EXPECT_LT(rms, 0.2) << "pose " << k;
    for (double e : errors) EXPECT_LT(e, 0.5) << "pose " << k;
    std::printf("pose %zu: %zu/%zu corners, RMS %.3f px\n", k, errors.size(),
                view.corner_ids.size(), rms);
  }
  // The lens matters: ignoring it would move corners by many pixels.
  EXPECT_GT(worst_lens_effect, 8);
}

TEST(CharucoRender, PinholeNoiseFreeDetectionIsTight) {
  const CharucoBoard board;
  CharucoRenderOptions options;
  options.noise_sigma = 0;
  options.blur_sigma_px = 0.5;
  const CharucoView view = board.Render(
      PinholeCamera(), BoardPose(board, {0.02, 0.01, 1.25}, 0.4, 0.3, 0.2), options);
  ASSERT_EQ(view.corner_ids.size(), 24u);
  double rms = 0;
  const std::vector<double> errors = CornerErrors(board.Detect(view.image), view, &rms);
  EXPECT_EQ(errors.size(), 24u);
  // Tolerance: the remaining error is cornerSubPix's on an antialiased image.
  EXPECT_LT(rms, 0.15);
}

TEST(CharucoRender, WorldPoseThroughRigCamera) {
  // Same image whether the board pose is given in a world frame seen by a
  // posed camera or directly in the camera frame.
  const CharucoBoard board;
  const RigidTransform cam_from_world =
      LookAt(Eigen::Vector3d(1.5, -1.0, 1.2), Eigen::Vector3d(0.2, 0.1, 0.8), 0.1);
  const RigidTransform cam_from_board = BoardPose(board, {0.05, 0, 1.3}, 0.3, -0.2, 0.1);
  CharucoRenderOptions options;
  options.noise_sigma = 0;
  const CharucoView in_world = board.Render(DistortedCamera(cam_from_world),
                                            cam_from_world.Inverse() * cam_from_board, options);
  const CharucoView in_camera = board.Render(DistortedCamera(), cam_from_board, options);
  ASSERT_EQ(in_world.corner_ids, in_camera.corner_ids);
  for (size_t i = 0; i < in_world.corners_px.size(); ++i)
    EXPECT_LT((in_world.corners_px[i] - in_camera.corners_px[i]).norm(), 1e-9);
  // Tolerance: rounding of the composed transforms can flip a grey level.
  EXPECT_LE(cv::norm(in_world.image, in_camera.image, cv::NORM_INF), 1);
}

TEST(CharucoRender, TruthKeepsOnlyCornersInsideTheImage) {
  const CharucoBoard board;
  const Camera camera = DistortedCamera();
  // The board hangs off the right edge of the image.
  const CharucoView view = board.Render(camera, BoardPose(board, {0.75, 0, 1.2}, 0, 0.2, 0));
  EXPECT_GT(view.corner_ids.size(), 0u);
  EXPECT_LT(view.corner_ids.size(), 24u);
  for (const Eigen::Vector2d& p : view.corners_px) EXPECT_TRUE(camera.InImage(p));
  const CharucoDetection detection = board.Detect(view.image);
  const std::vector<double> errors = CornerErrors(detection, view);
  EXPECT_EQ(errors.size(), detection.corner_ids.size());
}

TEST(CharucoRender, BoardSeenFromBehindIsNotDrawn) {
  const CharucoBoard board;
  CharucoRenderOptions options;
  options.noise_sigma = 0;
  const CharucoView view =
      board.Render(PinholeCamera(), BoardPose(board, {0, 0, 1.3}, 2.6, 0, 0), options);
  EXPECT_TRUE(view.corner_ids.empty());
  double lo, hi;
  cv::minMaxLoc(view.image, &lo, &hi);
  EXPECT_EQ(lo, options.background);
  EXPECT_EQ(hi, options.background);
}

TEST(CharucoRender, DeterministicInSeedAndThreads) {
  const CharucoBoard board;
  const RigidTransform pose = BoardPose(board, {0, 0, 1.3}, 0.3, 0.2, 0);
  CharucoRenderOptions options;
  options.seed = 11;
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const cv::Mat a = board.Render(DistortedCamera(), pose, options).image;
  cv::setNumThreads(2);
  const cv::Mat b = board.Render(DistortedCamera(), pose, options).image;
  cv::setNumThreads(threads);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0);
  options.seed = 12;
  const cv::Mat c = board.Render(DistortedCamera(), pose, options).image;
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0);
  // Noise of the requested size: the two seeds differ by sqrt(2) sigma per pixel.
  cv::Mat diff;
  cv::subtract(a, c, diff, cv::noArray(), CV_32F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(diff, mean, stddev);
  // Tolerance: rounding to grey levels and clipping add a little.
  EXPECT_NEAR(stddev[0], std::sqrt(2.0) * options.noise_sigma, 0.2);
}

// FNV-1a of an 8-bit image's pixels, row by row.
uint64_t Fnv1a(const cv::Mat& image) {
  uint64_t h = 1469598103934665603ull;
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.cols * static_cast<int>(image.elemSize()); ++c)
      h = (h ^ image.ptr<uint8_t>(r)[c]) * 1099511628211ull;
  return h;
}

// The texture and a rendered view are bit-identical to those of the renderer
// before the board description was shared with core/calibration (BoardOptions
// inside CharucoBoardOptions, 2026-12-22): the checksums were printed by this
// test on the code before the change, on this machine (x86-64, OpenCV 4.6).
TEST(CharucoRender, BitIdenticalToTheRecordedRender) {
  const CharucoBoard board;
  CharucoRenderOptions options;
  options.seed = 3;
  const cv::Mat image =
      board.Render(DistortedCamera(), BoardPose(board, {0.05, -0.02, 1.2}, 0.4, -0.3, 0.1), options)
          .image;
  std::printf("texture %dx%d fnv1a %llu, render fnv1a %llu\n", board.texture().cols,
              board.texture().rows, static_cast<unsigned long long>(Fnv1a(board.texture())),
              static_cast<unsigned long long>(Fnv1a(image)));
  EXPECT_EQ(Fnv1a(board.texture()), 8060776411891663824ull);
  EXPECT_EQ(Fnv1a(image), 13536061473436989601ull);
}

TEST(CharucoBoardOptions, RejectsMarkerLargerThanSquare) {
  CharucoBoardOptions options;
  options.board.marker_m = 0.12;
  try {
    CharucoBoard board(options);
    FAIL() << "expected hb::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("BoardOptions::marker_m = 0.12. Violated "
                                         "constraint: marker_m < square_m"),
              std::string::npos)
        << e.what();
  }
}

TEST(CharucoBoardOptions, RejectsUnknownDictionary) {
  CharucoBoardOptions options;
  options.board.dictionary = "DICT_4X4_5O";
  try {
    CharucoBoard board(options);
    FAIL() << "expected hb::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("DICT_4X4_5O"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("DICT_4X4_50"), std::string::npos) << e.what();
  }
}

TEST(CharucoBoardAdapter, RejectsDictionaryTooSmallForBoard) {
  try {
    CharucoBoardAdapter adapter(12, 10, 0.05, 0.04, "DICT_4X4_50");
    FAIL() << "expected hb::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("need 60 markers; dictionary DICT_4X4_50 has 50"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace hb
