// The detector plumbing of recordings, end to end through experiment YAML:
// - the detections key follows the contents of the files a detector reads
//   (Detector::ResourcePaths, core/resource_hash.h), and nothing else;
// - the `onnx` detector on the recordings fixture (tests/data/recordings:
//   3 cameras, 640x480, 4 frames) whose frames are folders of PNGs with a
//   bright blob near each camera's right wrist, boxed by the fixture's CSV
//   detections; the model (tests/detectors/make_onnx_models.py heatmap_dot)
//   finds the blob;
// - `handbench detect` stores those detections, `precomputed` (format
//   handbench_h5) reads them back bit-identical, and an experiment on them
//   gives the same reconstructions as the one that ran the network;
// - the `onnx` detector on MuJoCo renders of a synthetic trial (`handbench
//   synth --render`), boxed by the true projections of the hand, with a
//   model whose outputs do not depend on the image (simcc_const): each
//   keypoint must land where the crop of that box maps the model's location.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/error.h"
#include "core/rig_io.h"
#include "detectors/detections_h5.h"
#include "experiments/cli.h"
#include "experiments/experiment.h"
#include "experiments/runner.h"
#include "experiments/yaml_config.h"
#include "results/hdf5_store.h"
#include "synthetic/render.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

int RunHandbench(std::vector<std::string> args) {
  args.insert(args.begin(), "handbench");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return RunCli(static_cast<int>(argv.size()), argv.data());
}

void CopyFixture(const testing::TempDir& dir) {
  const std::string src = testing::SourcePath("tests/data/recordings");
  fs::copy(src + "/trial1", dir.File("trial1"), fs::copy_options::recursive);
  fs::copy(src + "/keypoints.yaml", dir.File("keypoints.yaml"));
}

const char* kData =
    "data: {source: recordings, path: ., trials: [trial1], rig_file: calibration.toml,"
    " keypoints: keypoints.yaml, fps_hz: 30";

// ---- the detections key --------------------------------------------------------

struct Ids {
  std::string task, detections, trial_data;
  uint64_t seed;
};

Ids IdsOf(const std::string& yaml) {
  const Plugins plugins = MakeBuiltinPlugins();
  const ExperimentSpec spec = LoadExperiment(yaml, plugins);
  const ExpandedExperiment e = ExpandTasks(spec, plugins);
  const TaskSpec& t = e.tasks.at(0);
  return {t.id, t.detections_id, t.trial_data_id,
          t.detection_seed};
}

TEST(DetectionsKey, EditingADetectionFileChangesTheKeyAndNothingElseDoes) {
  testing::TempDir dir;
  CopyFixture(dir);
  testing::WriteFile(dir.File("x.yaml"),
                     std::string("name: key\nseed: 3\n") + kData +
                         "}\n"
                         "detectors: [{name: csv, plugin: precomputed, format: csv, path: "
                         "detections.csv, file_keypoints: [neck, head, rwrist, lwrist, hip, nose]}]\n"
                         "methods: [{name: dlt, plugin: dlt}]\n");
  const Ids before = IdsOf(dir.File("x.yaml"));
  // The same bytes written again (a new modification time): same key.
  const std::string csv = testing::ReadFile(dir.File("trial1/detections.csv"));
  testing::WriteFile(dir.File("trial1/detections.csv"), csv);
  EXPECT_EQ(IdsOf(dir.File("x.yaml")).detections, before.detections);
  // A file the detector does not read: same key.
  testing::WriteFile(dir.File("trial1/points3d.csv"), "changed\n");
  EXPECT_EQ(IdsOf(dir.File("x.yaml")).task, before.task);
  // One digit of the detections: a new detections id and task id; the trial
  // data and the detector's seed stay.
  std::string edited = csv;
  const size_t pos = edited.find("324.399722754");
  ASSERT_NE(pos, std::string::npos);
  edited.replace(pos, 3, "325");
  testing::WriteFile(dir.File("trial1/detections.csv"), edited);
  const Ids after = IdsOf(dir.File("x.yaml"));
  EXPECT_NE(after.detections, before.detections);
  EXPECT_NE(after.task, before.task);
  EXPECT_EQ(after.trial_data, before.trial_data);
  EXPECT_EQ(after.seed, before.seed);
  // Back to the original bytes: the original key.
  testing::WriteFile(dir.File("trial1/detections.csv"), csv);
  EXPECT_EQ(IdsOf(dir.File("x.yaml")).task, before.task);
}

