// Recordings as a data source: the committed fixture (tests/data/recordings)
// end to end, bad input, the video checks, and, when ../shared/data is
// present, Pose2Sim's demo against Pose2Sim's own triangulation (TRC).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "core/error.h"
#include "core/rig_io.h"
#include "detectors/precomputed.h"
#include "experiments/cli.h"
#include "experiments/recordings_source.h"
#include "experiments/runner.h"
#include "experiments/synthetic_source.h"
#include "experiments/trc.h"
#include "experiments/yaml_config.h"
#include "methods/dlt.h"
#include "methods/robust_triangulation.h"
#include "results/hdf5_store.h"
#include "synthetic/rigs.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

std::string FixtureYaml() { return testing::SourcePath("tests/data/recordings/fixture.yaml"); }

using hb::testing::ErrorOf;

// An experiment text whose relative paths resolve against `dir`.
ExperimentSpec SpecIn(const std::string& text, const std::string& dir) {
  return ParseExperiment(ParseYamlString(text, dir + "/x.yaml"), MakeBuiltinPlugins());
}

const char* kMinimal =
    "name: r\nseed: 1\n"
    "data: {source: recordings, path: ., trials: [trial1], rig_file: calibration.toml,"
    " keypoints: keypoints.yaml}\n"
    "detectors: [{name: d, plugin: precomputed, format: csv, path: detections.csv,"
    " file_keypoints: [neck, head, rwrist, lwrist, hip, nose]}]\n"
    "methods: [{name: dlt, plugin: dlt}]\n";

std::string FixtureRoot() { return testing::SourcePath("tests/data/recordings"); }

TEST(Recordings, ExpandsOneTaskPerTrialDetectorAndMethod) {
  const Plugins plugins = MakeBuiltinPlugins();
  const ExperimentSpec spec = LoadExperiment(FixtureYaml(), plugins);
  const ExpandedExperiment e = ExpandTasks(spec, plugins);
  ASSERT_EQ(e.tasks.size(), 4u);
  for (const TaskSpec& t : e.tasks) {
    EXPECT_EQ(t.trial_id, "trial1");
    EXPECT_EQ(t.task, "recording");
    // The data block records the recordings keys, not the synthetic ones.
    EXPECT_THAT(t.effective_config, HasSubstr("rig_file: calibration.toml"));
    EXPECT_THAT(t.effective_config, ::testing::Not(HasSubstr("subjects:")));
  }
  // Without trials, the directory's own name is the trial.
  DataOptions d;
  d.source = "recordings";
  d.path = "../../shared/data/pose2sim_demo/";
  EXPECT_EQ(RecordingTrialIds(d), std::vector<std::string>{"pose2sim_demo"});
  d.path = "..";
  EXPECT_THAT(ErrorOf([&] { RecordingTrialIds(d); }), HasSubstr("name the trials"));
}

TEST(Recordings, KeysOfTheOtherSourceAreRefused) {
  const std::string dir = FixtureRoot();
  std::string text = kMinimal;
  EXPECT_THAT(
      ErrorOf([&] {
        SpecIn(std::string(text).replace(text.find("source: recordings"), 18,
                                         "source: recordings, subjects: 3"),
               dir);
      }),
      AllOf(HasSubstr("x.yaml:3"), HasSubstr("subjects is set but source is 'recordings'")));
  EXPECT_THAT(ErrorOf([&] {
                SpecIn(
                    "name: r\nseed: 1\ndata: {rig_file: a.toml}\n"
                    "detectors: [{name: d, plugin: synthetic_error}]\n"
                    "methods: [{name: dlt, plugin: dlt}]\n",
                    dir);
              }),
              HasSubstr("rig_file is set but source is 'synthetic'"));
  EXPECT_THAT(ErrorOf([&] {
                SpecIn(
                    "name: r\nseed: 1\ndata: {source: recordings, path: .}\n"
                    "detectors: [{name: d, plugin: precomputed}]\n"
                    "methods: [{name: dlt, plugin: dlt}]\n",
                    dir);
              }),
              HasSubstr("source: recordings needs rig_file"));
  EXPECT_THAT(
      ErrorOf([&] {
        SpecIn(std::string(text).replace(text.find("trials: [trial1]"), 16, "trials: [a/b]"), dir);
      }),
      HasSubstr("trials entry 'a/b'"));
}

