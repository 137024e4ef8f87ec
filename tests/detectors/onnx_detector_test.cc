// The `onnx` detector on tiny ONNX models written by
// tests/detectors/make_onnx_models.py (run here with Debian's /usr/bin/python3
// and python3-onnx; the tests skip, saying so, without them). The models'
// outputs encode known locations (constant SimCC bins and heatmaps built from
// their weights) or find a bright blob (column/row sums, the channel mean),
// so the decoded keypoints can be checked in original image pixels through
// box, crop, resize and decoding. Frames are folders of PNGs (lossless).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/error.h"
#include "core/keypoint_set.h"
#include "detectors/onnx_detector.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

constexpr int kW = 320, kH = 240;  // the test images, px

// A constant model's keypoint: location in input px and score (truth.txt).
struct Truth {
  double x, y, score;  // simcc_const
  double hx, hy;       // heatmap_const (same scores)
};

// The models, written once per test program.
class OnnxModels : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string out;
    if (testing::RunCommand("/usr/bin/python3 -c 'import onnx, numpy'", &out) != 0) {
      skip_ = "needs Debian's python3-onnx and python3-numpy for /usr/bin/python3: " + out;
      return;
    }
    dir_ = new testing::TempDir();
    const std::string cmd = "/usr/bin/python3 " +
                            testing::SourcePath("tests/detectors/make_onnx_models.py") + " " +
                            dir_->path();
    if (testing::RunCommand(cmd, &out) != 0) failed_ = "make_onnx_models.py failed: " + out;
  }
  void SetUp() override {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
    ASSERT_TRUE(failed_.empty()) << failed_;
  }
  static std::string Model(const std::string& name) { return dir_->File(name); }
  static std::vector<Truth> ReadTruth() {
    std::ifstream in(dir_->File("truth.txt"));
    std::vector<Truth> t;
    int k;
    Truth v;
    while (in >> k >> v.x >> v.y >> v.score >> v.hx >> v.hy) t.push_back(v);
    return t;
  }

  static inline testing::TempDir* dir_ = nullptr;
  static inline std::string skip_, failed_;
};

Rig OneCameraRig() {
  return Rig({Camera("cam", kW, kH, LensModel(), {300, 300, kW / 2.0, kH / 2.0},
                     RigidTransform())});
}

// A folder of `frames` PNGs; frame t is black with, when dots[t] is given, a
// Gaussian blob (sigma 2 px, peak 255) centred at dots[t] (image px).
std::string WriteFrames(const std::string& dir, int frames,
                        const std::vector<cv::Point2d>& dots = {}) {
  fs::create_directories(dir);
  for (int t = 0; t < frames; ++t) {
    cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(0, 0, 0));
    if (t < static_cast<int>(dots.size())) {
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
          const double r2 = std::pow(x - dots[t].x, 2) + std::pow(y - dots[t].y, 2);
          const uchar v = static_cast<uchar>(std::lround(255 * std::exp(-r2 / (2 * 2.0 * 2.0))));
          img.at<cv::Vec3b>(y, x) = cv::Vec3b(v, v, v);
        }
    }
    char name[32];
    std::snprintf(name, sizeof(name), "/frame_%04d.png", t);
    cv::imwrite(dir + name, img);
  }
  return dir;
}

// A CSV of box detections: per frame the two corners a and b of camera cam.
std::string WriteBoxes(const std::string& path, const std::vector<cv::Point2d>& a,
                       const std::vector<cv::Point2d>& b) {
  std::ostringstream s;
  s.precision(17);
  s << "frame,camera,keypoint,u,v,confidence\n";
  for (size_t t = 0; t < a.size(); ++t) {
    s << t << ",cam,a," << a[t].x << "," << a[t].y << ",0.9\n";
    s << t << ",cam,b," << b[t].x << "," << b[t].y << ",0.9\n";
  }
  testing::WriteFile(path, s.str());
  return path;
}

OnnxDetectorOptions Options(const std::string& model, const std::string& boxes) {
  OnnxDetectorOptions o;
  o.model = model;
  o.input_width = o.input_height = 64;
  o.box_format = "csv";
  o.box_path = boxes;
  o.box_file_keypoints = {"a", "b"};
  o.box_dilation_px = 10;
  o.progress = false;
  return o;
}