TEST(DetectionsKey, DetectorsThatReadNoFilesHaveNoResourcesHash) {
  const Plugins plugins = MakeBuiltinPlugins();
  const ExperimentSpec spec = ParseExperiment(
      ParseYamlString("name: s\nseed: 1\ndata: {subjects: 1, duration_s: 1}\n"
                     "detectors: [{name: d, plugin: synthetic_error, preset: rtm_hand5}]\n"
                     "methods: [{name: dlt, plugin: dlt}]\n",
                     "inline.yaml"),
      plugins);
  const ExpandedExperiment e = ExpandTasks(spec, plugins);
  EXPECT_THAT(e.tasks.at(0).effective_config, ::testing::Not(HasSubstr("detector_resources_hash")));
}

// ---- the onnx detector through an experiment, and `handbench detect` -----------

class OnnxExperiment : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string out;
    if (testing::RunCommand("/usr/bin/python3 -c 'import onnx, numpy'", &out) != 0)
      GTEST_SKIP() << "needs Debian's python3-onnx and python3-numpy for /usr/bin/python3";
    fs::create_directories(dir.File("models"));
    ASSERT_EQ(testing::RunCommand("/usr/bin/python3 " +
                                      testing::SourcePath("tests/detectors/make_onnx_models.py") +
                                      " " + dir.File("models"),
                                  &out),
              0)
        << out;
    CopyFixture(dir);
    ReadWrists();
    WriteFrames();
  }

  // The fixture's CSV right wrists: [camera][frame].
  void ReadWrists() {
    std::istringstream in(testing::ReadFile(dir.File("trial1/detections.csv")));
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      std::stringstream ls(line);
      for (std::string cell; std::getline(ls, cell, ',');) f.push_back(cell);
      if (f.size() == 6 && f[2] == "rwrist" && !f[3].empty())
        wrist[f[1]][std::stoi(f[0])] = cv::Point2d(std::stod(f[3]), std::stod(f[4]));
    }
  }

  // The blob of camera cam, frame t: off the wrist, so that the crop's
  // centre is not the answer.
  cv::Point2d Blob(const std::string& cam, int t) {
    return wrist[cam][t] + cv::Point2d(6.3, -4.6);
  }

  void WriteFrames() {
    for (const auto& [cam, frames] : wrist) {
      const std::string d = dir.File("trial1/frames/" + cam);
      fs::create_directories(d);
      for (int t = 0; t < 4; ++t) {
        cv::Mat img(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
        if (frames.count(t)) {
          const cv::Point2d b = Blob(cam, t);
          for (int y = 0; y < 480; ++y)
            for (int x = 0; x < 640; ++x) {
              const double r2 = std::pow(x - b.x, 2) + std::pow(y - b.y, 2);
              const uchar v = static_cast<uchar>(std::lround(255 * std::exp(-r2 / 8.0)));
              img.at<cv::Vec3b>(y, x) = cv::Vec3b(v, v, v);
            }
        }
        char name[32];
        std::snprintf(name, sizeof(name), "/%06d.png", t);
        cv::imwrite(d + name, img);
      }
    }
  }

  std::string Experiment(const std::string& name, const std::string& detector) {
    const std::string path = dir.File(name + ".yaml");
    testing::WriteFile(path, "name: " + name + "\nseed: 3\n" + kData +
                                 ", videos: \"frames/{camera}\"}\n"
                                 "detectors: [" +
                                 detector +
                                 "]\n"
                                 "methods: [{name: dlt, plugin: dlt}]\n"
                                 "metrics: {gc_thresholds_px: [1, 5]}\n");
    return path;
  }

  // heatmap_dot: every one of its 21 outputs finds the blob; its first is
  // named rwrist, the others are not in the experiment's set.
  std::string OnnxDetectorYaml() {
    std::string names = "[rwrist";
    for (int k = 1; k < 21; ++k) names += ", m" + std::to_string(k);
    names += "]";
    return "{name: onnx, plugin: onnx, model: models/heatmap_dot.onnx, input_width: 64,"
           " input_height: 64, mean: [0, 0, 0], std: [1, 1, 1], model_keypoints: " +
           names +
           ", box_format: csv, box_path: detections.csv,"
           " box_file_keypoints: [neck, head, rwrist, lwrist, hip, nose],"
           " box_keypoints: [rwrist], box_dilation_px: 20, progress: false}";
  }

  testing::TempDir dir;
  std::map<std::string, std::map<int, cv::Point2d>> wrist;
};