TEST(Recordings, LoadsRigKeypointsAndRenamesCameras) {
  std::string text = kMinimal;
  text.replace(text.find("keypoints: keypoints.yaml"), 25,
               "keypoints: keypoints.yaml, camera_names: [x1, x2, x3]");
  const ExperimentSpec spec = SpecIn(text, FixtureRoot());
  const RecordingTrial r = LoadRecordingTrial(spec, "trial1");
  EXPECT_EQ(r.trial.rig.Names(), (std::vector<std::string>{"x1", "x2", "x3"}));
  EXPECT_EQ(r.trial.keypoints.name(), "fixture5");
  EXPECT_FALSE(r.trial.ground_truth.has_value());
  EXPECT_EQ(r.directory, FixtureRoot() + "/trial1");
  text.replace(text.find("[x1, x2, x3]"), 12, "[x1, x2]");
  EXPECT_THAT(
      ErrorOf([&] { LoadRecordingTrial(SpecIn(text, FixtureRoot()), "trial1"); }),
      AllOf(HasSubstr("camera_names has 2 names"), HasSubstr("has 3 cameras (c1, c2, c3)")));
}

TEST(Recordings, AbsentDataParsesAndFailsWhenLoadedNamingThePath) {
  testing::TempDir dir;
  std::string text = kMinimal;
  text.replace(text.find("path: ."), 7, "path: no_such_recordings");
  const ExperimentSpec spec = SpecIn(text, dir.path());  // parses
  EXPECT_THAT(ErrorOf([&] { LoadRecordingTrial(spec, "trial1"); }),
              AllOf(HasSubstr("data.path"), HasSubstr("no_such_recordings: no such file")));
  text = kMinimal;
  text.replace(text.find("rig_file: calibration.toml"), 26, "rig_file: calib.toml");
  EXPECT_THAT(ErrorOf([&] { LoadRecordingTrial(SpecIn(text, FixtureRoot()), "trial1"); }),
              AllOf(HasSubstr("trial1/calib.toml: no such file")));
  text = kMinimal;
  text.replace(text.find("keypoints: keypoints.yaml"), 25, "keypoints: arm_hand_82");
  EXPECT_THAT(
      ErrorOf([&] { LoadRecordingTrial(SpecIn(text, FixtureRoot()), "trial1"); }),
      AllOf(HasSubstr("'arm_hand_82' is neither a built-in set"), HasSubstr("arm_hand_28")));
}

// Writes a few frames of video of the given size.
void WriteVideo(const std::string& path, int width, int height, double fps) {
  cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps,
                    cv::Size(width, height));
  ASSERT_TRUE(w.isOpened()) << path;
  for (int i = 0; i < 3; ++i) w.write(cv::Mat(height, width, CV_8UC3, cv::Scalar(40 * i, 80, 120)));
}

