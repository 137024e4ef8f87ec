#include "experiments/export_command.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "core/error.h"
#include "experiments/trc.h"
#include "results/hdf5_store.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::ErrorOf;

constexpr int kFrames = 6;
constexpr double kFps = 30;

Rig OneCameraRig() {
  return Rig({Camera("cam_a", 640, 480, LensModel::FromName("PINHOLE"), {500, 500, 319.5, 239.5},
                     RigidTransform({0, 0, 0}, {0, 0, 2}))});
}

// A results file with one synthetic trial (3 keypoints), ground truth, one
// detector and two methods: a triangulation (no coordinates) and a model fit
// with a hinge, a slide, a ball joint's rotation-vector component and an
// unobserved hinge.
std::string WriteResults(const std::string& path) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  Trial t;
  t.id = "s01_reach_1";
  t.subject = "s01";
  t.task = "reach";
  t.rig = OneCameraRig();
  t.keypoints = KeypointSet::FromNames("three", {"wrist", "index_mcp", "index_tip"},
                                       {{"wrist", "index_mcp"}, {"index_mcp", "index_tip"}});
  Observations2D obs(kFrames, 1, t.keypoints, kFps);
  for (int f = 0; f < kFrames; ++f)
    for (int j = 0; j < 3; ++j) obs.Set(f, 0, j, 300 + 10 * u(rng), 200 + 10 * u(rng), 0.9);
  t.observations["det_a"] = obs;
  GroundTruth gt;
  gt.keypoints_in_world = Points3D(kFrames, 3);
  for (double& x : gt.keypoints_in_world.mutable_data()) x = 0.3 * u(rng);
  gt.joint_names = {"elbow_flexion", "wrist_slide", "shoulder_rx"};
  gt.joint_kinds = {CoordinateKind::kHinge, CoordinateKind::kSlide, CoordinateKind::kBallRotation};
  gt.joint_angles.resize(kFrames * 3);
  for (double& x : gt.joint_angles) x = u(rng);
  gt.scale_group_names = {"hand"};
  gt.scales = {1};
  gt.marker_offsets_m.assign(9, 0);
  gt.occluded.assign(kFrames * 3, 0);
  t.ground_truth = gt;

  Reconstruction tri;
  tri.keypoints_in_world = Points3D(kFrames, 3);
  for (double& x : tri.keypoints_in_world.mutable_data()) x = 0.3 * u(rng);
  tri.point_status.assign(kFrames * 3, PointStatus::kValid);
  tri.keypoints_in_world.at(2, 1).setConstant(NAN);
  tri.point_status[2 * 3 + 1] = PointStatus::kTooFewViews;

  Reconstruction fit = tri;
  fit.keypoints_in_world.at(2, 1) = Eigen::Vector3d(0.1, 0.2, 0.3);
  fit.point_status[2 * 3 + 1] = PointStatus::kValid;
  fit.point_confidence.assign(kFrames * 3, 0.5);
  fit.joint_names = {"elbow_flexion", "wrist_slide", "shoulder_rx", "thumb_dip_flexion"};
  fit.joint_kinds = {CoordinateKind::kHinge, CoordinateKind::kSlide, CoordinateKind::kBallRotation,
                     CoordinateKind::kHinge};
  fit.joint_determinacy = {Determinacy::kDetermined, Determinacy::kWeak, Determinacy::kDetermined,
                           Determinacy::kUnobserved};
  fit.joint_angles.resize(kFrames * 4);
  for (double& x : fit.joint_angles) x = u(rng);
  fit.joint_angles[3 * 4 + 0] = NAN;  // a frame the fit left out

  ResultFile f = ResultFile::Create(path);
  f.WriteMeta({"seed: 1\n", 1, "test", {}, "results"});
  f.WriteRig(t.rig);
  f.WriteTrial(t);
  f.WriteReconstruction(t.id, "det_a", "dlt", tri);
  f.WriteReconstruction(t.id, "det_a", "end_to_end", fit);
  return path;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

std::vector<std::string> Split(const std::string& line, char sep) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, sep)) cells.push_back(cell);
  if (!line.empty() && line.back() == sep) cells.push_back("");
  return cells;
}