TEST_F(OnnxExperiment, FindsTheBlobsAndTheStoredDetectionsGiveTheSameResults) {
  const std::string x = Experiment("onnx_run", OnnxDetectorYaml());
  ASSERT_EQ(RunHandbench({"run", x, "-o", dir.File("out"), "-j", "1"}), 0);
  const ResultFile results = ResultFile::Open(dir.File("out/results.h5"));
  const Trial trial = results.ReadTrial("trial1");
  const Observations2D& obs = trial.observations.at("onnx");
  ASSERT_EQ(obs.num_frames(), 4);
  const int rw = trial.keypoints.IndexOf("rwrist");
  double worst = 0;
  int found = 0;
  for (size_t c = 0; c < trial.rig.size(); ++c)
    for (int t = 0; t < 4; ++t) {
      const std::string cam = trial.rig[c].name();
      if (!wrist[cam].count(t)) continue;
      const Detection2D& d = obs.at(t, static_cast<int>(c), rw);
      ASSERT_FALSE(d.IsMissing()) << cam << " frame " << t;
      const double err = std::hypot(d.u - Blob(cam, t).x, d.v - Blob(cam, t).y);
      worst = std::max(worst, err);
      ++found;
      EXPECT_LT(err, 0.5) << cam << " frame " << t;
      // The other keypoints are not model keypoints.
      EXPECT_TRUE(obs.at(t, static_cast<int>(c), trial.keypoints.IndexOf("neck")).IsMissing());
    }
  EXPECT_GE(found, 8);
  std::printf("onnx on the fixture's frames: %d blobs, worst error %.4f px\n", found, worst);

  // Detect once, then read the file back through precomputed.
  ASSERT_EQ(RunHandbench({"detect", x, "-o", dir.File("det.h5")}), 0);
  const StoredDetections stored = ReadDetections(dir.File("det.h5"), "trial1", "onnx");
  ASSERT_EQ(stored.observations.data().size(), obs.data().size());
  for (size_t i = 0; i < obs.data().size(); ++i) {
    const Detection2D& a = obs.data()[i];
    const Detection2D& b = stored.observations.data()[i];
    if (a.IsMissing()) {
      EXPECT_TRUE(b.IsMissing());
      continue;
    }
    EXPECT_EQ(a.u, b.u);
    EXPECT_EQ(a.v, b.v);
    EXPECT_EQ(a.confidence, b.confidence);
  }
  const std::string y = Experiment(
      "stored_run", "{name: onnx, plugin: precomputed, format: handbench_h5, path: " +
                        dir.File("det.h5") + ", h5_detector: onnx}");
  ASSERT_EQ(RunHandbench({"run", y, "-o", dir.File("out2"), "-j", "1"}), 0);
  const ResultFile again = ResultFile::Open(dir.File("out2/results.h5"));
  const Trial trial2 = again.ReadTrial("trial1");
  const Observations2D& obs2 = trial2.observations.at("onnx");
  for (size_t i = 0; i < obs.data().size(); ++i) {
    EXPECT_EQ(std::isnan(obs.data()[i].u), std::isnan(obs2.data()[i].u)) << i;
    if (!std::isnan(obs.data()[i].u)) {
      EXPECT_EQ(obs.data()[i].u, obs2.data()[i].u);
    }
    EXPECT_EQ(obs.data()[i].confidence, obs2.data()[i].confidence);
  }
  const Reconstruction r1 = results.ReadReconstruction("trial1", "onnx", "dlt");
  const Reconstruction r2 = again.ReadReconstruction("trial1", "onnx", "dlt");
  ASSERT_EQ(r1.keypoints_in_world.data().size(), r2.keypoints_in_world.data().size());
  for (size_t i = 0; i < r1.keypoints_in_world.data().size(); ++i) {
    const double a = r1.keypoints_in_world.data()[i], b = r2.keypoints_in_world.data()[i];
    EXPECT_TRUE((std::isnan(a) && std::isnan(b)) || a == b) << i;
  }
  // The records' metrics too.
  const TaskRecord m1 = results.ReadTaskRecord(results.TaskIds().at(0));
  const TaskRecord m2 = again.ReadTaskRecord(again.TaskIds().at(0));
  EXPECT_EQ(m1.metrics, m2.metrics);
}

