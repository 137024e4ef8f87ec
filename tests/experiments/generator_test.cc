// Another model as the synthetic generator (synthetic/generator.h,
// docs/synthetic.md "A different model as generator"): MyoSuite's MyoArm
// (../shared/data/myo_sim, skipped when absent) generates, the shipped model
// fits. The MyoArm tests print the measured numbers that docs/synthetic.md
// quotes. (In tests/experiments: the maps are YAML files, which only
// experiments/ reads.)

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "core/angles.h"
#include "core/kinematics.h"
#include "core/marker_map.h"
#include "experiments/builtin_plugins.h"
#include "experiments/cli.h"
#include "experiments/report_commands.h"
#include "experiments/experiment.h"
#include "experiments/yaml_config.h"
#include "synthetic/generator.h"
#include "synthetic/rigs.h"
#include "synthetic/trial.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

struct Fit {
  MarkerMap map;
  std::shared_ptr<KinematicModel> model;
};

const Fit& FitModel() {
  static const Fit* fit = [] {
    auto* f = new Fit;
    f->map = MarkerMap::FromConfig(LoadYamlFile(testing::SourcePath("models/arm_hand_right.map.yaml")));
    f->model = std::make_shared<KinematicModel>(
        KinematicModel::Load(testing::SourcePath("models/arm_hand_right.xml"), f->map));
    return f;
  }();
  return *fit;
}

std::string MyoArmPath() {
  const std::string dir = testing::SharedDataDir();
  if (dir.empty()) return "";
  const std::string p = dir + "/myo_sim/arm/myoarm.xml";
  return std::filesystem::exists(p) ? p : "";
}

std::string MapPath() {
  return testing::SourcePath("experiments/configs/generators/myoarm.map.yaml");
}

#define SKIP_WITHOUT_MYOARM()                                                  \
  if (MyoArmPath().empty()) GTEST_SKIP() << "../shared/data/myo_sim is absent"

const Generator& MyoArm() {
  static const Generator* g = new Generator(Generator::Load(
      MyoArmPath(), GeneratorMap::FromConfig(LoadYamlFile(MapPath())), *FitModel().model));
  return *g;
}

// The fit model's coordinates at the paper's letter posture (docs/synthetic.md
// "Tasks": plane 0, elevation 12, rotation 0, elbow 90, wrist 0, mid-prone),
// the hand relaxed (fingers 20/25/10, thumb 5/0/10/0/10), the thorax at the
// model's reference.
Eigen::VectorXd LetterPosture(const KinematicModel& fit) {
  Eigen::VectorXd q = fit.NeutralCoordinates();
  auto set = [&](const std::string& n, double deg) { q[fit.CoordinateIndex(n)] = DegToRad(deg); };
  set("shoulder_elevation", 12);
  set("elbow_flexion", 90);
  for (const char* d : {"index", "middle", "ring", "little"}) {
    set(std::string(d) + "_mcp_flexion", 20);
    set(std::string(d) + "_pip_flexion", 25);
    set(std::string(d) + "_dip_flexion", 10);
  }
  set("thumb_cmc_flexion", 5);
  set("thumb_mcp_flexion", 10);
  set("thumb_ip_flexion", 10);
  return q;
}

MarkerPoints GeneratorAt(const Generator& g, const Eigen::VectorXd& q) {
  const std::vector<double> values(q.data(), q.data() + q.size());
  const std::vector<double> scales(FitModel().model->num_scales(), 1.0);
  return g.Generate(values, 1, scales, {}).markers;
}