DetectorInput Input(const Rig& rig, const KeypointSet& set, const std::string& frames,
                    int num_frames) {
  DetectorInput in;
  in.rig = &rig;
  in.keypoints = &set;
  in.trial_id = "trial";
  in.video_paths = {frames};
  in.num_frames = num_frames;
  return in;
}

// The constant models: box corners a, b per frame (moving with t); the crop
// computed here by hand from the rules in detectors/onnx_detector.h (dilate
// 10 px, pad 1.25, square), not with MakeCrop.
struct ConstantCase {
  std::vector<cv::Point2d> a, b;
};
ConstantCase Boxes(int frames) {
  ConstantCase c;
  for (int t = 0; t < frames; ++t) {
    c.a.emplace_back(100 + 7 * t, 150 - 5 * t);
    c.b.emplace_back(140 + 7 * t, 180 - 5 * t);
  }
  return c;
}
// Input px -> image px for frame t of Boxes(): the dilated box is
// [90 + 7t, 140 - 5t]..[150 + 7t, 190 - 5t] (60 x 50), padded 75 x 62.5,
// squared to 75 x 75 around its centre (120 + 7t, 165 - 5t): 64 input px
// are 75 image px.
cv::Point2d ConstantToImage(double x_in, double y_in, int t) {
  return {(x_in - 32) * 75.0 / 64.0 + 120 + 7 * t, (y_in - 32) * 75.0 / 64.0 + 165 - 5 * t};
}

// The largest sample of a Gaussian of `sigma` bins centred at c on the
// integer bins: the score a constant model's output peaks at.
double SampledPeak(double c, double sigma) {
  const double d = std::abs(c - std::round(c));
  return std::exp(-d * d / (2 * sigma * sigma));
}

double CheckConstant(const Observations2D& obs, const std::vector<Truth>& truth, int frames,
                     bool heatmap) {
  double worst = 0;
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < 21; ++k) {
      const Detection2D& d = obs.at(t, 0, k);
      if (truth[k].score <= 0) {
        EXPECT_TRUE(d.IsMissing()) << "keypoint " << k << " has no positive score";
        continue;
      }
      const double tx = heatmap ? truth[k].hx : truth[k].x, ty = heatmap ? truth[k].hy : truth[k].y;
      const cv::Point2d want = ConstantToImage(tx, ty, t);
      const double err = std::hypot(d.u - want.x, d.v - want.y);
      worst = std::max(worst, err);
      EXPECT_LT(err, 0.5) << "frame " << t << " keypoint " << k << ": (" << d.u << ", " << d.v
                          << ") want (" << want.x << ", " << want.y << ")";
      if (heatmap) {
        // The heatmap's largest sample: the peak times the Gaussian at the
        // nearest grid point (sigma 1.5, stride 4).
        const double dx = tx / 4 - std::round(tx / 4), dy = ty / 4 - std::round(ty / 4);
        EXPECT_NEAR(d.confidence, truth[k].score * std::exp(-(dx * dx + dy * dy) / (2 * 2.25)),
                    1e-6);
      } else {
        // min over the axes of the sampled peaks (sigma 2 bins, 2 bins per px).
        EXPECT_NEAR(d.confidence,
                    truth[k].score * std::min(SampledPeak(2 * tx, 2), SampledPeak(2 * ty, 2)),
                    1e-6);
      }
    }
  return worst;
}

TEST_F(OnnxModels, SimccConstantOutputsLandOnTheirLocationsInImagePixels) {
  testing::TempDir dir;
  const Rig rig = OneCameraRig();
  const KeypointSet& hand = KeypointSet::Builtin("hand_21");
  const ConstantCase c = Boxes(3);
  const OnnxDetector det(Options(Model("simcc_const.onnx"), WriteBoxes(dir.File("b.csv"), c.a, c.b)));
  const Observations2D obs = det.Detect(Input(rig, hand, WriteFrames(dir.File("f"), 3), 3));
  const double worst = CheckConstant(obs, ReadTruth(), 3, false);
  std::printf("simcc constant model: worst decoding error %.4f px\n", worst);
  RecordProperty("worst_error_px", std::to_string(worst));
}