TEST(Recordings, VideoSizeAndFpsAgainstTheCalibration) {
  testing::TempDir dir;
  fs::create_directories(dir.File("v"));
  fs::copy(FixtureRoot() + "/trial1/calibration.toml", dir.File("v/calibration.toml"));
  fs::copy(FixtureRoot() + "/keypoints.yaml", dir.File("keypoints.yaml"));
  WriteVideo(dir.File("v/c1.avi"), 640, 480, 30);
  WriteVideo(dir.File("v/c2.avi"), 632, 480, 30);  // 8 px narrower, like Pose2Sim's cam01
  WriteVideo(dir.File("v/c3.avi"), 640, 480, 25);
  const std::string base =
      "name: r\nseed: 1\n"
      "data: {source: recordings, path: ., trials: [v], rig_file: calibration.toml,"
      " keypoints: keypoints.yaml, videos: \"{camera}.avi\", fps_hz: 30";
  const std::string rest =
      "}\ndetectors: [{name: d, plugin: precomputed}]\nmethods: [{name: dlt, plugin: dlt}]\n";
  const std::string trial = "v";
  const std::string err =
      ErrorOf([&] { LoadRecordingTrial(SpecIn(base + rest, dir.path()), trial); });
  EXPECT_THAT(err,
              AllOf(HasSubstr("camera 'c2': video "), HasSubstr("c2.avi is 632x480 px"),
                    HasSubstr("calibration.toml says 640x480 px"), HasSubstr("camera 'c3': video "),
                    HasSubstr("runs at 25 fps"), HasSubstr("data.video_check: warn")));
  const ExperimentSpec warn = SpecIn(base + ", video_check: warn" + rest, dir.path());
  const RecordingTrial r = LoadRecordingTrial(warn, trial);
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_THAT(r.warnings[0], HasSubstr("632x480"));
  EXPECT_EQ(RecordingWarnings(warn, trial), r.warnings);
  EXPECT_TRUE(LoadRecordingTrial(SpecIn(base + ", video_check: off" + rest, dir.path()), trial)
                  .warnings.empty());
  fs::remove(dir.File("v/c3.avi"));
  EXPECT_THAT(ErrorOf([&] { LoadRecordingTrial(warn, trial); }),
              AllOf(HasSubstr("camera 'c3'"), HasSubstr("c3.avi: no such video file")));
}

TEST(Recordings, HandbenchRunOnTheFixtureWritesGcMetrics) {
  testing::TempDir dir;
  std::vector<std::string> args = {"handbench", "run", FixtureYaml(), "-o", dir.File("out")};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  ASSERT_EQ(RunCli(static_cast<int>(argv.size()), argv.data()), 0);
  const ResultFile f = ResultFile::Open(dir.File("out/results.h5"));
  const std::vector<std::string> ids = f.TaskIds();
  ASSERT_EQ(ids.size(), 4u);
  // The fixture's detections are exact projections: every method lands on
  // the true points and GC_1px is 1.
  const std::string truth_path = FixtureRoot() + "/trial1/points3d.csv";
  for (const std::string& id : ids) {
    const TaskRecord r = f.ReadTaskRecord(id);
    SCOPED_TRACE(r.detector + " " + r.method);
    EXPECT_EQ(r.status, "ok") << r.error;
    std::map<std::string, double> m(r.metrics.begin(), r.metrics.end());
    ASSERT_TRUE(m.count("gc_1px"));
    EXPECT_DOUBLE_EQ(m["gc_1px"], 1.0);
    EXPECT_TRUE(m.count("pixel_mpjpe_mm"));
    EXPECT_FALSE(m.count("true_mpjpe_hand_mm"));  // no ground truth
    const Reconstruction rec = f.ReadReconstruction(r.trial_id, r.detector, r.method);
    ASSERT_EQ(rec.keypoints_in_world.num_frames(), 4);
    // head of frame 0 (make_fixture.py).
    EXPECT_NEAR((rec.keypoints_in_world.at(0, 0) - Eigen::Vector3d(0, 0, 1.6)).norm(), 0, 1e-6);
    // The missing detection (c2, frame 1, lwrist) leaves two views: still valid.
    EXPECT_EQ(rec.status(1, 2), PointStatus::kValid);
    // The precomputed detector's report (frame ids per camera) is in the notes.
    bool reported = false;
    for (const std::string& n : r.notes) reported = reported || n.rfind("detector: ", 0) == 0;
    EXPECT_TRUE(reported) << ::testing::PrintToString(r.notes);
  }
}

