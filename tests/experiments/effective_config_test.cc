// The effective experiment (every default filled in) recorded in the merged
// results' /meta next to the experiment as written.

#include "experiments/effective_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "experiments/cli.h"
#include "experiments/builtin_plugins.h"
#include "experiments/yaml_config.h"
#include "results/hdf5_store.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

std::vector<std::string> TaskIds(const ExperimentSpec& spec, const Plugins& plugins) {
  std::vector<std::string> ids;
  for (const TaskSpec& t : ExpandTasks(spec, plugins).tasks) ids.push_back(t.id);
  return ids;
}

// Parsed back, the effective experiment is the same experiment: the same
// tasks (task ids hash each task's effective config), and its own effective
// form is itself.
TEST(EffectiveExperimentYaml, ParsesBackToTheSameTasks) {
  const Plugins plugins = MakeBuiltinPlugins();
  for (const char* file :
       {"experiments/configs/quickstart.yaml", "experiments/configs/detector_noise_sweep.yaml",
        "tests/data/recordings/fixture.yaml"}) {
    SCOPED_TRACE(file);
    const ExperimentSpec spec = LoadExperiment(testing::SourcePath(file), plugins);
    const std::string text = EffectiveExperimentYaml(spec);
    const ExperimentSpec again = ParseExperiment(ParseYamlString(text, spec.file), plugins);
    EXPECT_EQ(TaskIds(again, plugins), TaskIds(spec, plugins));
    EXPECT_EQ(EffectiveExperimentYaml(again), text);
  }
}

TEST(EffectiveExperimentYaml, FillsDefaultsAndKeepsOnlyTheSourcesDataKeys) {
  const Plugins plugins = MakeBuiltinPlugins();
  const ExperimentSpec spec =
      ParseExperiment(ParseYamlString("name: e\nseed: 4\ndata: {subjects: 1}\n"
                                      "detectors: [{name: d, plugin: synthetic_error}]\n"
                                      "methods: [{name: m, plugin: dlt}]\n",
                                      "e.yaml"),
                      plugins);
  const std::string text = EffectiveExperimentYaml(spec);
  // Defaults the file does not write: the data source, the rig preset,
  // the method's and the metrics' options, the comparison.
  EXPECT_THAT(text, HasSubstr("source: synthetic"));
  EXPECT_THAT(text, HasSubstr("rig: flir8"));
  EXPECT_THAT(text, HasSubstr("min_confidence"));
  EXPECT_THAT(text, HasSubstr("confidence_threshold"));
  EXPECT_THAT(text, HasSubstr("compare:"));
  // Recordings keys are not part of a synthetic experiment; no sweep given.
  EXPECT_THAT(text, Not(HasSubstr("video_check")));
  EXPECT_THAT(text, Not(HasSubstr("sweep")));
}

// handbench run: /meta/config is the file as written, /meta/effective_config
// the effective experiment.
TEST(EffectiveExperimentYaml, IsRecordedInTheMergedResults) {
  testing::TempDir dir;
  const std::string file = testing::SourcePath("tests/data/recordings/fixture.yaml");
  std::vector<std::string> args = {"handbench", "run", file, "-o", dir.File("out")};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  ASSERT_EQ(RunCli(static_cast<int>(argv.size()), argv.data()), 0);
  const ExperimentSpec spec = LoadExperiment(file, MakeBuiltinPlugins());
  const ResultFile f = ResultFile::Open(dir.File("out/results.h5"));
  EXPECT_EQ(f.ReadMeta().config_yaml, spec.root.ToYaml());
  EXPECT_EQ(f.ReadEffectiveConfig(), EffectiveExperimentYaml(spec));
  EXPECT_THAT(f.ReadEffectiveConfig(), HasSubstr("video_check: error"));  // a default
}

}  // namespace
}  // namespace hb