TEST_F(OnnxModels, HeatmapConstantOutputsLandOnTheirLocationsWithDark) {
  testing::TempDir dir;
  const Rig rig = OneCameraRig();
  const KeypointSet& hand = KeypointSet::Builtin("hand_21");
  const ConstantCase c = Boxes(3);
  OnnxDetectorOptions o = Options(Model("heatmap_const.onnx"), WriteBoxes(dir.File("b.csv"), c.a, c.b));
  o.heatmap_refine = "dark";
  const Observations2D obs = OnnxDetector(o).Detect(Input(rig, hand, WriteFrames(dir.File("f"), 3), 3));
  const double worst = CheckConstant(obs, ReadTruth(), 3, true);
  std::printf("heatmap constant model (stride 4, dark): worst decoding error %.4f px\n", worst);
  RecordProperty("worst_error_px", std::to_string(worst));
  // Without refinement the argmax alone is off by up to half a heatmap pixel
  // (2 input px here): the refinement is what the 0.5 px above needs.
  o.heatmap_refine = "none";
  const Observations2D coarse =
      OnnxDetector(o).Detect(Input(rig, hand, dir.File("f"), 3));
  double worst_coarse = 0;
  const std::vector<Truth> truth = ReadTruth();
  for (int k = 0; k < 20; ++k) {
    const cv::Point2d want = ConstantToImage(truth[k].hx, truth[k].hy, 0);
    worst_coarse = std::max(worst_coarse, std::hypot(coarse.at(0, 0, k).u - want.x,
                                                     coarse.at(0, 0, k).v - want.y));
  }
  EXPECT_GT(worst_coarse, 0.5);
}

// A blob at a sub-pixel place inside boxes that are not centred on it, small
// (crop enlarged) and large (crop reduced): every keypoint on the blob.
// `fine_crops`: boxes whose crops are at most 75 image px for the 64 input px
// (scale >= 0.85): the quarter offset is exact only to 0.25 px per axis, 0.35
// input px, so it needs 0.35 / 0.5 = 0.71 input px per image px or more.
void CheckBlob(const std::string& model, const std::string& refine, const std::string& tag,
               bool fine_crops = false) {
  testing::TempDir dir;
  const Rig rig = OneCameraRig();
  const KeypointSet& hand = KeypointSet::Builtin("hand_21");
  const std::vector<cv::Point2d> dots = {{131.3, 118.7}, {180.6, 90.2}, {75.45, 160.85}};
  // Box corners: frame 0 a small box (40 x 30 before dilation: 64 input px
  // are 75 image px), frame 1 a larger one (70 x 55: 112.5 image px), frame
  // 2 off-centre (50 x 20: 87.5 image px). A crop of more than 2 x 64 image
  // px would put SimCC's 1/2-input-px grid beyond 0.5 image px.
  std::vector<cv::Point2d> a = {{120, 110}, {150, 60}, {60, 150}};
  std::vector<cv::Point2d> b = {{160, 140}, {220, 115}, {110, 170}};
  if (fine_crops) {
    // 40 x 30 (75 image px), 30 x 30 (62.5), 35 x 20 (68.75).
    a = {{120, 110}, {165, 75}, {60, 150}};
    b = {{160, 140}, {195, 105}, {95, 170}};
  }
  OnnxDetectorOptions o = Options(model, WriteBoxes(dir.File("b.csv"), a, b));
  o.heatmap_refine = refine;
  // Input in [0, 1]: heatmaps peak at most at 1, as a trained model's do
  // (DARK clips the blurred heatmap to [1e-3, 50] before its log).
  o.mean = {0, 0, 0};
  o.stdev = {255, 255, 255};
  const std::string frames = WriteFrames(dir.File("f"), 3, dots);
  const Observations2D obs = OnnxDetector(o).Detect(Input(rig, hand, frames, 3));
  double worst = 0;
  for (int t = 0; t < 3; ++t)
    for (int k = 0; k < 21; ++k) {
      const Detection2D& d = obs.at(t, 0, k);
      ASSERT_FALSE(d.IsMissing()) << "frame " << t << " keypoint " << k;
      const double err = std::hypot(d.u - dots[t].x, d.v - dots[t].y);
      worst = std::max(worst, err);
      EXPECT_LT(err, 0.5) << tag << " frame " << t << " keypoint " << k << ": (" << d.u << ", "
                          << d.v << ") want (" << dots[t].x << ", " << dots[t].y << ")";
    }
  std::printf("%s: worst error on the blob %.4f px\n", tag.c_str(), worst);
  // Batches of 1 and of 3 give the same numbers.
  o.batch_size = 1;
  const Observations2D one = OnnxDetector(o).Detect(Input(rig, hand, frames, 3));
  for (size_t i = 0; i < obs.data().size(); ++i) {
    EXPECT_EQ(obs.data()[i].u, one.data()[i].u);
    EXPECT_EQ(obs.data()[i].v, one.data()[i].v);
  }
}