// Recordings have no ground truth: detector metrics are the agreement ones
// (metrics.detector_metrics: auto), about 0 px on the fixture's exact
// projections; asking for ground truth gives none, and the notes say why.
TEST(Recordings, DetectorMetricsAgainstTheOtherCamerasWithoutGroundTruth) {
  testing::TempDir dir;
  std::string text = testing::ReadFile(FixtureYaml());
  const std::string data_path = "  path: .";
  text.replace(text.find(data_path), data_path.size(), "  path: " + FixtureRoot());
  const std::string keypoints = "keypoints: keypoints.yaml";
  text.replace(text.find(keypoints), keypoints.size(),
               "keypoints: " + FixtureRoot() + "/keypoints.yaml");
  const auto run = [&](const std::string& experiment, const std::string& out) {
    testing::WriteFile(dir.File(out + ".yaml"), experiment);
    std::vector<std::string> args = {"handbench", "run", dir.File(out + ".yaml"), "-o",
                                     dir.File(out)};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    return RunCli(static_cast<int>(argv.size()), argv.data());
  };
  ASSERT_EQ(run(text, "auto"), 0);
  const ResultFile f = ResultFile::Open(dir.File("auto/results.h5"));
  for (const std::string& id : f.TaskIds()) {
    const TaskRecord r = f.ReadTaskRecord(id);
    SCOPED_TRACE(r.detector + " " + r.method);
    std::map<std::string, double> m(r.metrics.begin(), r.metrics.end());
    ASSERT_TRUE(m.count("det_agree_epe_px"));
    EXPECT_LT(m["det_agree_epe_px"], 1e-6);
    // Every detection within 2 px: PCK@2 is the detected share (< 1: the
    // missing detection of c2 in frame 1 has a reference from c0 and c1).
    EXPECT_DOUBLE_EQ(m["det_agree_pck_2px"], m["det_agree_detected_share"]);
    EXPECT_LT(m["det_agree_detected_share"], 1);
    EXPECT_FALSE(m.count("det_epe_px"));
  }
  const std::string gt_block = "metrics: {gc_thresholds_px: [1, 5]}";
  ASSERT_NE(text.find(gt_block), std::string::npos);
  text.replace(text.find(gt_block), gt_block.size(),
               "metrics: {gc_thresholds_px: [1, 5], detector_metrics: ground_truth}");
  ASSERT_EQ(run(text, "truth"), 0);
  const ResultFile g = ResultFile::Open(dir.File("truth/results.h5"));
  const TaskRecord r = g.ReadTaskRecord(g.TaskIds().at(0));
  for (const auto& [name, value] : r.metrics) EXPECT_NE(name.rfind("det_", 0), 0u) << name;
  EXPECT_THAT(::testing::PrintToString(r.notes),
              HasSubstr("detector metrics: none (metrics.detector_metrics: ground_truth, and the "
                        "trial has no ground truth)"));
}

// --- Rig units and plausibility ----------------------------------------------

// The fixture trial in `dir`/trial1 with its rig's translations in
// millimetres; `units_key` is written under [metadata] when not empty.
void WriteMillimetreTrial(const testing::TempDir& dir, const std::string& units_key) {
  fs::create_directories(dir.File("trial1"));
  fs::copy(FixtureRoot() + "/trial1/detections.csv", dir.File("trial1/detections.csv"));
  fs::copy(FixtureRoot() + "/keypoints.yaml", dir.File("keypoints.yaml"));
  const Rig rig = ReadRig(FixtureRoot() + "/trial1/calibration.toml");
  std::vector<Camera> mm;
  for (const Camera& c : rig.cameras())
    mm.emplace_back(c.name(), c.width(), c.height(), c.lens(), c.intrinsics(),
                    RigidTransform(c.cam_from_world().r(), 1000 * c.cam_from_world().t()));
  WriteRig(Rig(mm), dir.File("trial1/calibration.toml"));
  if (units_key.empty()) return;
  std::string text = testing::ReadFile(dir.File("trial1/calibration.toml"));
  text.replace(text.find("[metadata]\n"), 11, "[metadata]\n" + units_key + "\n");
  testing::WriteFile(dir.File("trial1/calibration.toml"), text);
}

