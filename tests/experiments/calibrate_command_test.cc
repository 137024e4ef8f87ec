// `handbench calibrate` end to end on corners.vnl (docs/calibration.md), its
// config errors, the corners.vnl format, and the recording failure cases.

#include "experiments/calibrate_command.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/calibration/config.h"
#include "core/rig_io.h"
#include "experiments/yaml_config.h"
#include "synthetic/calibration_scene.h"
#include "synthetic/rigs.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;
using hb::testing::ErrorOf;
using hb::testing::ReadFile;
using hb::testing::TempDir;
using hb::testing::WriteFile;

BoardObservations FlirCorners(int frames, size_t cameras, double noise_px) {
  SyntheticRig truth = MakeRig(RigPresetOptions());
  std::vector<Camera> keep(truth.rig.cameras().begin(), truth.rig.cameras().begin() + cameras);
  const Rig rig(keep);
  CalibrationSceneOptions o;
  o.frames = frames;
  o.noise_px = noise_px;
  o.seed = 7;
  const BoardOptions board;
  return ProjectBoardViews(rig, board, CalibrationBoardPoses(rig, board, truth.target_in_world, o), o);
}

std::string CornersConfig(const BoardObservations& obs, const std::string& extra = "") {
  std::ostringstream os;
  os << "board: {type: charuco, squares_x: 7, squares_y: 5, square_m: 0.11, marker_m: 0.08}\n"
     << "corners: corners.vnl\n"
     << "cameras:\n";
  for (int c = 0; c < obs.NumCameras(); ++c)
    os << "  - {name: " << obs.cameras[c] << ", image_size: [" << obs.image_sizes[c].x() << ", "
       << obs.image_sizes[c].y() << "]}\n";
  os << extra;
  return os.str();
}

// Writes 4 flir8 cameras x 60 poses as corners.vnl and a config reading it
// (with `solve`), and runs the command into dir/out.
CalibrationResult CalibrateCorners(const TempDir& dir, const std::string& solve, std::ostream& log) {
  const BoardObservations obs = FlirCorners(60, 4, 0.15);
  WriteCornersVnl(obs, dir.File("corners.vnl"));
  WriteFile(dir.File("calib.yaml"), CornersConfig(obs, "solve: " + solve + "\n"));
  return RunCalibrate(dir.File("calib.yaml"), dir.File("out"), log);
}

TEST(CornersVnl, RoundTripsTheObservations) {
  const BoardObservations obs = FlirCorners(20, 3, 0.2);
  TempDir dir;
  WriteCornersVnl(obs, dir.File("corners.vnl"));
  std::vector<std::string> globs;
  for (const std::string& c : obs.cameras) globs.push_back(CornersVnlGlob(c));
  const BoardObservations back =
      ReadCornersVnl(dir.File("corners.vnl"), obs.board, obs.cameras, globs, obs.image_sizes);
  // Frames that no camera sees are not written.
  int seen = 0, compared = 0;
  for (int f = 0; f < obs.NumFrames(); ++f) {
    bool any = false;
    for (int c = 0; c < obs.NumCameras(); ++c) any |= !obs.views[c][f].empty();
    if (!any) continue;
    ASSERT_LT(seen, back.NumFrames());
    EXPECT_EQ(back.frame_names[seen], obs.frame_names[f]);
    for (int c = 0; c < obs.NumCameras(); ++c) {
      ASSERT_EQ(back.views[c][seen].grid.size(), obs.views[c][f].grid.size());
      for (size_t k = 0; k < obs.views[c][f].grid.size(); ++k) {
        const Eigen::Vector3d& a = obs.views[c][f].grid[k];
        const Eigen::Vector3d& b = back.views[c][seen].grid[k];
        EXPECT_EQ(a.z() > 0, b.z() > 0);
        if (a.z() > 0) {
          EXPECT_LT((a - b).norm(), 1e-6);
          ++compared;
        }
      }
    }
    ++seen;
  }
  EXPECT_EQ(seen, back.NumFrames());
  EXPECT_GT(compared, 100);
}

TEST(CornersVnl, AWrongSquareCountIsAnErrorNamingBoth) {
  const BoardObservations obs = FlirCorners(10, 2, 0.2);
  TempDir dir;
  WriteCornersVnl(obs, dir.File("corners.vnl"));
  BoardOptions wrong;
  wrong.squares_x = 8;
  const std::string error = ErrorOf([&] {
    ReadCornersVnl(dir.File("corners.vnl"), wrong, obs.cameras,
                   {CornersVnlGlob(obs.cameras[0]), CornersVnlGlob(obs.cameras[1])}, obs.image_sizes);
  });
  EXPECT_NE(error.find("has 24 corner rows; the 8x5 charuco board"), std::string::npos) << error;
  EXPECT_NE(error.find("has 28"), std::string::npos) << error;
}

