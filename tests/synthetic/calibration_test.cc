// Calibration against truth (docs/calibration.md "Tests"): true corners of a
// board moved in front of the flir8 rig, plus pixel noise, calibrated by
// core/calibration; and the failure cases.

#include "core/calibration/calibrate.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <iostream>

#include "core/calibration/diagnostics.h"
#include "core/error.h"
#include "core/random.h"
#include "synthetic/calibration_scene.h"
#include "synthetic/charuco.h"
#include "core/calibration/detect.h"
#include <chrono>
#include "synthetic/rigs.h"
#include "tests/testing.h"

namespace hb {
namespace {

struct Scene {
  SyntheticRig truth;
  BoardObservations observations;
};

Scene MakeScene(int frames, double noise_px, uint64_t seed = 1) {
  Scene s;
  s.truth = MakeRig(RigPresetOptions());
  CalibrationSceneOptions o;
  o.frames = frames;
  o.noise_px = noise_px;
  o.seed = seed;
  const BoardOptions board;  // the paper's 7x5 board, 110 mm squares
  const auto poses = CalibrationBoardPoses(s.truth.rig, board, s.truth.target_in_world, o);
  s.observations = ProjectBoardViews(s.truth.rig, board, poses, o);
  return s;
}

// Compares a calibration with the truth (camera poses relative to camera 0);
// prints the largest errors.
void ExpectMatchesTruth(const Rig& truth, const Rig& fit) {
  ASSERT_EQ(truth.size(), fit.size());
  double focal = 0, centre = 0, position = 0, rotation = 0;
  const RigidTransform truth_world_from_0 = truth[0].cam_from_world().Inverse();
  const RigidTransform fit_world_from_0 = fit[0].cam_from_world().Inverse();
  for (size_t c = 0; c < truth.size(); ++c) {
    const std::vector<double>& t = truth[c].intrinsics();
    const std::vector<double>& e = fit[c].intrinsics();
    SCOPED_TRACE(truth[c].name());
    EXPECT_NEAR(e[0] / t[0], 1, 0.002) << "fx " << e[0] << " vs " << t[0];
    EXPECT_NEAR(e[1] / t[1], 1, 0.002) << "fy " << e[1] << " vs " << t[1];
    EXPECT_NEAR(e[2], t[2], 2.0) << "cx";
    EXPECT_NEAR(e[3], t[3], 2.0) << "cy";
    const RigidTransform t_c_from_0 = truth[c].cam_from_world() * truth_world_from_0;
    const RigidTransform e_c_from_0 = fit[c].cam_from_world() * fit_world_from_0;
    const Eigen::Vector3d t_pos = t_c_from_0.Inverse().t();
    const Eigen::Vector3d e_pos = e_c_from_0.Inverse().t();
    EXPECT_LT((t_pos - e_pos).norm(), 0.002) << "position " << e_pos.transpose() << " vs "
                                             << t_pos.transpose();
    const double angle_deg =
        Eigen::AngleAxisd(t_c_from_0.R().transpose() * e_c_from_0.R()).angle() * 180 / M_PI;
    EXPECT_LT(angle_deg, 0.1) << "rotation";
    focal = std::max({focal, std::abs(e[0] / t[0] - 1), std::abs(e[1] / t[1] - 1)});
    centre = std::max({centre, std::abs(e[2] - t[2]), std::abs(e[3] - t[3])});
    position = std::max(position, (t_pos - e_pos).norm());
    rotation = std::max(rotation, angle_deg);
  }
  std::cout << "worst of " << truth.size() << " cameras: focal " << 100 * focal << "%, principal point "
            << centre << " px, position " << 1000 * position << " mm, rotation " << rotation
            << " deg\n";
}

TEST(Calibrate, TrueCornersWithNoiseRecoverTheFlir8Rig) {
  const double noise = 0.15;
  const Scene s = MakeScene(150, noise);
  CalibrationOptions options;
  const CalibrationResult r = Calibrate(s.observations, options);
  ExpectMatchesTruth(s.truth.rig, r.rig);
  // mrcal's RMS is over the 2D error norm: about sqrt(2) * sigma, a bit less
  // for the fitted degrees of freedom.
  EXPECT_NEAR(r.rms_px, noise, 0.1 * noise) << r.rms_px;
  for (const CameraFit& f : r.cameras) {
    EXPECT_GT(f.views, 5) << f.name;
    EXPECT_LT(f.rms_px, 2 * noise) << f.name;
  }
  const std::string report = CalibrationReportMarkdown(s.observations, r);
  EXPECT_NE(report.find("| cam"), std::string::npos) << report;
}

// Rendered ChArUco images (distortion, blur, pixel noise) through an 8-camera
// ring, corners detected by OpenCV, then calibrated: the whole chain.
TEST(Calibrate, RenderedCharucoImagesRecoverAnEightCameraRing) {
  RigPresetOptions ro;
  ro.preset = "ring";
  ro.width = 800;
  ro.height = 600;
  ro.focal_px = 560;
  ro.radius_m = 1.4;
  ro.height_m = 1.2;
  ro.lens_model = "OPENCV8";
  const SyntheticRig truth = MakeRig(ro);
  CharucoBoardOptions bo;
  bo.pixels_per_square = 60;
  const CharucoBoard charuco(bo);
  const BoardOptions board = bo.board;
  CalibrationSceneOptions so;
  so.frames = 40;
  so.spread_m = 0.2;
  so.seed = 3;
  // Board poses in our frame; the renderer's board frame is OpenCV's, one square off.
  const std::vector<RigidTransform> poses =
      CalibrationBoardPoses(truth.rig, board, truth.target_in_world, so);
  const RigidTransform ours_from_opencv(Eigen::Vector3d::Zero(),
                                        Eigen::Vector3d(-bo.board.square_m, -bo.board.square_m, 0));
  CharucoRenderOptions render;
  render.supersample = 2;
  render.ray_grid_px = 4;
  render.blur_sigma_px = 0.7;
  render.noise_sigma = 2.0;
  const BoardDetector detector(board);
  // True views give the names and sizes, and say which cameras see the board
  // at all (only those are rendered, to keep the test fast).
  BoardObservations obs = ProjectBoardViews(truth.rig, board, poses, so);
  const auto start = std::chrono::steady_clock::now();
  int rendered = 0;
  for (size_t f = 0; f < poses.size(); ++f)
    for (size_t c = 0; c < truth.rig.size(); ++c) {
      if (obs.views[c][f].empty()) continue;
      ++rendered;
      render.seed = f * 100 + c;
      const CharucoView view = charuco.Render(truth.rig[c], poses[f] * ours_from_opencv, render);
      obs.views[c][f] = detector.Detect(view.image, 8);
    }
  std::cout << "rendered and detected " << rendered << " views in "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
            << " s\n";
  const CalibrationResult r = Calibrate(obs, CalibrationOptions());
  ExpectMatchesTruth(truth.rig, r.rig);
  std::cout << "RMS " << r.rms_px << " px, " << r.outliers << " outliers\n";
  EXPECT_LT(r.rms_px, 0.3);
}

TEST(Calibrate, WorldFrameFromAChosenCamera) {
  const Scene s = MakeScene(60, 0.2);
  CalibrationOptions options;
  options.world_camera = s.observations.cameras[3];
  const CalibrationResult r = Calibrate(s.observations, options);
  const RigidTransform c3 = r.rig[3].cam_from_world();
  EXPECT_LT(c3.t().norm(), 1e-9);
  EXPECT_LT(c3.r().norm(), 1e-9);
}

TEST(Calibrate, ACameraThatNeverSeesTheBoardIsNamed) {
  Scene s = MakeScene(40, 0.2);
  for (BoardView& v : s.observations.views[5]) v.grid.clear();
  const std::string error = hb::testing::ErrorOf([&] { Calibrate(s.observations, CalibrationOptions()); });
  EXPECT_NE(error.find("camera " + s.observations.cameras[5] + " sees the"), std::string::npos)
      << error;
  EXPECT_NE(error.find("0 usable view"), std::string::npos) << error;
}

TEST(Calibrate, TooFewViewsIsAnError) {
  const Scene s = MakeScene(6, 0.2);
  CalibrationOptions options;
  options.min_views = 5;
  const std::string error = hb::testing::ErrorOf([&] { Calibrate(s.observations, options); });
  EXPECT_NE(error.find("at least 5 are needed"), std::string::npos) << error;
}

TEST(Calibrate, ADisconnectedCameraGraphNamesTheCamerasCutOff) {
  Scene s = MakeScene(80, 0.2);
  // Camera 7 keeps only the frames no other camera sees... make them disjoint:
  // drop camera 7's views wherever another camera sees the board.
  BoardObservations& o = s.observations;
  for (int f = 0; f < o.NumFrames(); ++f) {
    bool others = false;
    for (int c = 0; c < 7; ++c) others |= !o.views[c][f].empty();
    if (others) o.views[7][f].grid.clear();
  }
  // Give camera 7 views of its own (copies of frames only it sees, if too few, of camera 6's).
  for (int f = 0; f < o.NumFrames(); ++f)
    if (!o.views[6][f].empty()) {
      o.frame_names.push_back("extra" + o.frame_names[f]);
      for (int c = 0; c < 8; ++c) o.views[c].push_back(c == 7 ? o.views[6][f] : BoardView{});
    }
  o.image_sizes[7] = o.image_sizes[6];
  const std::string error = hb::testing::ErrorOf([&] { Calibrate(o, CalibrationOptions()); });
  EXPECT_NE(error.find("not connected: camera(s) " + o.cameras[7] + " never see"),
            std::string::npos)
      << error;
}

}  // namespace
}  // namespace hb