class Export : public ::testing::Test {
 protected:
  void SetUp() override { results_ = WriteResults(dir_.File("results.h5")); }
  std::string Run(const ExportOptions& options = {}) {
    std::ostringstream log;
    ExportResults(results_, dir_.File("out"), options, log);
    return log.str();
  }
  std::string Out(const std::string& rel) { return dir_.File("out/" + rel); }
  testing::TempDir dir_;
  std::string results_;
};

// The TRC reader that exists reads the writer's output back: the header
// (rate, units, names), frame numbers from 1, times, and the points through
// OpenSim's axes (Pose2SimTrcToWorld undoes them); a missing point stays
// missing.
TEST_F(Export, TrcRoundTripsThroughTheReaderInOpenSimAxes) {
  Run();
  const ResultFile f = ResultFile::Open(results_);
  const Reconstruction tri = f.ReadReconstruction("s01_reach_1", "det_a", "dlt");
  const TrcData trc = ReadTrc(Out("s01_reach_1/det_a/dlt.trc"));
  EXPECT_DOUBLE_EQ(trc.data_rate_hz, kFps);
  EXPECT_EQ(trc.units, "mm");
  EXPECT_THAT(trc.markers, ElementsAre("wrist", "index_mcp", "index_tip"));
  ASSERT_EQ(trc.points.num_frames(), kFrames);
  EXPECT_EQ(trc.frame_numbers.front(), 1);
  EXPECT_EQ(trc.frame_numbers.back(), kFrames);
  EXPECT_NEAR(trc.times_s[5], 5 / kFps, 1e-15);
  const Points3D world = Pose2SimTrcToWorld(trc.points);
  for (int t = 0; t < kFrames; ++t)
    for (int j = 0; j < 3; ++j) {
      if (t == 2 && j == 1) {
        EXPECT_TRUE(world.at(t, j).array().isNaN().all());
        continue;
      }
      EXPECT_LT((world.at(t, j) - tri.keypoints_in_world.at(t, j)).norm(), 1e-15);
    }
  // OpenSim's Y is the world's Z (up).
  EXPECT_DOUBLE_EQ(trc.points.at(0, 0).y(), tri.keypoints_in_world.at(0, 0).z());
  // The documented five-line header, tab separated.
  const std::vector<std::string> lines = Lines(testing::ReadFile(Out("s01_reach_1/det_a/dlt.trc")));
  EXPECT_THAT(Split(lines[0], '\t'), ElementsAre("PathFileType", "4", "(X/Y/Z)", "dlt.trc"));
  EXPECT_THAT(Split(lines[1], '\t'),
              ElementsAre("DataRate", "CameraRate", "NumFrames", "NumMarkers", "Units",
                          "OrigDataRate", "OrigDataStartFrame", "OrigNumFrames"));
  EXPECT_THAT(Split(lines[2], '\t'), ElementsAre("30", "30", "6", "3", "mm", "30", "1", "6"));
  EXPECT_THAT(Split(lines[3], '\t'), ElementsAre("Frame#", "Time", "wrist", "", "", "index_mcp",
                                                 "", "", "index_tip", "", ""));
  EXPECT_THAT(Split(lines[4], '\t'), ElementsAre("", "", "X1", "Y1", "Z1", "X2", "Y2", "Z2", "X3",
                                                 "Y3", "Z3"));
}

TEST_F(Export, WorldAxesAndMetresAreKeptWhenAsked) {
  ExportOptions o;
  o.formats = {"trc"};
  o.axes = "world";
  o.trc_units = "m";
  Run(o);
  const Trial trial = ResultFile::Open(results_).ReadTrial("s01_reach_1");
  const TrcData trc = ReadTrc(Out("s01_reach_1/ground_truth.trc"));
  EXPECT_EQ(trc.units, "m");
  for (int t = 0; t < kFrames; ++t)
    EXPECT_EQ(trc.points.at(t, 2), trial.ground_truth->keypoints_in_world.at(t, 2));
  EXPECT_FALSE(fs::exists(Out("reconstructions.csv")));
  EXPECT_FALSE(fs::exists(Out("s01_reach_1/det_a/end_to_end.mot")));
}