TEST(CalibrateCommand, WritesTheRigAndAReportFromCornersVnl) {
  TempDir dir;
  std::ostringstream log;
  const CalibrationResult r = CalibrateCorners(dir, "{world_camera: cam1}", log);
  EXPECT_NE(log.str().find("RMS reprojection error"), std::string::npos) << log.str();
  for (const std::string f : {"calibration.toml", "calibration.yml", "report.md",
                              "residual_histograms.png", "residual_fields.png", "coverage.png",
                              "uncertainty.png", "cameramodels/cam0.cameramodel"})
    EXPECT_TRUE(fs::exists(dir.File("out/" + f))) << f;
  const Rig back = ReadRig(dir.File("out/cameramodels"));
  ASSERT_EQ(back.size(), 4u);
  EXPECT_LT(back[1].cam_from_world().t().norm(), 1e-9) << "world = cam1";
  EXPECT_NEAR(back[2].intrinsics()[0], r.rig[2].intrinsics()[0], 1e-6);
  const Rig toml = ReadRig(dir.File("out/calibration.toml"));
  EXPECT_LT((toml[3].CenterInWorld() - r.rig[3].CenterInWorld()).norm(), 1e-6);
  const std::string report = ReadFile(dir.File("out/report.md"));
  EXPECT_NE(report.find("| cam3 |"), std::string::npos) << report;
  EXPECT_NE(report.find("residual_fields.png"), std::string::npos) << report;
  // Projection uncertainty: printed, in the report, and a heat map.
  ASSERT_TRUE(r.uncertainty.computed()) << r.uncertainty.skipped;
  EXPECT_NE(log.str().find("projection uncertainty (mrcal's method, 1-sigma)"), std::string::npos)
      << log.str();
  EXPECT_NE(report.find("## Projection uncertainty"), std::string::npos) << report;
  EXPECT_NE(report.find("uncertainty.png"), std::string::npos) << report;
  for (const CameraUncertainty& u : r.uncertainty.cameras) {
    EXPECT_GT(u.centre_px, 0);
    EXPECT_GE(u.worst_px, u.centre_px);
    EXPECT_EQ(u.grid_px.size(), static_cast<size_t>(u.grid_x * u.grid_y));
  }
}

TEST(CalibrateCommand, TheDiagnosticsSectionSetsTheWorkingDistanceAndTheWarning) {
  TempDir dir;
  const BoardObservations obs = FlirCorners(60, 4, 0.15);
  WriteCornersVnl(obs, dir.File("corners.vnl"));
  WriteFile(dir.File("calib.yaml"),
            CornersConfig(obs, "diagnostics: {uncertainty_distance_m: 3.5, uncertainty_grid: 8, "
                               "uncertainty_warning_px: 0.001}\n"));
  std::ostringstream log;
  const CalibrationResult r = RunCalibrate(dir.File("calib.yaml"), dir.File("out"), log);
  ASSERT_TRUE(r.uncertainty.computed());
  EXPECT_EQ(r.uncertainty.distance_m, 3.5);
  EXPECT_EQ(r.uncertainty.cameras[0].grid_x, 8);
  int warned = 0;
  for (const std::string& w : r.warnings)
    warned += w.find("projection uncertainty at the working distance (3.5 m)") != std::string::npos &&
              w.find("Record more board views") != std::string::npos;
  EXPECT_EQ(warned, 4) << log.str();
  // Off on request: no figure, the report says why.
  WriteFile(dir.File("off.yaml"), CornersConfig(obs, "diagnostics: {uncertainty: false}\n"));
  const CalibrationResult off = RunCalibrate(dir.File("off.yaml"), dir.File("off"), log);
  EXPECT_FALSE(off.uncertainty.computed());
  EXPECT_FALSE(fs::exists(dir.File("off/uncertainty.png")));
  EXPECT_NE(ReadFile(dir.File("off/report.md")).find("Not computed: not requested"), std::string::npos);
  // A bad value names the file, line and field.
  WriteFile(dir.File("bad.yaml"), CornersConfig(obs, "diagnostics: {uncertainty_distance_m: -1}\n"));
  const std::string error = ErrorOf([&] { RunCalibrate(dir.File("bad.yaml"), dir.File("bad"), log); });
  EXPECT_NE(error.find("uncertainty_distance_m"), std::string::npos) << error;
}