TEST_F(OnnxExperiment, EditingTheModelFileChangesTheTaskAndReruns) {
  const std::string x = Experiment("onnx_key", OnnxDetectorYaml());
  const Ids before = IdsOf(x);
  const std::string bytes = testing::ReadFile(dir.File("models/heatmap_dot.onnx"));
  testing::WriteFile(dir.File("models/heatmap_dot.onnx"), bytes + " ");
  const Ids after = IdsOf(x);
  EXPECT_NE(after.task, before.task);
  EXPECT_NE(after.detections, before.detections);
  EXPECT_EQ(after.trial_data, before.trial_data);
  EXPECT_EQ(after.seed, before.seed);
}

TEST_F(OnnxExperiment, ATrialWithoutVideosIsAnErrorNamingTheFix) {
  const std::string path = dir.File("novideo.yaml");
  testing::WriteFile(path, std::string("name: nv\nseed: 3\n") + kData + "}\ndetectors: [" +
                               OnnxDetectorYaml() + "]\nmethods: [{name: dlt, plugin: dlt}]\n");
  EXPECT_EQ(RunHandbench({"run", path, "-o", dir.File("nv"), "-j", "1"}), 3);
  const ResultFile f = ResultFile::Open(dir.File("nv/results.h5"));
  EXPECT_THAT(f.ReadTaskRecord(f.TaskIds().at(0)).error, HasSubstr("set data.videos"));
}