std::string WithData(const std::string& extra) {
  std::string text = kMinimal;
  return text.replace(text.find("keypoints: keypoints.yaml"), 25,
                      "keypoints: keypoints.yaml" + extra);
}

TEST(Recordings, MillimetreRigNeedsRigUnits) {
  testing::TempDir dir;
  WriteMillimetreTrial(dir, "");
  const std::string rig_path = dir.File("trial1/calibration.toml");
  // Read as metres: an error naming the file and the advice.
  EXPECT_THAT(
      ErrorOf([&] { LoadRecordingTrial(SpecIn(kMinimal, dir.path()), "trial1"); }),
      AllOf(HasSubstr("data.rig_file: " + rig_path + ": camera '"), HasSubstr("more than 50 m"),
            HasSubstr("data.rig_units: mm"), HasSubstr("handbench rig show")));
  // data.rig_units: mm gives the fixture's rig in metres.
  const Rig metres = ReadRig(FixtureRoot() + "/trial1/calibration.toml");
  const RecordingTrial r =
      LoadRecordingTrial(SpecIn(WithData(", rig_units: mm"), dir.path()), "trial1");
  ASSERT_EQ(r.trial.rig.size(), metres.size());
  for (size_t c = 0; c < metres.size(); ++c) {
    EXPECT_NEAR((r.trial.rig[c].CenterInWorld() - metres[c].CenterInWorld()).norm(), 0, 1e-12);
    EXPECT_EQ(r.trial.rig[c].intrinsics(), metres[c].intrinsics());
  }
  EXPECT_TRUE(r.warnings.empty());
  // The effective config records the key.
  const ExpandedExperiment e =
      ExpandTasks(SpecIn(WithData(", rig_units: mm"), dir.path()), MakeBuiltinPlugins());
  EXPECT_THAT(e.tasks[0].effective_config, HasSubstr("rig_units: mm"));
}

TEST(Recordings, RigUnitsAgainstTheFilesOwnUnits) {
  testing::TempDir dir;
  WriteMillimetreTrial(dir, "units = \"mm\"");
  // The file's own units apply; the same units given again are fine.
  EXPECT_NO_THROW(LoadRecordingTrial(SpecIn(kMinimal, dir.path()), "trial1"));
  EXPECT_NO_THROW(LoadRecordingTrial(SpecIn(WithData(", rig_units: mm"), dir.path()), "trial1"));
  // An explicit conflict is an error.
  EXPECT_THAT(
      ErrorOf(
          [&] { LoadRecordingTrial(SpecIn(WithData(", rig_units: m"), dir.path()), "trial1"); }),
      AllOf(HasSubstr("calibration.toml: [metadata].units = mm but the rig was read with units m"),
            HasSubstr("data.rig_units")));
  // Bad values and the wrong source are refused when parsing.
  EXPECT_THAT(ErrorOf([&] { SpecIn(WithData(", rig_units: inch"), dir.path()); }),
              AllOf(HasSubstr("rig_units"), HasSubstr("auto, m, cm, mm")));
  EXPECT_THAT(ErrorOf([&] {
                SpecIn(
                    "name: r\nseed: 1\ndata: {rig_units: mm}\n"
                    "detectors: [{name: d, plugin: synthetic_error}]\n"
                    "methods: [{name: dlt, plugin: dlt}]\n",
                    dir.path());
              }),
              HasSubstr("rig_units is set but source is 'synthetic'"));
}

