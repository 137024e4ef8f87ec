// The malformed-input corpus (docs/reliability.md "Malformed inputs"): every
// file under tests/bad_inputs/ goes through its reader in-process, and the
// outcome must be the one tests/bad_inputs/expected.tsv names: an hb::Error
// whose message names the file and contains the expected text, or accepted
// with a summary of what was read that contains it. Any other exception is a
// failure (a crash ends the test). HDF5 results are made broken here from a
// good file, and the directory-for-a-file cases are made here too (neither
// is a file git can hold).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.h"
#include "core/keypoint_set.h"
#include "core/kinematics.h"
#include "core/marker_map.h"
#include "core/rig_io.h"
#include "detectors/precomputed.h"
#include "experiments/experiment.h"
#include "experiments/builtin_plugins.h"
#include "experiments/report_commands.h"
#include "experiments/run_commands.h"
#include "experiments/runner.h"
#include "experiments/yaml_config.h"
#include "results/hdf5_store.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct Case {
  std::string file;     // under tests/bad_inputs/
  std::string outcome;  // "error" or "accepted"
  std::string text;     // in the message (error) or the summary (accepted)
};

std::vector<Case> Manifest() {
  std::ifstream in(testing::SourcePath("tests/bad_inputs/expected.tsv"));
  std::vector<Case> cases;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, '\t')) cells.push_back(cell);
    if (cells.size() == 2) cells.push_back("");
    if (cells.size() != 3) throw std::runtime_error("expected.tsv: bad line: " + line);
    cases.push_back({cells[0], cells[1], cells[2]});
  }
  return cases;
}

std::string Kind(const std::string& file) { return file.substr(0, file.find('/')); }

// What a reader read, for the "accepted" cases.
std::string RigSummary(const Rig& rig) {
  return StrCat("cameras=", rig.size(), " ", rig[0].name(), " ", rig[0].width(), "x",
                rig[0].height());
}

std::string DetectionsSummary(const Observations2D& obs) {
  const Detection2D& d = obs.at(0, 0, 0);
  return StrCat("frames=", obs.num_frames(), " c1.t0.a=", d.u, ",", d.v, ",", d.confidence);
}

const Rig& OneCameraRig() {
  static const Rig rig = [] {
    const Rig three = ReadRig(testing::SourcePath("tests/data/recordings/trial1/calibration.toml"));
    return Rig({three[0]});  // camera c1
  }();
  return rig;
}

std::string Detect(const std::string& format, const std::string& path,
                   const std::string& source_dir) {
  const KeypointSet set = KeypointSet::FromNames("two", {"a", "b"}, {{"a", "b"}});
  PrecomputedOptions o;
  o.format = format;
  o.path = path;
  o.file_keypoints = {"a", "b"};
  DetectorInput in;
  in.rig = &OneCameraRig();
  in.keypoints = &set;
  in.source_path = source_dir;
  return DetectionsSummary(PrecomputedDetector(o).Detect(in));
}

const MarkerMap& ShippedMap() {
  static const MarkerMap map =
      MarkerMap::FromConfig(LoadYamlFile(testing::SourcePath("models/arm_hand_right.map.yaml")));
  return map;
}