// anipose's board description (config.toml [calibration]) as the board.
CalibrationConfig ParseWithAniposeBoard(const TempDir& dir, const std::string& toml,
                                        const std::string& board_yaml = "{anipose_toml: config.toml}") {
  WriteFile(dir.File("config.toml"), toml);
  WriteFile(dir.File("calib.yaml"), "board: " + board_yaml +
                                        "\ncorners: corners.vnl\ncameras:\n  - {name: a, "
                                        "image_size: [640, 480]}\n");
  return ParseCalibrationConfig(LoadYamlFile(dir.File("calib.yaml")), dir.path());
}

TEST(CalibrateConfig, ReadsAniposeBoardDescriptions) {
  TempDir dir;
  // The paper's board as anipose describes it (lengths in mm).
  const BoardOptions charuco = ParseWithAniposeBoard(dir, R"([project]
name = "x"
[calibration]
board_type = "charuco"
board_size = [7, 5]
board_marker_bits = 4
board_marker_dict_number = 50
board_marker_length = 80 # mm
board_square_side_length = 110 # mm
animal_calibration = false
fisheye = false
)").board;
  EXPECT_EQ(charuco.type, "charuco");
  EXPECT_EQ(charuco.squares_x, 7);
  EXPECT_EQ(charuco.squares_y, 5);
  EXPECT_DOUBLE_EQ(charuco.square_m, 0.110);
  EXPECT_DOUBLE_EQ(charuco.marker_m, 0.080);
  EXPECT_EQ(charuco.dictionary, "DICT_4X4_50");
  // A checkerboard: anipose counts inner corners; lengths in cm by anipose_unit_m.
  const BoardOptions checker = ParseWithAniposeBoard(dir, R"([calibration]
board_type = "Checkerboard"
board_size = [7, 4]
board_square_side_length = 6.0
)", "{anipose_toml: config.toml, anipose_unit_m: 0.01}").board;
  EXPECT_EQ(checker.type, "checkerboard");
  EXPECT_EQ(checker.squares_x, 8);
  EXPECT_EQ(checker.squares_y, 5);
  EXPECT_EQ(checker.CornersX(), 7);
  EXPECT_DOUBLE_EQ(checker.square_m, 0.06);
}

TEST(CalibrateConfig, BadAniposeBoardValuesNameTheFileAndField) {
  TempDir dir;
  const std::string good_rest =
      "board_size = [7, 5]\nboard_marker_bits = 4\nboard_marker_dict_number = 50\n"
      "board_marker_length = 80\nboard_square_side_length = 110\n";
  auto error = [&](const std::string& toml, const std::string& board_yaml = "{anipose_toml: config.toml}") {
    return ErrorOf([&] { ParseWithAniposeBoard(dir, toml, board_yaml); });
  };
  std::string e = error("[calibration]\nboard_type = \"aruco\"\n" + good_rest);
  EXPECT_NE(e.find("config.toml:2: [calibration].board_type = \"aruco\""), std::string::npos) << e;
  EXPECT_NE(e.find("not ArUco grids"), std::string::npos) << e;
  e = error("[calibration]\nboard_type = \"charuco\"\nboard_size = [7]\n");
  EXPECT_NE(e.find("config.toml:3: [calibration].board_size: expected [x, y]"), std::string::npos) << e;
  e = error("[calibration]\nboard_type = \"charuco\"\nboard_size = [7, 5]\nboard_marker_bits = 3\n"
            "board_marker_dict_number = 50\nboard_marker_length = 80\nboard_square_side_length = 110\n");
  EXPECT_NE(e.find("[calibration].board_marker_bits = 3, board_marker_dict_number = 50: no OpenCV "
                   "dictionary DICT_3X3_50"), std::string::npos) << e;
  e = error("[calibration]\nboard_type = \"charuco\"\nboard_size = [7, 5]\nboard_marker_bits = 4\n"
            "board_marker_dict_number = 50\nboard_marker_length = 120\nboard_square_side_length = 110\n");
  EXPECT_NE(e.find("config.toml:6: [calibration].board_marker_length = 120: must be less than "
                   "board_square_side_length (110)"), std::string::npos) << e;
  e = error("[calibration]\nboard_type = \"checkerboard\"\nboard_size = [7, 4]\n");
  EXPECT_NE(e.find("config.toml: [calibration].board_square_side_length: missing"), std::string::npos) << e;
  e = error("[calibration]\nboard_type = \"checkerboard\"\nboard_size = [7, 4]\n"
            "board_square_side_length = \"60\"\n");
  EXPECT_NE(e.find("config.toml:4: [calibration].board_square_side_length: expected a number"),
            std::string::npos) << e;
  e = error("[calibration]\nboard_type = \"checkerboard\"\nboard_size = [7, 4]\n"
            "board_square_side_length = -60\n");
  EXPECT_NE(e.find("board_square_side_length = -60: must be > 0"), std::string::npos) << e;
  e = error("[calibration]\nboard_type = \"checkerboard\"\nboard_size = [7, 40000000000]\n");
  EXPECT_NE(e.find("[calibration].board_size[1] = 40000000000: at most 1000"), std::string::npos) << e;
  e = error("[calibration\nboard_type = 1\n");
  EXPECT_NE(e.find("config.toml:1"), std::string::npos) << e;
  EXPECT_NE(e.find("TOML syntax error"), std::string::npos) << e;
  e = error("[calibration]\nboard_type = \"charuco\"\n" + good_rest,
            "{anipose_toml: config.toml, squares_x: 7}");
  EXPECT_NE(e.find("calib.yaml:1"), std::string::npos) << e;
  EXPECT_NE(e.find("squares_x"), std::string::npos) << e;
  e = error("[calibration]\nboard_type = \"charuco\"\n" + good_rest,
            "{anipose_toml: config.toml, anipose_unit_m: 0}");
  EXPECT_NE(e.find("board.anipose_unit_m = 0: must be > 0"), std::string::npos) << e;
  e = error("", "{anipose_toml: missing.toml}");
  EXPECT_NE(e.find("missing.toml"), std::string::npos) << e;
}