TEST(Recordings, HandbenchRunOnAMillimetreRig) {
  testing::TempDir dir;
  WriteMillimetreTrial(dir, "");
  const auto run = [&](const std::string& experiment, const std::string& out) {
    testing::WriteFile(dir.File("x.yaml"), experiment);
    std::vector<std::string> args = {"handbench", "run", dir.File("x.yaml"), "-o", dir.File(out)};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    return RunCli(static_cast<int>(argv.size()), argv.data());
  };
  // Without rig_units the task fails (exit 3) instead of a plausible wrong number.
  EXPECT_EQ(run(kMinimal, "metres"), 3);
  const ResultFile bad = ResultFile::Open(dir.File("metres/results.h5"));
  const TaskRecord failed = bad.ReadTaskRecord(bad.TaskIds().at(0));
  EXPECT_EQ(failed.status, "failed");
  EXPECT_THAT(failed.error, HasSubstr("units: mm"));
  // With it, the fixture's exact projections triangulate onto the true points.
  ASSERT_EQ(run(WithData(", rig_units: mm"), "mm"), 0);
  const ResultFile good = ResultFile::Open(dir.File("mm/results.h5"));
  const TaskRecord r = good.ReadTaskRecord(good.TaskIds().at(0));
  EXPECT_EQ(r.status, "ok") << r.error;
  std::map<std::string, double> m(r.metrics.begin(), r.metrics.end());
  EXPECT_DOUBLE_EQ(m["gc_10px"], 1.0);
  const Reconstruction rec = good.ReadReconstruction(r.trial_id, r.detector, r.method);
  EXPECT_NEAR((rec.keypoints_in_world.at(0, 0) - Eigen::Vector3d(0, 0, 1.6)).norm(), 0, 1e-6);
}

TEST(Recordings, RigPlausibilityWarningsReachTheTask) {
  testing::TempDir dir;
  fs::create_directories(dir.File("trial1"));
  fs::copy(FixtureRoot() + "/trial1/detections.csv", dir.File("trial1/detections.csv"));
  fs::copy(FixtureRoot() + "/keypoints.yaml", dir.File("keypoints.yaml"));
  // A fourth camera at c1's centre looking elsewhere: shares a centre with c1
  // (a warning) and does not look where the others do (a warning).
  const Rig rig = ReadRig(FixtureRoot() + "/trial1/calibration.toml");
  std::vector<Camera> cams = rig.cameras();
  const Eigen::Vector3d c1 = rig[0].CenterInWorld();
  cams.emplace_back("c4", 640, 480, rig[0].lens(), rig[0].intrinsics(),
                    RigidTransform(Eigen::Vector3d(0, M_PI, 0), Eigen::Vector3d::Zero()) *
                        RigidTransform(rig[0].cam_from_world().r(), rig[0].cam_from_world().t()));
  ASSERT_NEAR((cams.back().CenterInWorld() - c1).norm(), 0, 1e-12);
  WriteRig(Rig(cams), dir.File("trial1/calibration.toml"));
  std::string text = kMinimal;
  text.replace(text.find("keypoints: keypoints.yaml"), 25,
               "keypoints: keypoints.yaml, camera_names: [x1, x2, x3, x4]");
  const ExperimentSpec spec = SpecIn(text, dir.path());
  const RecordingTrial r = LoadRecordingTrial(spec, "trial1");
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_THAT(r.warnings[0], HasSubstr("cameras 'c1' and 'c4' share a centre"));
  EXPECT_THAT(r.warnings[1], HasSubstr("camera 'c4' does not look at the region"));
  EXPECT_EQ(RecordingWarnings(spec, "trial1"), r.warnings);
}