namespace hb {
namespace {

// mrcal's projection uncertainty (core/calibration/uncertainty.h) against the
// spread it predicts: the same true corners re-solved with fresh noise, each
// solution's projection of one camera-frame point (mapped through the
// solution's own board poses, mrcal's "mean frames" reference) collected, and
// the worst-direction standard deviation of those projections compared with
// the prediction. 3 flir8 cameras, 30 board poses, 0.3 px noise, 60 solves:
// the sample standard deviation is uncertain by about 1/sqrt(2 * 60) = 9%, so
// the test allows 30%. Also: the prediction is linear in the noise.
TEST(Calibrate, ProjectionUncertaintyPredictsTheSpreadOfResolvedCalibrations) {
  const SyntheticRig full = MakeRig(RigPresetOptions());
  const Rig rig(std::vector<Camera>(full.rig.cameras().begin(), full.rig.cameras().begin() + 3));
  CalibrationSceneOptions o;
  o.frames = 30;
  o.noise_px = 0;
  o.seed = 21;
  const BoardOptions board;
  const BoardObservations truth =
      ProjectBoardViews(rig, board, CalibrationBoardPoses(rig, board, full.target_in_world, o), o);
  CalibrationOptions options;
  options.outlier_rejection = false;  // the same corners in every solve
  const double noise_px = 0.3;
  auto noisy = [&](uint64_t seed, double scale) {
    BoardObservations obs = truth;
    Rng rng(seed);
    for (auto& views : obs.views)
      for (BoardView& v : views)
        for (Eigen::Vector3d& q : v.grid)
          if (q.z() > 0) q.head<2>() += scale * noise_px * Eigen::Vector2d(rng.Normal(), rng.Normal());
    return obs;
  };
  const CalibrationResult base = Calibrate(noisy(1, 1.0), options);
  ASSERT_TRUE(base.uncertainty.computed()) << base.uncertainty.skipped;
  EXPECT_NEAR(base.uncertainty.observed_sigma_px, noise_px, 0.1 * noise_px);
  const double d = base.uncertainty.distance_m;
  EXPECT_GT(d, 0.5);
  EXPECT_LT(d, 5.0);

  // Linear in the noise: the same draws scaled by 2 double the prediction.
  const CalibrationResult twice = Calibrate(noisy(1, 2.0), options);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(twice.uncertainty.cameras[c].centre_px / base.uncertainty.cameras[c].centre_px, 2.0,
                0.04);

  // Query points: camera 1 (not mrcal's reference) at its centre and towards a corner.
  const int cam = 1;
  const std::vector<Eigen::Vector2d> pixels = {{1023.5, 767.5}, {400, 300}};
  std::vector<Eigen::Vector3d> p_frames_sets[2];
  std::vector<int> used;
  for (int f = 0; f < truth.NumFrames(); ++f)
    if (base.world_from_board[f]) used.push_back(f);
  // p in camera `cam` of the base solution -> each used board frame (fixed).
  for (size_t k = 0; k < pixels.size(); ++k) {
    const Camera& c = base.rig[cam];
    const Eigen::Vector3d p_world = c.cam_from_world().Inverse() * (c.Unproject(pixels[k]).normalized() * d);
    for (int f : used) p_frames_sets[k].push_back(base.world_from_board[f]->Inverse() * p_world);
  }
  std::vector<std::vector<Eigen::Vector2d>> q(pixels.size());
  DiagnosticsOptions no_uncertainty;
  no_uncertainty.uncertainty = false;
  for (int s = 0; s < 60; ++s) {
    const CalibrationResult r = Calibrate(noisy(100 + s, 1.0), options, no_uncertainty);
    ASSERT_EQ(r.outliers, 0);
    for (size_t k = 0; k < pixels.size(); ++k) {
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (size_t i = 0; i < used.size(); ++i) {
        ASSERT_TRUE(r.world_from_board[used[i]]);
        mean += *r.world_from_board[used[i]] * p_frames_sets[k][i];
      }
      q[k].push_back(r.rig[cam].Project(mean / used.size()));
    }
  }
  for (size_t k = 0; k < pixels.size(); ++k) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& v : q[k]) mean += v;
    mean /= q[k].size();
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const Eigen::Vector2d& v : q[k]) cov += (v - mean) * (v - mean).transpose();
    cov /= q[k].size() - 1;
    // The prediction for the solve's own noise estimate, scaled to the injected noise.
    const double predicted = base.uncertainty.WorstDirectionStdevPx(cam, pixels[k], d) * noise_px /
                             base.uncertainty.observed_sigma_px;
    const double measured = WorstDirectionStdev(cov);
    std::cout << "pixel (" << pixels[k].transpose() << ") at " << d << " m: predicted "
              << predicted << " px, Monte Carlo " << measured << " px (60 solves)\n";
    EXPECT_NEAR(measured / predicted, 1.0, 0.3);
  }
}

}  // namespace
}  // namespace hb
