#include "experiments/experiment.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"
#include "experiments/yaml_config.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

const char* kBase =
    "name: t\n"
    "seed: 3\n"
    "data: {subjects: 2, tasks: [A], duration_s: 1, rig: ring, num_cameras: 4}\n"
    "detectors:\n"
    "  - {name: good, plugin: synthetic_error, preset: rtm_hand5}\n"
    "  - {name: bad, plugin: synthetic_error, preset: hrnet_onehand10k}\n"
    "methods:\n"
    "  - {name: dlt, plugin: dlt}\n"
    "  - {name: robust, plugin: robust_triangulation}\n";

ExperimentSpec Parse(const std::string& extra) {
  static const Plugins plugins = MakeBuiltinPlugins();
  return ParseExperiment(ParseYamlString(std::string(kBase) + extra, "exp.yaml"), plugins);
}

std::string ErrorOf(const std::string& text) {
  static const Plugins plugins = MakeBuiltinPlugins();
  try {
    ParseExperiment(ParseYamlString(text, "exp.yaml"), plugins);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Experiment, ExpandsTrialsDetectorsAndMethods) {
  const ExperimentSpec spec = Parse("");
  const ExpandedExperiment e = ExpandTasks(spec, MakeBuiltinPlugins());
  ASSERT_EQ(e.tasks.size(), 2u * 2u * 2u);  // subjects x detectors x methods
  EXPECT_EQ(e.tasks[0].trial_id, "s01_A_1");
  EXPECT_EQ(e.tasks[0].detector->name, "good");
  EXPECT_EQ(e.tasks[1].method->name, "robust");
  EXPECT_EQ(e.tasks[4].trial_id, "s02_A_1");
  std::set<std::string> ids;
  for (const TaskSpec& t : e.tasks) {
    EXPECT_EQ(t.id.size(), 16u);
    ids.insert(t.id);
  }
  EXPECT_EQ(ids.size(), e.tasks.size());
}

TEST(Experiment, TaskIdsDependOnEffectiveConfigOnly) {
  const auto a = ExpandTasks(Parse(""), MakeBuiltinPlugins());
  // Spelling out a default does not change the task.
  const std::string same =
      "name: t\nseed: 3\n"
      "data: {num_cameras: 4, rig: ring, duration_s: 1, tasks: [A], subjects: 2, fps_hz: 30}\n"
      "detectors:\n"
      "  - {plugin: synthetic_error, name: good, preset: rtm_hand5}\n"
      "  - {name: bad, plugin: synthetic_error, preset: hrnet_onehand10k}\n"
      "methods:\n  - {name: dlt, plugin: dlt}\n  - {name: robust, plugin: robust_triangulation}\n";
  const auto b = ExpandTasks(ParseExperiment(ParseYamlString(same, "other.yaml"),
                                             MakeBuiltinPlugins()),
                             MakeBuiltinPlugins());
  ASSERT_EQ(a.tasks.size(), b.tasks.size());
  for (size_t i = 0; i < a.tasks.size(); ++i) EXPECT_EQ(a.tasks[i].id, b.tasks[i].id);
  // A different seed is a different task.
  std::string other = kBase;
  other.replace(other.find("seed: 3"), 7, "seed: 4");
  const auto c = ExpandTasks(ParseExperiment(ParseYamlString(other, "x.yaml"), MakeBuiltinPlugins()),
                             MakeBuiltinPlugins());
  EXPECT_NE(a.tasks[0].id, c.tasks[0].id);
}

// The trial-data and detections configs are built from the structured
// config (not cut out of the YAML text): prefixes of the effective config,
// shared by the tasks that differ only in method (detections) or in detector
// and method (trial data).
TEST(Experiment, TrialDataAndDetectionConfigsAreFieldsOfTheTask) {
  const auto e = ExpandTasks(Parse(""), MakeBuiltinPlugins());
  for (const TaskSpec& t : e.tasks) {
    ASSERT_FALSE(t.trial_data_config.empty());
    EXPECT_EQ(t.effective_config.compare(0, t.trial_data_config.size(), t.trial_data_config), 0);
    EXPECT_EQ(t.effective_config.compare(0, t.detections_config.size(), t.detections_config), 0);
    EXPECT_LT(t.trial_data_config.size(), t.detections_config.size());
    EXPECT_THAT(t.trial_data_config, ::testing::Not(HasSubstr("detector:")));
    EXPECT_THAT(t.detections_config, HasSubstr("detector:"));
    EXPECT_THAT(t.detections_config, ::testing::Not(HasSubstr("method:")));
  }
  // Tasks 0 and 1: same trial and detector, methods dlt and robust.
  EXPECT_EQ(e.tasks[0].detections_config, e.tasks[1].detections_config);
  // Tasks 0 and 2: same trial, detectors good and bad.
  EXPECT_EQ(e.tasks[0].trial_data_config, e.tasks[2].trial_data_config);
  EXPECT_NE(e.tasks[0].detections_config, e.tasks[2].detections_config);
  // Another trial is other data.
  EXPECT_NE(e.tasks[0].trial_data_config, e.tasks[4].trial_data_config);
}

// The detections' seed key is the detector's plugin and options: not its
// label, not the data block (common random numbers when a data option
// changes), but every detector option (a different preset or seed is
// another realisation).
TEST(Experiment, DetectionSeedIgnoresTheDataBlockAndTheLabel) {
  const auto a = ExpandTasks(Parse(""), MakeBuiltinPlugins());
  std::string longer = kBase;
  longer.replace(longer.find("duration_s: 1"), 13, "duration_s: 2");
  longer.replace(longer.find("name: good"), 10, "name: renamed");
  const auto b = ExpandTasks(ParseExperiment(ParseYamlString(longer, "x.yaml"), MakeBuiltinPlugins()),
                             MakeBuiltinPlugins());
  ASSERT_EQ(a.tasks.size(), b.tasks.size());
  for (size_t i = 0; i < a.tasks.size(); ++i) {
    EXPECT_NE(a.tasks[i].detections_config, b.tasks[i].detections_config);
    EXPECT_EQ(a.tasks[i].detection_seed_config, b.tasks[i].detection_seed_config);
    EXPECT_THAT(a.tasks[i].detection_seed_config, HasSubstr("plugin: synthetic_error"));
    EXPECT_THAT(a.tasks[i].detection_seed_config, ::testing::Not(HasSubstr("subjects")));
  }
  // Detectors good (rtm_hand5) and bad (hrnet_onehand10k) on the same trial.
  EXPECT_NE(a.tasks[0].detection_seed_config, a.tasks[2].detection_seed_config);
  const auto c = ExpandTasks(Parse("sweep: {detectors.0.seed: [1, 2]}\n"), MakeBuiltinPlugins());
  std::vector<std::string> keys;
  for (const TaskSpec& t : c.tasks)
    if (t.detector->name == "good" && t.trial_id == "s01_A_1" && t.method->name == "dlt")
      keys.push_back(t.detection_seed_config);
  ASSERT_EQ(keys.size(), 2u);
  EXPECT_NE(keys[0], keys[1]);
}

// Anatomy spreads apply with anatomy_variation only; without it they would be
// ignored, so they are refused, and they do not enter the ideal world's ids.
TEST(Experiment, AnatomySpreadsNeedAnatomyVariation) {
  std::string text = kBase;
  const std::string data = "data: {subjects: 2, tasks: [A], duration_s: 1, rig: ring, num_cameras: 4";
  text.replace(text.find(data), data.size(), data + ", anatomy_variation: false, axis_tilt_sd_deg: 3");
  EXPECT_THAT(ErrorOf(text), HasSubstr("axis_tilt_sd_deg is set but anatomy_variation is false"));
  std::string ideal_text = text;
  ideal_text.replace(ideal_text.find(", axis_tilt_sd_deg: 3"), 21, "");
  text.replace(text.find("anatomy_variation: false"), 24, "anatomy_variation: true");
  EXPECT_EQ(ErrorOf(text), "");
  std::string bad = text;
  bad.replace(bad.find("axis_tilt_sd_deg: 3"), 19, "anatomy_joints: feet");
  EXPECT_THAT(ErrorOf(bad), HasSubstr("anatomy_joints"));
  // The realistic world is the default; its spreads are in the task ids, the
  // ideal world's ids leave them out.
  const auto by_default = ExpandTasks(Parse(""), MakeBuiltinPlugins());
  EXPECT_THAT(by_default.tasks[0].trial_data_config, HasSubstr("anatomy_variation: true"));
  EXPECT_THAT(by_default.tasks[0].trial_data_config, HasSubstr("axis_tilt_sd_deg: 5"));
  const auto ideal = ExpandTasks(
      ParseExperiment(ParseYamlString(ideal_text, "x.yaml"), MakeBuiltinPlugins()), MakeBuiltinPlugins());
  EXPECT_THAT(ideal.tasks[0].trial_data_config, HasSubstr("anatomy_variation: false"));
  EXPECT_THAT(ideal.tasks[0].trial_data_config, ::testing::Not(HasSubstr("axis_tilt_sd_deg")));
  const auto real = ExpandTasks(ParseExperiment(ParseYamlString(text, "x.yaml"), MakeBuiltinPlugins()),
                                MakeBuiltinPlugins());
  EXPECT_THAT(real.tasks[0].trial_data_config, HasSubstr("axis_tilt_sd_deg: 3"));
}

TEST(Experiment, TaskIdsDoNotDependOnTheWorkingDirectory) {
  const auto here = ExpandTasks(Parse(""), MakeBuiltinPlugins());
  const std::filesystem::path old = std::filesystem::current_path();
  std::filesystem::current_path("/");
  const auto root = ExpandTasks(Parse(""), MakeBuiltinPlugins());
  std::filesystem::current_path(old);
  ASSERT_EQ(here.tasks.size(), root.tasks.size());
  for (size_t i = 0; i < here.tasks.size(); ++i) EXPECT_EQ(here.tasks[i].id, root.tasks[i].id);
  // ... but they follow the model file's bytes, and a missing model is an error.
  EXPECT_THAT(ErrorOf(std::string(kBase) + "model: models/nope.xml\n"),
              HasSubstr("exp.yaml:10: models/nope.xml: no such file"));
}

TEST(Experiment, SweepsAreCartesianProducts) {
  const ExperimentSpec spec =
      Parse("sweep:\n  detectors.0.epe_px: [2, 4, 8]\n  data.duration_s: [1, 2]\n");
  const ExpandedExperiment e = ExpandTasks(spec, MakeBuiltinPlugins());
  ASSERT_EQ(e.points.size(), 6u);
  EXPECT_EQ(e.point_labels[0], "detectors.0.epe_px=2,data.duration_s=1");
  EXPECT_EQ(e.point_labels[5], "detectors.0.epe_px=8,data.duration_s=2");
  EXPECT_EQ(e.points[5].data.duration_s, 2);
  // Detector 1 ("bad") is not swept: its tasks are the same at the three
  // epe_px values and run once per duration. 6 points x 4 tasks of detector 0
  // + 2 durations x 4 tasks of detector 1.
  EXPECT_EQ(e.tasks.size(), 6u * 4u + 2u * 4u);
}

TEST(Experiment, UnknownKeysNameFileLineAndSuggest) {
  std::string err = ErrorOf(std::string(kBase) + "metrcs: {}\n");
  EXPECT_THAT(err, HasSubstr("exp.yaml:10: unknown key 'metrcs'"));
  EXPECT_THAT(err, HasSubstr("Did you mean 'metrics'?"));
  err = ErrorOf(std::string(kBase) + "metrics: {gc_tresholds_px: [5]}\n");
  EXPECT_THAT(err, HasSubstr("exp.yaml:10"));
  EXPECT_THAT(err, HasSubstr("Did you mean 'gc_thresholds_px'?"));
  // A plugin option.
  err = ErrorOf(std::string(kBase).replace(std::string(kBase).find("preset: rtm_hand5"), 17,
                                           "epe_pix: 3"));
  EXPECT_THAT(err, HasSubstr("exp.yaml:5"));
  EXPECT_THAT(err, HasSubstr("'epe_pix'"));
}

TEST(Experiment, WrongTypesUnknownPluginsAndMissingKeys) {
  std::string err = ErrorOf(std::string(kBase) + "metrics: {confidence_threshold: high}\n");
  EXPECT_THAT(err, HasSubstr("exp.yaml:10"));
  EXPECT_THAT(err, HasSubstr("'high'"));
  err = ErrorOf(std::string(kBase).replace(std::string(kBase).find("plugin: dlt"), 11,
                                           "plugin: dlq"));
  EXPECT_THAT(err, HasSubstr("exp.yaml:8"));
  EXPECT_THAT(err, HasSubstr("Unknown method 'dlq'"));
  EXPECT_THAT(err, HasSubstr("Did you mean 'dlt'?"));
  err = ErrorOf("name: t\ndetectors: []\n");
  EXPECT_THAT(err, HasSubstr("seed"));
  err = ErrorOf(std::string(kBase) + "compare: {baseline: two_stage}\n");
  EXPECT_THAT(err, HasSubstr("not one of the experiment's methods"));
  err = ErrorOf(std::string(kBase) + "compare: {tests: [paired_t, ttest]}\n");
  EXPECT_THAT(err, HasSubstr("CompareOptions::tests = 'ttest'. Violated constraint: tests in"));
  err = ErrorOf(std::string(kBase) + "data: {subjects: 0}\n");
  EXPECT_THAT(err, HasSubstr("duplicate key 'data'"));
}

// compare.factor: method (default), detector or a sweep axis; the baseline
// must be a level of that factor; metric names must say their direction.
TEST(Experiment, CompareFactorAndItsBaselineAreChecked) {
  EXPECT_EQ(Parse("").compare.factor, "method");
  EXPECT_EQ(Parse("").compare.correction, "holm");
  const ExperimentSpec d = Parse("compare: {factor: detector, baseline: good, correction: none}\n");
  EXPECT_EQ(d.compare.factor, "detector");
  EXPECT_EQ(d.compare.correction, "none");
  std::string err = ErrorOf(std::string(kBase) + "compare: {factor: detector, baseline: dlt}\n");
  EXPECT_THAT(err, HasSubstr("compare.baseline 'dlt' is not one of the experiment's detectors"));
  EXPECT_THAT(err, HasSubstr("good, bad"));
  err = ErrorOf(std::string(kBase) + "compare: {factor: data.rig, baseline: ring}\n");
  EXPECT_THAT(err, HasSubstr("compare.factor 'data.rig' is neither method, detector nor a sweep axis"));
  EXPECT_THAT(err, HasSubstr("Allowed: method, detector"));
  const ExperimentSpec s =
      Parse("compare: {factor: data.tremor_amplitude_deg, baseline: '0'}\nsweep: {data.tremor_amplitude_deg: [0, 0.2]}\n");
  EXPECT_EQ(s.compare.baseline, "0");
  err = ErrorOf(std::string(kBase) +
                "compare: {factor: data.tremor_amplitude_deg, baseline: '1'}\nsweep: {data.tremor_amplitude_deg: [0, 0.2]}\n");
  EXPECT_THAT(err, HasSubstr("not a value of the sweep axis data.tremor_amplitude_deg: 0, 0.2"));
  err = ErrorOf(std::string(kBase) + "compare: {correction: sidak}\n");
  EXPECT_THAT(err, HasSubstr("correction = 'sidak'"));
  err = ErrorOf(std::string(kBase) + "compare: {metrics: [pixel_mpjpe_mm, wobble]}\n");
  EXPECT_THAT(err, HasSubstr("compare metric 'wobble'"));
  EXPECT_THAT(err, HasSubstr("exp.yaml:"));
}

TEST(Experiment, RingOnlyDataKeysNeedTheRingRig) {
  std::string text = kBase;
  text.replace(text.find("rig: ring, num_cameras: 4"), 25, "rig: flir8, focal_px: 900");
  const std::string err = ErrorOf(text);
  EXPECT_THAT(err, HasSubstr("exp.yaml:3"));
  EXPECT_THAT(err, HasSubstr("DataOptions::focal_px is set but rig is 'flir8'"));
}

TEST(Experiment, BadSweepPathsAreErrors) {
  std::string err = ErrorOf(std::string(kBase) + "sweep: {detectors.5.epe_px: [1]}\n");
  EXPECT_THAT(err, HasSubstr("exp.yaml:10"));
  EXPECT_THAT(err, HasSubstr("has 2 entries"));
  err = ErrorOf(std::string(kBase) + "sweep: {detector.0.epe_px: [1]}\n");
  EXPECT_THAT(err, HasSubstr("Did you mean 'detectors'?"));
  err = ErrorOf(std::string(kBase) + "sweep: {detectors.0.epe_pix: [1]}\n");
  EXPECT_THAT(err, HasSubstr("'epe_pix'"));
  err = ErrorOf(std::string(kBase) + "sweep: {detectors.0.epe_px: [-1]}\n");
  EXPECT_THAT(err, HasSubstr("epe_px"));
  err = ErrorOf(std::string(kBase) + "sweep: {seed: [1, 2]}\n");
  EXPECT_THAT(err, HasSubstr("cannot be swept"));
}

TEST(Experiment, ShardsPartitionTheTasks) {
  const ExpandedExperiment e = ExpandTasks(Parse(""), MakeBuiltinPlugins());
  std::set<std::string> all;
  size_t total = 0;
  for (int k = 1; k <= 3; ++k) {
    for (const TaskSpec& t : ShardTasks(e.tasks, k, 3)) all.insert(t.id);
    total += ShardTasks(e.tasks, k, 3).size();
  }
  EXPECT_EQ(total, e.tasks.size());
  EXPECT_EQ(all.size(), e.tasks.size());
  EXPECT_EQ(ParseShard("2/4"), std::make_pair(2, 4));
  EXPECT_THROW(ParseShard("5/4"), Error);
  EXPECT_THROW(ParseShard("2-4"), Error);
  EXPECT_THROW(ParseShard("0/4"), Error);
}

}  // namespace
}  // namespace hb
