#include "experiments/cli.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "core/rig_io.h"
#include "core/version.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// Runs the CLI in-process with captured stdout and stderr.
struct CliResult {
  int status;
  std::string out;
  std::string err;
};

CliResult RunCliCaptured(std::vector<std::string> args) {
  args.insert(args.begin(), "handbench");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  std::ostringstream out, err;
  std::streambuf* old_out = std::cout.rdbuf(out.rdbuf());
  std::streambuf* old_err = std::cerr.rdbuf(err.rdbuf());
  const int status = RunCli(static_cast<int>(argv.size()), argv.data());
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  return {status, out.str(), err.str()};
}

TEST(Cli, VersionReportsRevisionAndDependencies) {
  const CliResult r = RunCliCaptured({"version"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr(std::string("handbench ") + HandbenchVersion()));
  EXPECT_THAT(r.out, HasSubstr(GitRevision()));
  for (const char* lib : {"ceres", "mujoco", "opencv", "hdf5", "yaml-cpp", "mrcal", "eigen"})
    EXPECT_THAT(r.out, HasSubstr(lib));
}

TEST(Cli, ListShowsBothPluginFamilies) {
  const CliResult r = RunCliCaptured({"list"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("Detectors:"));
  EXPECT_THAT(r.out, HasSubstr("Methods:"));
  EXPECT_THAT(r.out, HasSubstr("Keypoint sets"));
  for (const char* set : {"arm_hand_28 (28 keypoints)", "hand_21 (21 keypoints)",
                          "coco_wholebody_133 (133 keypoints)", "halpe_136 (136 keypoints)"})
    EXPECT_THAT(r.out, HasSubstr(set));
}

TEST(Cli, HelpListsSubcommands) {
  const CliResult r = RunCliCaptured({"--help"});
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.out, HasSubstr("version"));
  EXPECT_THAT(r.out, HasSubstr("rig"));
  EXPECT_THAT(r.out, HasSubstr("list"));
}

TEST(Cli, UnknownSubcommandsAndFlagsFailClearly) {
  CliResult r = RunCliCaptured({"frobnicate"});
  EXPECT_NE(r.status, 0);
  EXPECT_THAT(r.err, HasSubstr("frobnicate"));
  r = RunCliCaptured({"list", "--colour"});
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("--colour"));
  r = RunCliCaptured({});
  EXPECT_NE(r.status, 0);
  r = RunCliCaptured({"rig"});
  EXPECT_NE(r.status, 0);
  r = RunCliCaptured({"rig", "shwo", "x.toml"});
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("Unknown subcommand 'shwo'. Did you mean 'show'?"));
}

TEST(Cli, LibraryErrorsExitWithStatusOneAndAMessage) {
  const CliResult r = RunCliCaptured({"rig", "show", "/nonexistent/rig.toml"});
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("handbench: error: "));
  EXPECT_THAT(r.err, HasSubstr("/nonexistent/rig.toml"));
  EXPECT_THAT(r.out, Not(HasSubstr("camera")));
}

TEST(Cli, CompareTwoRunsAndExportTheirTasks) {
  testing::TempDir dir;
  const std::string body =
      "seed: 5\n"
      "data: {subjects: 2, tasks: [A], duration_s: 1, rig: ring, num_cameras: 4}\n"
      "methods:\n  - {name: dlt, plugin: dlt}\n"
      "  - {name: robust, plugin: robust_triangulation, num_threads: 1}\n"
      "compare: {baseline: dlt}\n";
  testing::WriteFile(dir.File("a.yaml"),
                     "name: cli_a\ndetectors:\n  - {name: good, plugin: synthetic_error, "
                     "preset: rtm_hand5}\n" + body);
  testing::WriteFile(dir.File("b.yaml"),
                     "name: cli_b\ndetectors:\n  - {name: bad, plugin: synthetic_error, "
                     "preset: hrnet_onehand10k}\n" + body);
  ASSERT_EQ(RunCliCaptured({"run", dir.File("a.yaml"), "-o", dir.File("a"), "-j", "2"}).status, 0);
  ASSERT_EQ(RunCliCaptured({"run", dir.File("b.yaml"), "-o", dir.File("b"), "-j", "2"}).status, 0);
  CliResult r = RunCliCaptured({"export-tasks", dir.File("b/results.h5"), "-o", dir.File("b/tasks.h5")});
  ASSERT_EQ(r.status, 0) << r.err;
  r = RunCliCaptured({"compare", dir.File("a/results.h5"), dir.File("b/tasks.h5"), "-o",
                      dir.File("cmp"), "--factor", "method", "--tests", "paired_t,wilcoxon"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("compare: wrote table2.md, table2.tex, table2.csv"));
  const std::string md = testing::ReadFile(dir.File("cmp/table2.md"));
  EXPECT_THAT(md, HasSubstr("Source: results.h5 (new run) and tasks.h5 (baseline run)."));
  EXPECT_THAT(md, HasSubstr("MPJPE p (Wilcoxon)"));
  // Errors exit with 1 and name the file; a missing -o is a usage error.
  r = RunCliCaptured({"compare", dir.File("a/results.h5"), dir.File("nope.h5"), "-o", dir.File("x")});
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("nope.h5"));
  r = RunCliCaptured({"compare", dir.File("a/results.h5"), dir.File("b/tasks.h5")});
  EXPECT_EQ(r.status, 2);  // a usage error (docs/running.md), not CLI11's 106
  EXPECT_THAT(r.err, HasSubstr("--out"));
}