// The synthetic rig presets pass the checks that runs apply to rig files.
TEST(RigPlausibility, SyntheticPresetsPass) {
  for (const std::string& preset : RigPresetNames()) {
    RigPresetOptions o;
    o.preset = preset;
    const Rig rig = MakeRig(o).rig;
    for (const RigFinding& f : CheckRigPlausible(rig, preset)) ADD_FAILURE() << f.message;
  }
  // The ring preset across its cameras and radius.
  for (int n : {2, 3, 8, 64}) {
    for (double radius : {0.5, 2.0, 10.0}) {
      RigPresetOptions o;
      o.preset = "ring";
      o.num_cameras = n;
      o.radius_m = radius;
      for (const RigFinding& f : CheckRigPlausible(MakeRig(o).rig, "ring"))
        ADD_FAILURE() << n << " cameras, " << radius << " m: " << f.message;
    }
  }
}

// --- Pose2Sim's demo -------------------------------------------------------

std::string DemoDir() {
  const std::string shared = testing::SharedDataDir();
  return shared.empty() ? "" : shared + "/pose2sim_demo";
}

TEST(Trc, ReadsPose2SimsTrc) {
  if (DemoDir().empty()) GTEST_SKIP() << "../shared/data is absent";
  const TrcData trc = ReadTrc(DemoDir() + "/pose-3d/S00_P00_T01_BalancingTrial_0-100.trc");
  EXPECT_EQ(trc.data_rate_hz, 60);
  EXPECT_EQ(trc.units, "m");
  ASSERT_EQ(trc.markers.size(), 21u);
  EXPECT_EQ(trc.markers.front(), "RHip");
  EXPECT_EQ(trc.markers.back(), "LWrist");
  EXPECT_EQ(trc.points.num_frames(), 100);
  EXPECT_EQ(trc.frame_numbers.front(), 1);
  EXPECT_NEAR(trc.times_s[1] - trc.times_s[0], 1.0 / 60, 1e-12);
}

TEST(Trc, MalformedFilesNameFileAndLine) {
  testing::TempDir dir;
  const std::string head =
      "PathFileType\t4\t(X/Y/Z)\tx.trc\n"
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n60\t60\t1\t1\tmm\n"
      "Frame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n";
  testing::WriteFile(dir.File("a.trc"), head + "1\t0\t1000\t2000\t3000\n");
  const TrcData ok = ReadTrc(dir.File("a.trc"));
  EXPECT_NEAR(ok.points.at(0, 0).y(), 2.0, 1e-12);  // mm -> m
  testing::WriteFile(dir.File("b.trc"), head + "1\t0\t1000\tx\t3000\n");
  EXPECT_THAT(ErrorOf([&] { ReadTrc(dir.File("b.trc")); }),
              AllOf(HasSubstr("b.trc:6: column 4"), HasSubstr("'x' is not a number")));
  testing::WriteFile(dir.File("c.trc"), head);
  EXPECT_THAT(ErrorOf([&] { ReadTrc(dir.File("c.trc")); }),
              HasSubstr("0 frames, NumFrames says 1"));
}