TEST_F(OnnxModels, SimccFindsABrightBlobThroughCropAndResize) {
  CheckBlob(Model("simcc_dot.onnx"), "quarter_offset", "simcc bright blob");
}

TEST_F(OnnxModels, HeatmapFindsABrightBlobWithQuarterOffset) {
  CheckBlob(Model("heatmap_dot.onnx"), "quarter_offset", "heatmap bright blob (quarter offset)",
            /*fine_crops=*/true);
}

TEST_F(OnnxModels, HeatmapFindsABrightBlobWithDark) {
  CheckBlob(Model("heatmap_dot.onnx"), "dark", "heatmap bright blob (dark)");
}

TEST_F(OnnxModels, MapsTheModelKeypointsOntoTheExperimentsSetByName) {
  testing::TempDir dir;
  const Rig rig = OneCameraRig();
  // arm_hand_28: 7 arm points (not in the model: missing), then hand_21.
  const KeypointSet& set = KeypointSet::ArmHand28();
  const ConstantCase c = Boxes(1);
  const OnnxDetector det(Options(Model("simcc_const.onnx"), WriteBoxes(dir.File("b.csv"), c.a, c.b)));
  const Observations2D obs = det.Detect(Input(rig, set, WriteFrames(dir.File("f"), 1), 1));
  const KeypointSet& hand = KeypointSet::Builtin("hand_21");
  const std::vector<Truth> truth = ReadTruth();
  for (int j = 0; j < set.size(); ++j) {
    const auto it = std::find(hand.names().begin(), hand.names().end(), set.Name(j));
    const int k = it == hand.names().end() ? -1 : static_cast<int>(it - hand.names().begin());
    if (k < 0 || truth[k].score <= 0) {
      EXPECT_TRUE(obs.at(0, 0, j).IsMissing()) << set.Name(j);
      continue;
    }
    const cv::Point2d want = ConstantToImage(truth[k].x, truth[k].y, 0);
    EXPECT_LT(std::hypot(obs.at(0, 0, j).u - want.x, obs.at(0, 0, j).v - want.y), 0.5)
        << set.Name(j);
  }
}

TEST_F(OnnxModels, TracksThePreviousFrameWhereTheBoxDetectorHasNothing) {
  testing::TempDir dir;
  const Rig rig = OneCameraRig();
  const KeypointSet& hand = KeypointSet::Builtin("hand_21");
  // Boxes for frame 0 only; the blob moves 3 px a frame.
  const std::vector<cv::Point2d> dots = {{150.2, 120.4}, {153.2, 121.4}, {156.2, 122.4}};
  OnnxDetectorOptions o = Options(Model("heatmap_dot.onnx"),
                                  WriteBoxes(dir.File("b.csv"), {{130, 100}}, {{170, 140}}));
  o.mean = {0, 0, 0};
  o.stdev = {1, 1, 1};
  o.box_min_confidence = 0.5;
  const std::string frames = WriteFrames(dir.File("f"), 3, dots);
  std::vector<std::string> notes;
  const Observations2D obs = OnnxDetector(o).DetectWithNotes(Input(rig, hand, frames, 3), &notes);
  for (int t = 0; t < 3; ++t)
    EXPECT_LT(std::hypot(obs.at(t, 0, 0).u - dots[t].x, obs.at(t, 0, 0).v - dots[t].y), 0.5)
        << "frame " << t;
  ASSERT_FALSE(notes.empty());
  EXPECT_THAT(notes[0], HasSubstr("1 from the box detector, 0 reprojected, 2 tracked"));
  o.box_track = false;
  const Observations2D untracked = OnnxDetector(o).Detect(Input(rig, hand, frames, 3));
  EXPECT_FALSE(untracked.at(0, 0, 0).IsMissing());
  EXPECT_TRUE(untracked.at(1, 0, 0).IsMissing());
}