TEST(MarkerMapBodyOrigins, ABodyOriginIsAKeypointAtThatBodysPosition) {
  const Fit& fit = FitModel();
  std::vector<std::string> keypoints = fit.model->KeypointNames(), targets = keypoints;
  targets[fit.model->MarkerIndex("index_pip")] = "body:index_middle";
  targets[fit.model->MarkerIndex("wrist")] = "site:wrist";
  const MarkerMap map = MarkerMap::FromLists(keypoints, targets, {}, "arm_hand_28");
  const KinematicModel m = KinematicModel::Load(testing::SourcePath("models/arm_hand_right.xml"), map);
  const int j = m.MarkerIndex("index_pip");
  EXPECT_TRUE(m.markers()[j].body_origin);
  EXPECT_EQ(m.markers()[j].site, "body:index_middle");
  // The shipped model's index_pip site sits at the origin of index_middle.
  Eigen::VectorXd q = LetterPosture(*fit.model);
  const MarkerPoints a = m.Markers(q), b = fit.model->Markers(q);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_THAT(testing::ErrorOf([&] {
                targets[j] = "body:no_such_body";
                KinematicModel::Load(testing::SourcePath("models/arm_hand_right.xml"),
                                     MarkerMap::FromLists(keypoints, targets, {}, "arm_hand_28"));
              }),
              HasSubstr("no_such_body"));
  EXPECT_THAT(testing::ErrorOf([&] {
                targets[j] = "body:";
                MarkerMap::FromLists(keypoints, targets, {}, "arm_hand_28");
              }),
              HasSubstr("'body:' names no body"));
}

// The keypoints of MyoArm through the map against ours, at the reference pose
// and at the letter posture (both unscaled): the base alignment puts the
// glenohumeral centres together, and the hands are where the rigs look.
TEST(MyoArmGenerator, KeypointsAreNearOursAtTheLetterPosture) {
  SKIP_WITHOUT_MYOARM();
  const Fit& fit = FitModel();
  const Generator& g = MyoArm();
  const std::vector<std::string> names = fit.model->KeypointNames();
  for (const bool letter : {false, true}) {
    const Eigen::VectorXd q = letter ? LetterPosture(*fit.model) : fit.model->NeutralCoordinates();
    const MarkerPoints ours = fit.model->Markers(q), theirs = GeneratorAt(g, q);
    double hand_max = 0, arm_max = 0;
    std::printf("%s posture: distance MyoArm - ours (mm)\n", letter ? "letter" : "reference");
    for (size_t j = 0; j < names.size(); ++j) {
      const double d = (ours.row(j) - theirs.row(j)).norm() * 1000;
      std::printf("  %-14s %6.1f\n", names[j].c_str(), d);
      (j < 7 ? arm_max : hand_max) = std::max(j < 7 ? arm_max : hand_max, d);
    }
    // The hand's shape: each hand keypoint relative to the wrist.
    const int w = fit.model->MarkerIndex("wrist");
    double shape_max = 0;
    for (size_t j = 8; j < names.size(); ++j)
      shape_max = std::max(shape_max, ((ours.row(j) - ours.row(w)) - (theirs.row(j) - theirs.row(w))).norm() * 1000);
    std::printf("  max arm %.1f mm, max hand %.1f mm, max hand relative to the wrist %.1f mm\n",
                arm_max, hand_max, shape_max);
    EXPECT_LT(shape_max, 50);
    if (!letter) {
      EXPECT_NEAR((ours.row(0) - theirs.row(0)).norm(), 0, 1e-9);  // aligned: sternum
    }
    // A different arm: MyoArm's shoulders are narrower and its humerus
    // shorter (docs/synthetic.md), so the hand is about 10 cm from ours.
    EXPECT_LT(arm_max, 120);
    EXPECT_LT(hand_max, 150);
  }
}