// OpenSim's motion-file header (name, version, nRows, nColumns with time,
// inDegrees, endheader), then the column names and one row per frame:
// hinges in degrees, slides in metres; the ball joint's rotation-vector
// component and the unobserved coordinate are left out, and the log says so.
TEST_F(Export, MotHoldsTheObservedCoordinatesInDegreesAndMetres) {
  const std::string log = Run();
  EXPECT_THAT(log, HasSubstr("left out shoulder_rx (a rotation-vector component"));
  EXPECT_THAT(log, HasSubstr("left out thumb_dip_flexion (unobserved"));
  const std::vector<std::string> lines =
      Lines(testing::ReadFile(Out("s01_reach_1/det_a/end_to_end.mot")));
  ASSERT_GT(lines.size(), 10u);
  EXPECT_EQ(lines[0], "Coordinates");
  EXPECT_EQ(lines[1], "version=1");
  EXPECT_EQ(lines[2], "nRows=6");
  EXPECT_EQ(lines[3], "nColumns=3");
  EXPECT_EQ(lines[4], "inDegrees=yes");
  size_t end = 0;
  while (end < lines.size() && lines[end] != "endheader") ++end;
  ASSERT_LT(end + 1 + kFrames, lines.size() + 1);
  EXPECT_THAT(Split(lines[end + 1], '\t'), ElementsAre("time", "elbow_flexion", "wrist_slide"));
  EXPECT_EQ(lines.size(), end + 2 + kFrames);
  const Reconstruction fit = ResultFile::Open(results_).ReadReconstruction("s01_reach_1", "det_a",
                                                                           "end_to_end");
  for (int t = 0; t < kFrames; ++t) {
    const std::vector<std::string> row = Split(lines[end + 2 + t], '\t');
    ASSERT_EQ(row.size(), 3u);
    EXPECT_NEAR(std::stod(row[0]), t / kFps, 1e-15);
    if (t == 3)
      EXPECT_EQ(row[1], "nan");
    else
      EXPECT_NEAR(std::stod(row[1]), fit.joint_angles[t * 4] * 180 / M_PI, 1e-12);
    EXPECT_DOUBLE_EQ(std::stod(row[2]), fit.joint_angles[t * 4 + 1]);
  }
  // A triangulation has no coordinates: no motion file.
  EXPECT_FALSE(fs::exists(Out("s01_reach_1/det_a/dlt.mot")));
  EXPECT_TRUE(fs::exists(Out("s01_reach_1/ground_truth.mot")));
}

// One row per frame x keypoint x detector x method, world metres, the
// point's status and confidence; a missing point has empty coordinates.
TEST_F(Export, CsvIsTidy) {
  Run();
  const std::vector<std::string> lines = Lines(testing::ReadFile(Out("reconstructions.csv")));
  ASSERT_EQ(lines.size(), 1u + 2 * kFrames * 3);
  EXPECT_EQ(lines[0], "trial,detector,method,frame,time_s,keypoint,x_m,y_m,z_m,status,confidence");
  const Reconstruction tri =
      ResultFile::Open(results_).ReadReconstruction("s01_reach_1", "det_a", "dlt");
  std::map<std::string, int> per_method;
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> c = Split(lines[i], ',');
    ASSERT_EQ(c.size(), 11u) << lines[i];
    ++per_method[c[2]];
    if (c[2] != "dlt") continue;
    const int t = std::stoi(c[3]);
    const int j = c[5] == "wrist" ? 0 : c[5] == "index_mcp" ? 1 : 2;
    if (t == 2 && j == 1) {
      EXPECT_EQ(c[6] + c[7] + c[8], "");
      EXPECT_EQ(c[9], "too_few_views");
    } else {
      EXPECT_DOUBLE_EQ(std::stod(c[6]), tri.keypoints_in_world.at(t, j).x());
      EXPECT_DOUBLE_EQ(std::stod(c[8]), tri.keypoints_in_world.at(t, j).z());
      EXPECT_EQ(c[9], "valid");
    }
    EXPECT_EQ(c[10], "");  // dlt has no point confidence
  }
  EXPECT_EQ(per_method["dlt"], kFrames * 3);
  EXPECT_EQ(per_method["end_to_end"], kFrames * 3);
}