TEST_F(OnnxModels, ACameraThatLostTheHandTakesItsBoxFromTheOtherCamerasPreviousFrame) {
  // Three pinhole cameras 1 m behind the plane z = 0, 0.1 m apart, looking
  // along +z at a point that moves 1 cm in x and 0.5 cm in y a frame: its
  // blob moves 3 px right and 1.5 px down a frame in every camera.
  testing::TempDir dir;
  std::vector<Camera> cams;
  for (int k = 0; k < 3; ++k)
    cams.emplace_back(StrCat("c", k + 1), kW, kH, LensModel(),
                      std::vector<double>{300, 300, kW / 2.0, kH / 2.0},
                      RigidTransform({0, 0, 0}, {-0.1 * (k - 1), 0, 1}));
  const Rig rig(cams);
  const auto point = [](int t) { return Eigen::Vector3d(0.01 * t, 0.005 * t, 0); };
  std::vector<std::string> videos;
  std::ostringstream boxes;
  boxes << "frame,camera,keypoint,u,v,confidence\n";
  std::vector<std::vector<cv::Point2d>> dots(3);
  for (int k = 0; k < 3; ++k) {
    for (int t = 0; t < 3; ++t) {
      const Eigen::Vector2d px = rig[k].Project(point(t));
      dots[k].emplace_back(px.x(), px.y());
      // The box detector sees the hand in c1 and c2 always, in c3 at frame 0 only.
      if (k < 2 || t == 0)
        boxes << t << ",c" << k + 1 << ",a," << px.x() - 20 << "," << px.y() - 20 << ",0.9\n"
              << t << ",c" << k + 1 << ",b," << px.x() + 20 << "," << px.y() + 20 << ",0.9\n";
    }
    videos.push_back(WriteFrames(dir.File(StrCat("f", k + 1)), 3, dots[k]));
  }
  testing::WriteFile(dir.File("boxes.csv"), boxes.str());
  OnnxDetectorOptions o = Options(Model("heatmap_dot.onnx"), dir.File("boxes.csv"));
  o.mean = {0, 0, 0};
  o.stdev = {1, 1, 1};
  o.box_min_confidence = 0.5;
  o.box_track = false;
  o.box_reproject = true;
  const KeypointSet& hand = KeypointSet::Builtin("hand_21");
  DetectorInput in = Input(rig, hand, videos[0], 3);
  in.video_paths = videos;
  std::vector<std::string> notes;
  const Observations2D obs = OnnxDetector(o).DetectWithNotes(in, &notes);
  for (int k = 0; k < 3; ++k)
    for (int t = 0; t < 3; ++t)
      EXPECT_LT(std::hypot(obs.at(t, k, 0).u - dots[k][t].x, obs.at(t, k, 0).v - dots[k][t].y),
                0.5)
          << "camera " << k << " frame " << t;
  ASSERT_FALSE(notes.empty());
  EXPECT_THAT(notes[0], AllOf(HasSubstr("c2: 3 from the box detector, 0 reprojected"),
                              HasSubstr("c3: 1 from the box detector, 2 reprojected, 0 tracked")));
  // Without it (and without tracking) c3 has nothing after frame 0.
  o.box_reproject = false;
  const Observations2D lost = OnnxDetector(o).DetectWithNotes(in, nullptr);
  EXPECT_FALSE(lost.at(0, 2, 0).IsMissing());
  EXPECT_TRUE(lost.at(1, 2, 0).IsMissing());
  EXPECT_TRUE(lost.at(2, 2, 0).IsMissing());
  EXPECT_FALSE(lost.at(2, 1, 0).IsMissing());
}