// For every mapped coordinate: a +10 deg step of the fit coordinate moves the
// distal keypoint of MyoArm in the direction it moves ours (cosine > 0.7; the
// thumb CMC > 0.4): the signs of the map.
TEST(MyoArmGenerator, EachCoordinateMovesMyoArmAsItMovesOurs) {
  SKIP_WITHOUT_MYOARM();
  const Fit& fit = FitModel();
  const Generator& g = MyoArm();
  const Eigen::VectorXd q0 = LetterPosture(*fit.model);
  const MarkerPoints ours0 = fit.model->Markers(q0), theirs0 = GeneratorAt(g, q0);
  auto distal = [&](const std::string& c) {
    for (const char* d : {"thumb", "index", "middle", "ring", "little"})
      if (c.rfind(d, 0) == 0) return std::string(d) + "_tip";
    return std::string("middle_tip");
  };
  int checked = 0;
  for (const GeneratorCoordinate& c : g.map().coordinates) {
    if (c.joint.empty()) continue;
    Eigen::VectorXd q = q0;
    q[fit.model->CoordinateIndex(c.coordinate)] += DegToRad(10);
    const int j = fit.model->MarkerIndex(c.coordinate == "pronation" ? "thumb_tip" : distal(c.coordinate));
    const Eigen::Vector3d a = (fit.model->Markers(q).row(j) - ours0.row(j)).transpose();
    const Eigen::Vector3d b = (GeneratorAt(g, q).row(j) - theirs0.row(j)).transpose();
    const double cosine = a.dot(b) / (a.norm() * b.norm());
    std::printf("  %-26s -> %-15s |d| ours %5.1f mm, MyoArm %5.1f mm, cos %+.3f\n",
                c.coordinate.c_str(), c.joint.c_str(), a.norm() * 1000, b.norm() * 1000, cosine);
    // The thumb's CMC axes are oblique in MyoArm and orthogonal in ours:
    // their directions agree less (measured cosines about 0.5).
    const bool thumb_cmc = c.coordinate.rfind("thumb_cmc", 0) == 0;
    EXPECT_GT(cosine, thumb_cmc ? 0.4 : 0.7) << c.coordinate;
    ++checked;
  }
  EXPECT_EQ(checked, 27);
}

TEST(MyoArmGenerator, TrialsRecordRealisedAnglesAndAreBitIdentical) {
  SKIP_WITHOUT_MYOARM();
  const Fit& fit = FitModel();
  RigPresetOptions ro;
  ro.preset = "flir8";
  const Rig rig = MakeRig(ro).rig;
  SyntheticTrialOptions o;
  o.seed = 7;
  o.motion.duration_s = 2;
  o.generator = &MyoArm();
  o.anatomy.enabled = false;
  const SyntheticTrial a = GenerateSyntheticTrial(*fit.model, fit.map, rig, o);
  const SyntheticTrial b = GenerateSyntheticTrial(*fit.model, fit.map, rig, o);
  const GroundTruth& ga = *a.trial.ground_truth;
  const GroundTruth& gb = *b.trial.ground_truth;
  ASSERT_EQ(ga.keypoints_in_world.data().size(), gb.keypoints_in_world.data().size());
  EXPECT_EQ(0, std::memcmp(ga.keypoints_in_world.data().data(), gb.keypoints_in_world.data().data(),
                           ga.keypoints_in_world.data().size() * sizeof(double)));
  EXPECT_EQ(ga.occluded, gb.occluded);
  // Joint angles: the fit model's names; NaN where MyoArm lacks the motion.
  const int T = ga.keypoints_in_world.num_frames();
  const int Q = fit.model->num_coordinates();
  ASSERT_EQ(ga.joint_angles.size(), static_cast<size_t>(T) * Q);
  const int abd = fit.model->CoordinateIndex("thumb_mcp_abduction");
  const int elbow = fit.model->CoordinateIndex("elbow_flexion");
  for (int t = 0; t < T; ++t) {
    EXPECT_TRUE(std::isnan(ga.JointAngle(t, abd)));
    EXPECT_TRUE(std::isfinite(ga.JointAngle(t, elbow)));
  }
  // The recorded keypoints are MyoArm's kinematics, not ours: same motion,
  // different model.
  SyntheticTrialOptions own = o;
  own.generator = nullptr;
  const SyntheticTrial c = GenerateSyntheticTrial(*fit.model, fit.map, rig, own);
  double max_diff = 0;
  const auto& va = ga.keypoints_in_world.data();
  const auto& vc = c.trial.ground_truth->keypoints_in_world.data();
  for (size_t i = 0; i < va.size(); ++i) max_diff = std::max(max_diff, std::abs(va[i] - vc[i]));
  std::printf("  largest coordinate difference MyoArm vs own model: %.1f mm\n", max_diff * 1000);
  EXPECT_GT(max_diff, 0.005);
  // Occlusion by MyoArm's skin geoms: some keypoints hidden, most not, as by ours.
  auto fraction = [](const std::vector<uint8_t>& f) {
    double n = 0;
    for (uint8_t v : f) n += v;
    return f.empty() ? -1.0 : n / f.size();
  };
  std::printf("  occluded fraction: MyoArm %.3f, own model %.3f\n", fraction(ga.occluded),
              fraction(c.trial.ground_truth->occluded));
  EXPECT_GT(fraction(ga.occluded), 0.02);
  EXPECT_LT(fraction(ga.occluded), 0.6);
  // With anatomy variation the generator is MyoArm with tilted axes: hand
  // keypoints move, the trial is still deterministic.
  o.anatomy.enabled = true;
  const SyntheticTrial d = GenerateSyntheticTrial(*fit.model, fit.map, rig, o);
  EXPECT_FALSE(d.anatomy.hinges.empty());
  EXPECT_NE(d.trial.ground_truth->keypoints_in_world.data(), va);
}