// Runs one corpus file through its reader; returns the summary of what it read.
std::string Read(const std::string& kind, const std::string& path, const testing::TempDir& tmp) {
  if (kind == "experiment") {
    const Plugins plugins = MakeBuiltinPlugins();
    return StrCat("tasks=", ExpandTasks(LoadExperiment(path, plugins), plugins).tasks.size());
  }
  if (kind == "synth") {
    std::ostringstream log;
    SynthCommand(path, tmp.File("synth.h5"), SynthRenderOptions{}, log);
    return log.str();
  }
  if (kind == "rig_toml" || kind == "rig_mrcal" || kind == "rig_opencv")
    return RigSummary(ReadRig(path));
  if (kind == "openpose") {
    // One camera directory holding this one frame file.
    fs::create_directories(tmp.File("c1"));
    fs::copy_file(path, tmp.File("c1/" + fs::path(path).filename().string()));
    return Detect("openpose_json", "{camera}", tmp.path());
  }
  if (kind == "mmpose") return Detect("mmpose_json", path, "");
  if (kind == "csv") return Detect("csv", path, "");
  if (kind == "keypoint_set")
    return StrCat("keypoints=", KeypointSet::FromConfig(LoadYamlFile(path)).size());
  if (kind == "marker_map") {
    const MarkerMap map = MarkerMap::FromConfig(LoadYamlFile(path));
    const KinematicModel model =
        KinematicModel::Load(testing::SourcePath("models/arm_hand_right.xml"), map);
    return StrCat("markers=", model.num_markers());
  }
  if (kind == "mjcf") return StrCat("bodies=", KinematicModel::Load(path, ShippedMap()).name());
  throw std::runtime_error("no reader for kind '" + kind + "'");
}

// The outcome of one file: "" when it is the expected one, else what went wrong.
std::string Check(const Case& c) {
  const std::string path = testing::SourcePath("tests/bad_inputs/" + c.file);
  testing::TempDir tmp;
  std::string summary, message;
  bool threw = false;
  try {
    summary = Read(Kind(c.file), path, tmp);
  } catch (const Error& e) {
    threw = true;
    message = e.what();
  } catch (const std::exception& e) {
    return StrCat("a ", typeid(e).name(), " escaped (not hb::Error): ", e.what());
  }
  // A failed synth leaves no temporary file behind.
  for (const auto& e : fs::recursive_directory_iterator(tmp.path()))
    if (e.path().string().find(".tmp") != std::string::npos)
      return StrCat("left ", e.path().string(), " behind");
  if (c.outcome == "accepted") {
    if (threw) return "rejected, expected accepted: " + message;
    if (summary.find(c.text) == std::string::npos)
      return StrCat("accepted, but read '", summary, "', expected '", c.text, "' in it");
    return "";
  }
  if (!threw) return StrCat("accepted (read '", summary, "'), expected an error");
  const std::string name = fs::path(c.file).filename().string();
  if (message.find(name) == std::string::npos)
    return StrCat("the message does not name the file: ", message);
  if (message.find(c.text) == std::string::npos)
    return StrCat("the message lacks '", c.text, "': ", message);
  return "";
}

TEST(BadInputs, EveryCorpusFileGetsItsExpectedOutcome) {
  const std::vector<Case> cases = Manifest();
  ASSERT_GE(cases.size(), 100u);
  std::map<std::string, int> per_kind;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    ASSERT_TRUE(c.outcome == "error" || c.outcome == "accepted") << c.outcome;
    ++per_kind[Kind(c.file)];
    EXPECT_EQ(Check(c), "") << c.file;
  }
  // Every file of the corpus is in the manifest.
  for (const auto& e : fs::recursive_directory_iterator(testing::SourcePath("tests/bad_inputs"))) {
    if (!e.is_regular_file() || e.path().filename() == "expected.tsv") continue;
    const std::string rel =
        fs::relative(e.path(), testing::SourcePath("tests/bad_inputs")).string();
    EXPECT_TRUE(
        std::any_of(cases.begin(), cases.end(), [&](const Case& c) { return c.file == rel; }))
        << rel << " is not in tests/bad_inputs/expected.tsv";
  }
  EXPECT_GE(per_kind.size(), 10u);
}