TEST_F(OnnxModels, ResourcePathsAreTheModelAndTheBoxFiles) {
  testing::TempDir dir;
  const Rig rig = OneCameraRig();
  OnnxDetectorOptions o = Options("simcc_const.onnx", "boxes/{camera}.csv");
  DetectorInput in;
  in.rig = &rig;
  in.source_path = "/data/trial";
  in.config_dir = dir_->path();
  EXPECT_EQ(OnnxDetector(o).ResourcePaths(in),
            (std::vector<std::string>{Model("simcc_const.onnx"), "/data/trial/boxes/cam.csv"}));
}

// ---- bad input ---------------------------------------------------------------

class OnnxBadInput : public OnnxModels {
 protected:
  void SetUp() override {
    OnnxModels::SetUp();
    if (IsSkipped()) return;
    const ConstantCase c = Boxes(3);
    boxes_ = WriteBoxes(dir.File("b.csv"), c.a, c.b);
    frames_ = WriteFrames(dir.File("f"), 3);
  }
  std::string Error(const OnnxDetectorOptions& o, int frames = 3, std::string video = "") {
    return testing::ErrorOf([&] {
      OnnxDetector(o).Detect(
          Input(rig, KeypointSet::Builtin("hand_21"), video.empty() ? frames_ : video, frames));
    });
  }
  testing::TempDir dir;
  Rig rig = OneCameraRig();
  std::string boxes_, frames_;
};

TEST_F(OnnxBadInput, AModelThatIsNotOnnxIsNamed) {
  EXPECT_THAT(Error(Options(Model("not_onnx.onnx"), boxes_)),
              AllOf(HasSubstr(Model("not_onnx.onnx")), HasSubstr("not an ONNX model")));
  EXPECT_THAT(Error(Options(dir.File("absent.onnx"), boxes_)),
              AllOf(HasSubstr(dir.File("absent.onnx")), HasSubstr("no such file")));
}

TEST_F(OnnxBadInput, AnInputSizeTheModelDoesNotAcceptNamesModelSizeAndFrames) {
  OnnxDetectorOptions o = Options(Model("simcc_const.onnx"), boxes_);
  o.input_width = o.input_height = 96;
  EXPECT_THAT(Error(o), AllOf(HasSubstr(Model("simcc_const.onnx")),
                              HasSubstr("does not accept input [3, 3, 96, 96]"),
                              HasSubstr("frames 0..2 of " + frames_)));
}

TEST_F(OnnxBadInput, OutputsOfAnUnexpectedShapeAreNamed) {
  EXPECT_THAT(Error(Options(Model("simcc_k20.onnx"), boxes_)),
              AllOf(HasSubstr(Model("simcc_k20.onnx")), HasSubstr("has shape [3, 20, 128]"),
                    HasSubstr("expected [3, 21, 128]"), HasSubstr("frame 0")));
  // A SimCC model read as heatmaps: 2 outputs where 1 is needed.
  OnnxDetectorOptions o = Options(Model("simcc_const.onnx"), boxes_);
  o.decoder = "heatmap";
  EXPECT_THAT(Error(o), AllOf(HasSubstr("has 2 outputs"), HasSubstr("decoder heatmap needs 1")));
  // A split ratio that does not match the outputs' length.
  o = Options(Model("simcc_const.onnx"), boxes_);
  o.simcc_split_ratio = 3;
  EXPECT_THAT(Error(o), AllOf(HasSubstr("output 'simcc_x' has shape [3, 21, 128]"),
                              HasSubstr("expected [3, 21, 192]")));
}