// Writes a copy of the shipped map with one line replaced and loads it.
std::string LoadError(const std::string& from, const std::string& to) {
  testing::TempDir dir;
  std::string text = testing::ReadFile(MapPath());
  const size_t at = text.find(from);
  if (at == std::string::npos) return "test bug: '" + from + "' not in the map";
  text.replace(at, from.size(), to);
  const std::string path = dir.File("bad.map.yaml");
  testing::WriteFile(path, text);
  return testing::ErrorOf([&] {
    Generator::Load(MyoArmPath(), GeneratorMap::FromConfig(LoadYamlFile(path)), *FitModel().model);
  });
}

TEST(MyoArmGenerator, BadMapsAreClearErrors) {
  SKIP_WITHOUT_MYOARM();
  EXPECT_THAT(LoadError("index_tip: IFtip", "index_tip: IFtipp"),
              AllOf(HasSubstr("bad.map.yaml"), HasSubstr("index_tip"), HasSubstr("IFtipp")));
  EXPECT_THAT(LoadError("index_mcp: body:proxph2", "index_mcp: body:proxph9"),
              AllOf(HasSubstr("index_mcp"), HasSubstr("proxph9")));
  EXPECT_THAT(LoadError("  wrist_flexion: {joint: flexion, sign: 1}\n", ""),
              AllOf(HasSubstr("bad.map.yaml"), HasSubstr("'wrist_flexion'"), HasSubstr("no line")));
  EXPECT_THAT(LoadError("{joint: flexion, sign: 1}", "{joint: flexon, sign: 1}"),
              AllOf(HasSubstr("wrist_flexion"), HasSubstr("flexon"), HasSubstr("flexion")));
  EXPECT_THAT(LoadError("{joint: flexion, sign: 1}", "{joint: unrotscap_r3}"),
              HasSubstr("dependent"));
  EXPECT_THAT(LoadError("{joint: flexion, sign: 1}", "{joint: flexion, sign: 2}"),
              AllOf(HasSubstr("wrist_flexion.sign = 2"), HasSubstr("1 or -1")));
  EXPECT_THAT(LoadError("{joint: flexion, sign: 1}", "{joint: deviation}"),
              HasSubstr("mapped from two coordinates"));
  EXPECT_THAT(LoadError("  body: thorax", "  body: thorx"), HasSubstr("thorx"));
  EXPECT_THAT(LoadError("  body: thorax", "  body: humerus"),
              AllOf(HasSubstr("moves"), HasSubstr("humerus")));
  EXPECT_THAT(LoadError("    z: [0, -1, 0]", "    z: [0, 1, 0]"), HasSubstr("right-handed"));
  EXPECT_THAT(LoadError("  align: [sternum]", "  align: [sternm]"), HasSubstr("sternm"));
  EXPECT_THAT(LoadError("  fingers: [", "  digits: ["), HasSubstr("digits"));
  EXPECT_THAT(LoadError("coordinates:\n", "coordinates:\n  root_tx: none\n"),
              HasSubstr("free root joint"));
  EXPECT_THAT(LoadError("coordinates:\n", "coordinates:\n  elbow_flex: none\n"),
              AllOf(HasSubstr("elbow_flex"), HasSubstr("elbow_flexion")));
}