// A directory where a file is expected is named as such.
TEST(BadInputs, DirectoryWhereAFileIsExpectedIsNamed) {
  testing::TempDir tmp;
  fs::create_directories(tmp.File("exp.yaml"));
  fs::create_directories(tmp.File("d.csv"));
  fs::create_directories(tmp.File("rig.toml"));
  fs::create_directories(tmp.File("model.xml"));
  EXPECT_THAT(testing::ErrorOf([&] { LoadYamlFile(tmp.File("exp.yaml")); }),
              HasSubstr("exp.yaml: is a directory, expected a file"));
  EXPECT_THAT(testing::ErrorOf([&] { Detect("csv", tmp.File("d.csv"), ""); }),
              HasSubstr("d.csv: is a directory, expected a file"));
  EXPECT_THAT(testing::ErrorOf([&] { ReadRig(tmp.File("rig.toml"), RigFormat::kToml); }),
              HasSubstr("rig.toml: is a directory, expected a file"));
  EXPECT_THAT(testing::ErrorOf([&] { KinematicModel::Load(tmp.File("model.xml"), ShippedMap()); }),
              HasSubstr("model.xml': is a directory, expected an MJCF file"));
}

// MuJoCo's warnings do not write MUJOCO_LOG.TXT into the working directory.
TEST(BadInputs, MujocoWritesNoLogFile) {
  testing::TempDir tmp;
  const fs::path cwd = fs::current_path();
  fs::current_path(tmp.path());
  const std::string message = testing::ErrorOf([&] {
    KinematicModel::Load(testing::SourcePath("tests/bad_inputs/mjcf/nan_body_position.xml"),
                         ShippedMap());
  });
  fs::current_path(cwd);
  EXPECT_THAT(message, HasSubstr("NaN"));
  EXPECT_FALSE(fs::exists(tmp.File("MUJOCO_LOG.TXT")));
}

// A failed rename gives its reason (once "Success": the cleanup reset the
// error code), and leaves no temporary file.
TEST(BadInputs, FailedMoveIntoPlaceGivesTheReason) {
  testing::TempDir tmp;
  fs::create_directories(tmp.File("out.h5/inside"));  // a non-empty directory in the way
  const std::string message = testing::ErrorOf([&] {
    AtomicWrite(tmp.File("out.h5"),
                [](ResultFile& f) { f.WriteMeta({"x: 1\n", 1, "v", {}, "results"}); });
  });
  EXPECT_THAT(message, HasSubstr("out.h5: cannot move the finished file into place: "));
  EXPECT_THAT(message, ::testing::Not(HasSubstr("Success")));
  for (const auto& e : fs::directory_iterator(tmp.path()))
    EXPECT_EQ(e.path().filename(), "out.h5") << e.path();
}

// A run directory whose tasks/ is a file, and a damaged task file, through
// the binary: errors that say so (exit 1), and merge says why a task file is
// unreadable.
TEST(BadInputs, RunDirectoryProblemsAreNamed) {
  const std::string exe = testing::HandbenchExe();
  const std::string config = testing::SourcePath("tests/bad_inputs/experiment/valid_minimal.yaml");
  testing::TempDir tmp;
  fs::create_directories(tmp.File("a"));
  testing::WriteFile(tmp.File("a/tasks"), "not a directory\n");
  std::string out;
  EXPECT_EQ(testing::RunCommand(exe + " run " + config + " -o " + tmp.File("a"), &out), 1) << out;
  EXPECT_THAT(out, HasSubstr("a/tasks: is a file, expected a directory"));

  ASSERT_EQ(testing::RunCommand(exe + " run " + config + " -o " + tmp.File("b"), &out), 0) << out;
  std::string task_file;
  for (const auto& e : fs::directory_iterator(tmp.File("b/tasks"))) task_file = e.path().string();
  ASSERT_FALSE(task_file.empty());
  testing::WriteFile(task_file, "truncated");
  EXPECT_EQ(testing::RunCommand(exe + " merge " + tmp.File("b"), &out), 3) << out;
  EXPECT_THAT(out, HasSubstr("is unreadable: "));
  EXPECT_THAT(out, HasSubstr(fs::path(task_file).filename().string()));
}

}  // namespace
}  // namespace hb