TEST_F(Export, FiltersSelectAndUnknownNamesAreErrors) {
  ExportOptions o;
  o.method = "end_to_end";
  Run(o);
  EXPECT_TRUE(fs::exists(Out("s01_reach_1/det_a/end_to_end.trc")));
  EXPECT_FALSE(fs::exists(Out("s01_reach_1/det_a/dlt.trc")));
  EXPECT_FALSE(fs::exists(Out("s01_reach_1/ground_truth.trc")));
  o = {};
  o.trial = "nope";
  EXPECT_THAT(ErrorOf([&] { Run(o); }), HasSubstr("no trial 'nope' (this file holds: s01_reach_1)"));
  o = {};
  o.detector = "det_b";
  EXPECT_THAT(ErrorOf([&] { Run(o); }), HasSubstr("no detector 'det_b' (this file holds: det_a)"));
  o = {};
  o.method = "two_stage";
  EXPECT_THAT(ErrorOf([&] { Run(o); }), HasSubstr("nothing to export: no reconstructions of method"));
  o = {};
  o.formats = {"c3d"};
  EXPECT_THAT(ErrorOf([&] { Run(o); }), HasSubstr("--format: 'c3d' (known: trc, mot, csv)"));
  o = {};
  o.axes = "yup";
  EXPECT_THAT(ErrorOf([&] { Run(o); }), HasSubstr("--axes: 'yup'"));
  o = {};
  o.trc_units = "cm";
  EXPECT_THAT(ErrorOf([&] { Run(o); }), HasSubstr("--trc-units: 'cm'"));
  EXPECT_FALSE(fs::exists(Out("reconstructions.csv.tmp")));
}

// A dataset (no reconstructions) has nothing to export: an error, no CSV.
TEST(ExportCommand, ADatasetWithoutReconstructionsIsAnError) {
  testing::TempDir dir;
  const std::string path = dir.File("data.h5");
  {
    ResultFile f = ResultFile::Create(path);
    f.WriteMeta({"seed: 1\n", 1, "test", {}, "dataset"});
    f.WriteRig(OneCameraRig());
  }
  std::ostringstream log;
  EXPECT_THAT(ErrorOf([&] { ExportResults(path, dir.File("out"), {}, log); }),
              HasSubstr("nothing to export"));
  EXPECT_FALSE(fs::exists(dir.File("out/reconstructions.csv")));
  EXPECT_FALSE(fs::exists(dir.File("out/reconstructions.csv.tmp")));
}

// Through the binary: exit 0 and the files; a bad option value is a usage
// error (exit 2) naming it.
TEST(ExportCommand, CliWritesTheFilesAndRefusesBadOptions) {
  testing::TempDir dir;
  const std::string results = WriteResults(dir.File("results.h5"));
  const std::string exe = testing::HandbenchExe();
  std::string log;
  ASSERT_EQ(testing::RunCommand(exe + " export " + results + " -o " + dir.File("out") +
                                    " --format trc,csv",
                                &log),
            0)
      << log;
  EXPECT_THAT(log, HasSubstr("dlt.trc"));
  EXPECT_TRUE(fs::exists(dir.File("out/s01_reach_1/det_a/end_to_end.trc")));
  EXPECT_FALSE(fs::exists(dir.File("out/s01_reach_1/det_a/end_to_end.mot")));
  EXPECT_EQ(testing::RunCommand(exe + " export " + results + " -o " + dir.File("out2") +
                                    " --format trc,xyz",
                                &log),
            2);
  EXPECT_THAT(log, HasSubstr("xyz"));
}

// The writer refuses what would make an unreadable file.
TEST(WriteTrc, RefusesBadUnitsAndNames) {
  testing::TempDir dir;
  TrcData trc;
  trc.data_rate_hz = 30;
  trc.units = "cm";
  trc.markers = {"a"};
  trc.frame_numbers = {1};
  trc.times_s = {0};
  trc.points = Points3D(1, 1);
  EXPECT_THAT(ErrorOf([&] { WriteTrc(trc, "x.trc", dir.File("x.trc")); }),
              HasSubstr("TRC units 'cm' (known: m, mm)"));
  trc.units = "m";
  trc.markers = {"a\tb"};
  EXPECT_THAT(ErrorOf([&] { WriteTrc(trc, "x.trc", dir.File("x.trc")); }), HasSubstr("a tab"));
  trc.markers = {"a", "b"};
  EXPECT_THAT(ErrorOf([&] { WriteTrc(trc, "x.trc", dir.File("x.trc")); }),
              HasSubstr("2 marker names"));
}

}  // namespace
}  // namespace hb