TEST(GeneratorOptions, TheGeneratorNeedsItsMapAndChangesOnlyItsTaskIds) {
  const Plugins plugins = MakeBuiltinPlugins();
  const std::string base =
      "name: g\nseed: 3\ndata: {subjects: 1, duration_s: 1}\n"
      "detectors: [{name: d, plugin: synthetic_error}]\nmethods: [{name: m, plugin: dlt}]\n";
  const ExpandedExperiment plain = ExpandTasks(ParseExperiment(ParseYamlString(base, "g.yaml"), plugins), plugins);
  std::string with = base;
  with.replace(with.find("duration_s: 1}"), 14,
               "duration_s: 1, generator: nowhere/a.xml, generator_map: nowhere/a.map.yaml}");
  const ExpandedExperiment other = ExpandTasks(ParseExperiment(ParseYamlString(with, "g.yaml"), plugins), plugins);
  ASSERT_EQ(plain.tasks.size(), other.tasks.size());
  EXPECT_NE(plain.tasks[0].id, other.tasks[0].id);
  EXPECT_THAT(plain.tasks[0].effective_config, Not(HasSubstr("generator")));
  EXPECT_THAT(other.tasks[0].trial_data_config, HasSubstr("generator_hash: \"missing missing\""));
  std::string half = base;
  half.replace(half.find("duration_s: 1}"), 14, "duration_s: 1, generator: a.xml}");
  EXPECT_THAT(testing::ErrorOf([&] { ParseExperiment(ParseYamlString(half, "g.yaml"), plugins); }),
              AllOf(HasSubstr("generator"), HasSubstr("generator_map")));
}

TEST(GeneratorOptions, TheMyoArmConfigRunsItsGenerator) {
  SKIP_WITHOUT_MYOARM();
  const Plugins plugins = MakeBuiltinPlugins();
  const ExperimentSpec spec = LoadExperiment(
      testing::SourcePath("experiments/configs/paper_table2_myoarm.yaml"), plugins);
  EXPECT_EQ(spec.data.generator.find("myo_sim/arm/myoarm.xml") != std::string::npos, true);
  const ExpandedExperiment e = ExpandTasks(spec, plugins);
  ASSERT_FALSE(e.tasks.empty());
  EXPECT_THAT(e.tasks[0].trial_data_config, Not(HasSubstr("missing")));
}

TEST(GeneratorOptions, AReportOfAGeneratedRunDrawsOverlaysOnBlankFramesAndSaysWhy) {
  SKIP_WITHOUT_MYOARM();
  // Renders would pose the fitted model in angles mapped back from MyoArm's
  // (one of them NaN): the report draws on blank frames instead of failing.
  testing::TempDir dir;
  const std::string yaml = StrCat(
      "name: g\nseed: 3\ndata: {source: synthetic, subjects: 1, trials_per_subject: 1, tasks: [A], "
      "duration_s: 0.2, rig: ring, num_cameras: 3, image_width: 160, image_height: 120, "
      "focal_px: 150, fps_hz: 30, generator: ", MyoArmPath(), ", generator_map: ", MapPath(),
      "}\ndetectors:\n  - {name: d, plugin: synthetic_error, preset: rtm_hand5}\n"
      "methods:\n  - {name: dlt, plugin: dlt}\n  - {name: robust, plugin: robust_triangulation}\n"
      "compare: {baseline: dlt}\n");
  testing::WriteFile(dir.File("g.yaml"), yaml);
  std::vector<std::string> args = {"handbench", "run", dir.File("g.yaml"), "-o", dir.File("out"),
                                   "-j", "1"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  ASSERT_EQ(RunCli(static_cast<int>(argv.size()), argv.data()), 0);
  ReportOptions o;
  o.out_dir = dir.File("report");
  o.overlay_video = false;
  std::ostringstream log;
  const ReportSummary summary = WriteReport(dir.File("out/results.h5"), o, log);
  EXPECT_THAT(Join(summary.notes, "\n"),
              AllOf(HasSubstr("overlays: cannot render trial"), HasSubstr("data.generator"),
                    HasSubstr("drawn on blank frames")));
}

}  // namespace
}  // namespace hb