TEST(Cli, RigShowWarnsAboutAnImplausibleRigAndExitsZero) {
  const std::string rig = testing::SourcePath("tests/data/rigs/anipose_mm.toml");
  CliResult r = RunCliCaptured({"rig", "show", rig});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("baselines (m)"));
  EXPECT_THAT(r.out, HasSubstr("warning: " + rig + ": camera 'cam_B' is "));
  EXPECT_THAT(r.out, HasSubstr("units: mm"));
  EXPECT_THAT(r.out,
              HasSubstr("warning: " + rig + ": cameras 'cam_C' and 'cam_D' have the same pose"));
  EXPECT_THAT(r.out, HasSubstr("(an experiment stops on this)"));
  // In millimetres: positions in metres, only the copied camera remains.
  r = RunCliCaptured({"rig", "show", rig, "--units", "mm"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, Not(HasSubstr("centroid")));
  EXPECT_THAT(r.out, HasSubstr("'cam_C' and 'cam_D' have the same pose"));
  EXPECT_THAT(r.out, HasSubstr("(  0.120,  -0.040,   0.060)"));  // cam_A's centre, m
  r = RunCliCaptured({"rig", "show", rig, "--units", "km"});
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("Unknown rig units 'km'"));
  // A plausible rig: no warnings.
  r = RunCliCaptured({"rig", "show", testing::SourcePath("tests/data/rigs/anipose.toml")});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, Not(HasSubstr("warning")));
}

TEST(Cli, RigConvertWithUnitsWritesMetres) {
  testing::TempDir dir;
  const std::string rig = testing::SourcePath("tests/data/rigs/anipose_mm.toml");
  const CliResult r = RunCliCaptured({"rig", "convert", rig, dir.File("m.toml"), "--units", "mm"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out,
              HasSubstr("wrote 4 cameras to " + dir.File("m.toml") + " (translations in metres)"));
  EXPECT_THAT(r.out, HasSubstr("warning: "));  // the copied camera
  const Rig mm = ReadRig(rig, RigFormat::kAuto, "mm");
  const Rig back = ReadRig(dir.File("m.toml"));
  ASSERT_EQ(back.size(), 4u);
  EXPECT_EQ(back[0].cam_from_world().t(), mm[0].cam_from_world().t());
  EXPECT_NEAR(back[1].cam_from_world().t().z(), 0.2601922, 1e-12);
}

// Malformed inputs through the real binary (docs/reliability.md "Malformed
// inputs"): exit status 1 (docs/running.md "Exit status") and the file named
// on stderr, for a sweep index beyond any integer (once std::out_of_range),
// a YAML alias bomb, a zero-frame trial and a rig whose width OpenCV would
// narrow.
TEST(Cli, BadInputFilesExitWith1AndNameTheFile) {
  const std::string exe = testing::HandbenchExe();
  testing::TempDir tmp;
  const auto corpus = [](const std::string& f) {
    return testing::SourcePath("tests/bad_inputs/" + f);
  };
  struct Run {
    std::string args, file, text;
  };
  const std::vector<Run> runs = {
      {"run " + corpus("experiment/sweep_index_too_large_for_integer.yaml") + " -o " +
           tmp.File("a"),
       "sweep_index_too_large_for_integer.yaml", "not 99999999999999999999999"},
      {"run " + corpus("experiment/billion_laughs.yaml") + " -o " + tmp.File("b"),
       "billion_laughs.yaml", "resource bomb"},
      {"synth " + corpus("synth/zero_frames.yaml") + " -o " + tmp.File("c.h5"),
       "zero_frames.yaml", "at least one frame"},
      {"rig show " + corpus("rig_opencv/width_overflows_int32.yml"), "width_overflows_int32.yml",
       "does not fit in 32 bits"},
  };
  for (const Run& r : runs) {
    SCOPED_TRACE(r.args);
    std::string out;
    EXPECT_EQ(testing::RunCommand(exe + " " + r.args, &out), 1) << out;
    EXPECT_THAT(out, HasSubstr("handbench: error: "));
    EXPECT_THAT(out, HasSubstr(r.file));
    EXPECT_THAT(out, HasSubstr(r.text));
    EXPECT_THAT(out, Not(HasSubstr("internal error")));
  }
  EXPECT_FALSE(std::filesystem::exists(tmp.File("c.h5")));
}

TEST(Cli, ModelInfoOnAMissingFileNamesTheModel) {
  const CliResult r = RunCliCaptured({"model", "info", "missing.xml"});
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("model 'missing.xml': no such file"));
  EXPECT_THAT(r.err, Not(HasSubstr("marker map")));
  const CliResult pose =
      RunCliCaptured({"model", "pose", testing::SourcePath("models/arm_hand_right.xml"), "--set",
                      "elbow_flexion=0x10"});
  EXPECT_EQ(pose.status, 1);
  EXPECT_THAT(pose.err, HasSubstr("'0x10' is not a decimal number"));
}

}  // namespace
}  // namespace hb
