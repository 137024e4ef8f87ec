#include "experiments/cli.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "core/version.h"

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
  EXPECT_NE(r.status, 0);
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

}  // namespace
}  // namespace hb