TEST(CalibrateCommand, ASplinedModelOnRequest) {
  TempDir dir;
  std::ostringstream log;
  const CalibrationResult r = CalibrateCorners(
      dir, "{lens_model: \"SPLINED_STEREOGRAPHIC_order=3_Nx=12_Ny=9_fov_x_deg=80\"}", log);
  EXPECT_EQ(r.rig[0].lens().Name(), "LENSMODEL_SPLINED_STEREOGRAPHIC_order=3_Nx=12_Ny=9_fov_x_deg=80");
  EXPECT_NEAR(r.rms_px, 0.15, 0.015);  // the injected noise
  EXPECT_FALSE(fs::exists(dir.File("out/calibration.toml"))) << "toml holds OpenCV models only";
  EXPECT_NE(log.str().find("calibration.toml not written"), std::string::npos) << log.str();
  EXPECT_EQ(ReadRig(dir.File("out/cameramodels")).size(), 4u);
}

TEST(CalibrateCommand, ConfigErrorsNameTheFileAndLine) {
  TempDir dir;
  WriteFile(dir.File("a.yaml"), "board: {squares_x: 7, sqare_m: 0.1}\ncameras: [{name: a, video: a.mp4}]\n");
  std::string error = ErrorOf([&] { RunCalibrate(dir.File("a.yaml"), dir.File("out"), std::cout); });
  EXPECT_NE(error.find("a.yaml:1"), std::string::npos) << error;
  EXPECT_NE(error.find("sqare_m"), std::string::npos) << error;
  WriteFile(dir.File("b.yaml"), "cameras:\n  - {name: a}\n");
  error = ErrorOf([&] { RunCalibrate(dir.File("b.yaml"), dir.File("out"), std::cout); });
  EXPECT_NE(error.find("b.yaml:2"), std::string::npos) << error;
  EXPECT_NE(error.find("exactly one of video or images"), std::string::npos) << error;
}

TEST(CalibrateCommand, AnUnreadableVideoIsNamed) {
  TempDir dir;
  WriteFile(dir.File("a.mp4"), "not a video");
  WriteFile(dir.File("c.yaml"), "cameras:\n  - {name: a, video: a.mp4}\n  - {name: b, video: a.mp4}\n");
  const std::string error = ErrorOf([&] { RunCalibrate(dir.File("c.yaml"), dir.File("out"), std::cout); });
  EXPECT_NE(error.find("camera a: "), std::string::npos) << error;
  EXPECT_NE(error.find("a.mp4"), std::string::npos) << error;
}

TEST(CalibrateCommand, UnsynchronisedFrameCountsAreAnError) {
  TempDir dir;
  const cv::Mat grey(48, 64, CV_8UC1, cv::Scalar(128));
  fs::create_directories(dir.File("a"));
  fs::create_directories(dir.File("b"));
  for (int i = 0; i < 3; ++i) cv::imwrite(dir.File("a/" + std::to_string(i) + ".png"), grey);
  for (int i = 0; i < 2; ++i) cv::imwrite(dir.File("b/" + std::to_string(i) + ".png"), grey);
  WriteFile(dir.File("c.yaml"), "cameras:\n  - {name: a, images: a}\n  - {name: b, images: b}\n");
  const std::string error = ErrorOf([&] { RunCalibrate(dir.File("c.yaml"), dir.File("out"), std::cout); });
  EXPECT_NE(error.find("not synchronised: a has 3 frames"), std::string::npos) << error;
  EXPECT_NE(error.find("b has 2"), std::string::npos) << error;
}

}  // namespace
}  // namespace hb