// Our triangulations of the demo's OpenPose detections against Pose2Sim's.
TEST(Recordings, Pose2SimDemoAgreesWithPose2SimsTriangulation) {
  if (DemoDir().empty()) GTEST_SKIP() << "../shared/data is absent";
  const Plugins plugins = MakeBuiltinPlugins();
  const ExperimentSpec spec =
      LoadExperiment(testing::SourcePath("experiments/configs/pose2sim_demo.yaml"), plugins);
  const RecordingTrial loaded = LoadRecordingTrial(spec, "pose2sim_demo");
  // The 1080 vs 1088 inconsistency is found and recorded.
  ASSERT_EQ(loaded.warnings.size(), 2u);
  EXPECT_THAT(loaded.warnings[0],
              AllOf(HasSubstr("camera 'cam01'"), HasSubstr("cam01.mp4 is 1080x1920 px"),
                    HasSubstr("says 1088x1920 px")));
  const Trial& trial = loaded.trial;
  DetectorInput in;
  in.rig = &trial.rig;
  in.keypoints = &trial.keypoints;
  in.source_path = loaded.directory;
  in.fps_hz = 60;
  const Observations2D obs =
      plugins.detectors.Create("precomputed", spec.detectors[0].options)->Detect(in);
  const TrcData trc = ReadTrc(DemoDir() + "/pose-3d/S00_P00_T01_BalancingTrial_0-100.trc");
  ASSERT_EQ(trc.markers, trial.keypoints.names());
  const Points3D theirs = Pose2SimTrcToWorld(trc.points);
  for (const PluginEntry& m : spec.methods) {
    const Reconstruction rec = plugins.methods.Create(m.plugin, m.options)
                                   ->Reconstruct(MethodInput{&obs, &trial.rig, nullptr, 1});
    std::vector<double> d;
    for (int t = 0; t < 100; ++t)
      for (int j = 0; j < trial.keypoints.size(); ++j)
        if (rec.status(t, j) == PointStatus::kValid && theirs.at(t, j).allFinite())
          d.push_back((rec.keypoints_in_world.at(t, j) - theirs.at(t, j)).norm());
    ASSERT_GT(d.size(), 1800u) << m.name;  // of 2100 keypoint-frames
    std::sort(d.begin(), d.end());
    auto pct_mm = [&](double q) { return 1e3 * d[static_cast<size_t>(q * (d.size() - 1))]; };
    const double within_5mm =
        static_cast<double>(std::lower_bound(d.begin(), d.end(), 5e-3) - d.begin()) / d.size();
    std::cout << "Pose2Sim demo, " << m.name << " vs Pose2Sim TRC: " << d.size()
              << " keypoint-frames, median " << pct_mm(0.5) << " mm, 75th " << pct_mm(0.75)
              << " mm, 90th " << pct_mm(0.9) << " mm, max " << 1e3 * d.back() << " mm, "
              << 100 * within_5mm << "% within 5 mm\n";
    // Pose2Sim drops cameras whose reprojection error exceeds 15 px and
    // interpolates gaps; we keep every camera above the confidence threshold.
    // Where both use the same cameras the DLTs agree to about a millimetre;
    // the tail is where Pose2Sim dropped a camera (docs/recordings.md).
    if (m.plugin == "dlt") {
      EXPECT_LT(pct_mm(0.5), 3);
      EXPECT_GT(within_5mm, 0.5);  // measured 0.60
    } else {
      EXPECT_LT(pct_mm(0.5), 25);
    }
    EXPECT_LT(pct_mm(0.75), 60) << m.name;
  }
}

TEST(Recordings, HandbenchRunOnThePose2SimDemo) {
  if (DemoDir().empty()) GTEST_SKIP() << "../shared/data is absent";
  testing::TempDir dir;
  std::vector<std::string> args = {
      "handbench", "run",           testing::SourcePath("experiments/configs/pose2sim_demo.yaml"),
      "-o",        dir.File("out"), "-j",
      "2"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  ASSERT_EQ(RunCli(static_cast<int>(argv.size()), argv.data()), 0);
  const ResultFile f = ResultFile::Open(dir.File("out/results.h5"));
  ASSERT_EQ(f.TaskIds().size(), 2u);
  for (const std::string& id : f.TaskIds()) {
    const TaskRecord r = f.ReadTaskRecord(id);
    EXPECT_EQ(r.status, "ok") << r.error;
    std::map<std::string, double> m(r.metrics.begin(), r.metrics.end());
    EXPECT_TRUE(m.count("gc_10px"));
    EXPECT_TRUE(m.count("pixel_mpjpe_mm"));
    std::cout << "Pose2Sim demo " << r.method << ":";
    for (const auto& [k, v] : r.metrics) std::cout << " " << k << "=" << v;
    std::cout << "\n";
    bool warned = false;
    for (const std::string& n : r.notes)
      warned = warned || n.find("1080x1920") != std::string::npos;
    EXPECT_TRUE(warned) << "the video size warning is in the task's notes";
  }
}

}  // namespace
}  // namespace hb