TEST_F(OnnxBadInput, AVideoThatCannotBeOpenedOrEndsEarlyIsNamedWithTheFrame) {
  const OnnxDetectorOptions o = Options(Model("simcc_const.onnx"), boxes_);
  EXPECT_THAT(Error(o, 3, dir.File("absent.avi")),
              AllOf(HasSubstr(dir.File("absent.avi")), HasSubstr("no such video file")));
  testing::WriteFile(dir.File("text.avi"), "not a video\n");
  EXPECT_THAT(Error(o, 3, dir.File("text.avi")),
              AllOf(HasSubstr(dir.File("text.avi")), HasSubstr("cannot open")));
  // The trial has 5 frames, the folder 3 (the box CSV is padded to 5 frames).
  const ConstantCase c = Boxes(5);
  const OnnxDetectorOptions five = Options(Model("simcc_const.onnx"),
                                           WriteBoxes(dir.File("b5.csv"), c.a, c.b));
  EXPECT_THAT(Error(five, 5), AllOf(HasSubstr(frames_), HasSubstr("ends after 3 frames"),
                                    HasSubstr("the trial has 5"), HasSubstr("frame 3")));
  // A recording's count is the longest video's (estimated): a camera whose
  // video is shorter has empty frames after its end, and the notes say so.
  DetectorInput in = Input(rig, KeypointSet::Builtin("hand_21"), frames_, 5);
  in.num_frames_estimated = true;
  std::vector<std::string> notes;
  const Observations2D obs = OnnxDetector(five).DetectWithNotes(in, &notes);
  ASSERT_EQ(obs.num_frames(), 5);
  EXPECT_FALSE(obs.at(2, 0, 0).IsMissing());
  EXPECT_TRUE(obs.at(3, 0, 0).IsMissing());
  EXPECT_TRUE(obs.at(4, 0, 0).IsMissing());
  ASSERT_FALSE(notes.empty());
  EXPECT_THAT(notes[0], AllOf(HasSubstr(frames_ + " ends after 3 frames of the trial's 5"),
                              HasSubstr("frames 3..4 are empty")));
}

TEST_F(OnnxBadInput, ABoxOutsideTheImageIsSkippedAndCountedOrAnError) {
  // Frame 1's box lies beyond the right edge; frame 2's straddles it.
  OnnxDetectorOptions o = Options(Model("simcc_const.onnx"),
                                  WriteBoxes(dir.File("out.csv"), {{100, 100}, {500, 100}, {300, 100}},
                                             {{140, 140}, {540, 140}, {340, 140}}));
  std::vector<std::string> notes;
  const Observations2D obs = OnnxDetector(o).DetectWithNotes(
      Input(rig, KeypointSet::Builtin("hand_21"), frames_, 3), &notes);
  EXPECT_FALSE(obs.at(0, 0, 0).IsMissing());
  EXPECT_TRUE(obs.at(1, 0, 0).IsMissing());
  EXPECT_FALSE(obs.at(2, 0, 0).IsMissing());
  ASSERT_FALSE(notes.empty());
  EXPECT_THAT(notes[0], HasSubstr("1 clamped to the image, 1 outside it"));
  o.box_outside = "error";
  EXPECT_THAT(Error(o), AllOf(HasSubstr(frames_ + " frame 1"), HasSubstr("lies outside the 320x240"),
                              HasSubstr("box_outside: skip")));
}

TEST(OnnxDetectorOptions, BadOptionsNameFieldAndRule) {
  OnnxDetectorOptions o;
  o.model = "m.onnx";
  o.box_path = "b.csv";
  o.box_format = "csv";
  o.box_file_keypoints = {"a", "b"};
  o.box_keypoints = {"c"};
  EXPECT_THAT(testing::ErrorOf([&] { o.Check(); }),
              AllOf(HasSubstr("box_keypoints: 'c'"), HasSubstr("a, b")));
  o.box_keypoints = {};
  o.mean = {1, 2};
  EXPECT_THAT(testing::ErrorOf([&] { o.Check(); }), HasSubstr("OnnxDetectorOptions::mean has 2"));
  o.mean = {0, 0, 0};
  o.dark_blur_kernel = 4;
  EXPECT_THAT(testing::ErrorOf([&] { o.Check(); }), HasSubstr("dark_blur_kernel = 4"));
}

}  // namespace
}  // namespace hb