TEST_F(OnnxExperiment, RunsOnSyntheticRendersThroughAnExperiment) {
  std::string why;
  if (!EglAvailable(&why)) GTEST_SKIP() << "no EGL for the renders: " << why;
  // 3 ring cameras of 320x240 px, 6 frames, rendered at full size.
  testing::WriteFile(dir.File("synth.yaml"),
                     "name: renders\nseed: 5\n"
                     "data: {subjects: 1, tasks: [A], duration_s: 0.2, rig: ring, num_cameras: 3,"
                     " image_width: 320, image_height: 240, focal_px: 300, ring_radius_m: 1.2}\n"
                     "detectors: [{name: ideal, plugin: synthetic_error, preset: rtm_hand5}]\n"
                     "methods: [{name: dlt, plugin: dlt}]\n");
  ASSERT_EQ(RunHandbench({"synth", dir.File("synth.yaml"), "-o", dir.File("synth.h5"), "--render",
                          dir.File("renders"), "--render-scale-down", "1", "--render-every", "1"}),
            0);
  const Trial synth = ResultFile::Open(dir.File("synth.h5")).ReadTrial("s01_A_1");
  const int T = synth.ground_truth->keypoints_in_world.num_frames();
  ASSERT_EQ(T, 6);
  // A recording of the renders: the rig, the frames (folders of PNGs), and
  // the box detector's detections = the true projections of the hand.
  const std::string trial_dir = dir.File("rec/s01_A_1");
  fs::create_directories(trial_dir);
  WriteRig(synth.rig, trial_dir + "/calibration.toml");
  const KeypointSet& hand = KeypointSet::Builtin("hand_21");
  std::ostringstream csv;
  csv.precision(17);
  csv << "frame,camera,keypoint,u,v,confidence\n";
  // The expected crop per (camera, frame), by the rules of
  // detectors/onnx_detector.h: extent, 10 px dilation, clamp, 1.25 padding,
  // square; 64 input px = `size` image px around `centre`.
  struct Crop {
    double cx, cy, size;
  };
  std::vector<std::vector<Crop>> crops(synth.rig.size());
  for (size_t c = 0; c < synth.rig.size(); ++c) {
    const Camera& cam = synth.rig[c];
    for (int t = 0; t < T; ++t) {
      double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
      for (int j = 0; j < synth.keypoints.size(); ++j) {
        const std::string& name = synth.keypoints.Name(j);
        if (std::find(hand.names().begin(), hand.names().end(), name) == hand.names().end())
          continue;
        const Eigen::Vector2d p = cam.Project(synth.ground_truth->keypoints_in_world.at(t, j));
        csv << t << "," << cam.name() << "," << name << "," << p.x() << "," << p.y() << ",0.9\n";
        x0 = std::min(x0, p.x());
        y0 = std::min(y0, p.y());
        x1 = std::max(x1, p.x());
        y1 = std::max(y1, p.y());
      }
      x0 = std::max(x0 - 10, 0.0);
      y0 = std::max(y0 - 10, 0.0);
      x1 = std::min(x1 + 10, cam.width() - 1.0);
      y1 = std::min(y1 + 10, cam.height() - 1.0);
      ASSERT_LT(x0, x1) << "the hand must be in view of " << cam.name();
      crops[c].push_back({0.5 * (x0 + x1), 0.5 * (y0 + y1), 1.25 * std::max(x1 - x0, y1 - y0)});
    }
  }
  testing::WriteFile(trial_dir + "/boxes.csv", csv.str());
  std::string hand_names = "[" + Join(hand.names(), ", ") + "]";
  testing::WriteFile(
      dir.File("rec.yaml"),
      "name: on_renders\nseed: 5\n"
      "data: {source: recordings, path: rec, trials: [s01_A_1], rig_file: calibration.toml,"
      " keypoints: arm_hand_28, fps_hz: 30, videos: \"" +
          dir.File("renders/s01_A_1") +
          "/{camera}\"}\n"
          "detectors: [{name: onnx, plugin: onnx, model: models/simcc_const.onnx, input_width: 64,"
          " input_height: 64, box_format: csv, box_path: boxes.csv, box_file_keypoints: " +
          hand_names +
          ", box_dilation_px: 10, progress: false}]\n"
          "methods: [{name: dlt, plugin: dlt}]\n");
  ASSERT_EQ(RunHandbench({"run", dir.File("rec.yaml"), "-o", dir.File("rec_out"), "-j", "1"}), 0);
  const Trial rec = ResultFile::Open(dir.File("rec_out/results.h5")).ReadTrial("s01_A_1");
  const Observations2D& obs = rec.observations.at("onnx");
  ASSERT_EQ(obs.num_frames(), T);
  // simcc_const's locations (input px), as make_onnx_models.py writes them.
  std::vector<double> X, Y, S;
  {
    std::istringstream in(testing::ReadFile(dir.File("models/truth.txt")));
    int k;
    double x, y, sc, hx, hy;
    while (in >> k >> x >> y >> sc >> hx >> hy) {
      X.push_back(x);
      Y.push_back(y);
      S.push_back(sc);
    }
  }
  double worst = 0;
  for (size_t c = 0; c < rec.rig.size(); ++c)
    for (int t = 0; t < T; ++t)
      for (int k = 0; k < 21; ++k) {
        const auto it =
            std::find(rec.keypoints.names().begin(), rec.keypoints.names().end(), hand.Name(k));
        ASSERT_NE(it, rec.keypoints.names().end());
        const Detection2D& d =
            obs.at(t, static_cast<int>(c), static_cast<int>(it - rec.keypoints.names().begin()));
        if (S[k] <= 0) {
          EXPECT_TRUE(d.IsMissing());
          continue;
        }
        const Crop& q = crops[c][t];
        const double u = (X[k] - 32) * q.size / 64 + q.cx, v = (Y[k] - 32) * q.size / 64 + q.cy;
        const double err = std::hypot(d.u - u, d.v - v);
        worst = std::max(worst, err);
        EXPECT_LT(err, 0.5) << rec.rig[c].name() << " frame " << t << " keypoint " << hand.Name(k);
      }
  std::printf("onnx on renders: worst error %.4f px against the crops of the true hand boxes\n",
              worst);
}

}  // namespace
}  // namespace hb
