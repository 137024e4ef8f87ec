#include "experiments/slurm.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>

#include "core/error.h"
#include "tests/experiments/results_text.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

// A 4-point sweep of a small experiment (2 subjects x 1 s x 1 detector x 1 method).
const char* kSweep =
    "name: slurm_sweep\n"
    "seed: 5\n"
    "data: {subjects: 2, tasks: [A], duration_s: 1, rig: ring, num_cameras: 4}\n"
    "detectors:\n"
    "  - {name: det, plugin: synthetic_error, preset: rtm_hand5}\n"
    "methods:\n"
    "  - {name: dlt, plugin: dlt, num_threads: 1}\n"
    "sweep: {detectors.0.epe_px: [2, 4, 8, 16]}\n";

std::string Exe() { return testing::HandbenchExe(); }

TEST(Slurm, WritesAnArrayScriptAndADependentMerge) {
  testing::TempDir dir;
  testing::WriteFile(dir.File("exp.yaml"), kSweep);
  SlurmOptions o;
  o.config = dir.File("exp.yaml");
  o.out_dir = dir.File("out");
  o.script = dir.File("job.sbatch");
  o.shards = 4;
  o.cpus = 2;
  o.partition = "debug";
  o.handbench = Exe();
  std::ostringstream log;
  EXPECT_EQ(WriteSlurmScripts(o, log), 4);
  const std::string array = testing::ReadFile(o.script);
  EXPECT_THAT(array, HasSubstr("#!/bin/bash\n"));
  EXPECT_THAT(array, HasSubstr("#SBATCH --array=1-4\n"));
  EXPECT_THAT(array, HasSubstr("#SBATCH --partition=debug\n"));
  EXPECT_THAT(array, HasSubstr("#SBATCH --cpus-per-task=2\n"));
  EXPECT_THAT(array, HasSubstr("--shard \"${SLURM_ARRAY_TASK_ID}/4\""));
  EXPECT_THAT(array, HasSubstr(" -j 2"));
  const std::string merge = testing::ReadFile(o.script + ".merge");
  EXPECT_THAT(merge, HasSubstr(" merge '" + dir.File("out") + "'"));
  // One shard per task by default (8 tasks), never more shards than tasks.
  o.shards = 0;
  EXPECT_EQ(WriteSlurmScripts(o, log), 8);
  o.shards = 50;
  EXPECT_EQ(WriteSlurmScripts(o, log), 8);
}

TEST(Slurm, RejectsBadOptions) {
  testing::TempDir dir;
  testing::WriteFile(dir.File("exp.yaml"), kSweep);
  SlurmOptions o;
  o.config = dir.File("exp.yaml");
  o.out_dir = dir.File("out");
  o.script = dir.File("job.sbatch");
  std::ostringstream log;
  o.time = "1h; rm -rf /";
  EXPECT_THROW(WriteSlurmScripts(o, log), Error);
  o.time = "01:00:00";
  o.cpus = 0;
  EXPECT_THROW(WriteSlurmScripts(o, log), Error);
  o.cpus = 1;
  o.config = dir.File("missing.yaml");
  EXPECT_THROW(WriteSlurmScripts(o, log), Error);
}

// Runs only where a Slurm cluster answers (.ci/run starts a one-node one and
// exports SLURM_CONF); elsewhere it says why it skipped.
TEST(Slurm, ShardedSweepOnARealClusterEqualsALocalRun) {
  std::string out;
  if (!std::getenv("SLURM_CONF") ||
      testing::RunCommand("sinfo -h -o %T", &out) != 0 || out.find("idle") == std::string::npos)
    GTEST_SKIP() << "no idle Slurm cluster (start one with .ci/slurm-cluster): " << out;
  testing::TempDir dir;
  testing::WriteFile(dir.File("exp.yaml"), kSweep);
  const std::string job = dir.File("job.sbatch");
  ASSERT_EQ(testing::RunCommand(Exe() + " slurm " + dir.File("exp.yaml") + " -o " + job +
                                    " --out " + dir.File("cluster") + " --shards 4 --handbench " +
                                    Exe() + " --submit",
                                &out),
            0)
      << out;
  const std::string job_id = out.substr(out.find_last_of('\n', out.size() - 2) + 1);
  // Wait for the array and the merge job to leave the queue.
  bool done = false;
  for (int i = 0; i < 1200 && !done; ++i) {
    std::string q;
    testing::RunCommand("squeue -h -o %i", &q);
    done = q.find_first_not_of(" \n") == std::string::npos;
    if (!done) testing::RunCommand("sleep 0.25", nullptr);
  }
  ASSERT_TRUE(done) << "jobs still queued after 300 s";
  ASSERT_EQ(testing::RunCommand(Exe() + " status " + dir.File("cluster"), &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("8 tasks: 8 done"));
  ASSERT_EQ(testing::RunCommand(Exe() + " run " + dir.File("exp.yaml") + " -o " +
                                    dir.File("local") + " -j 2",
                                &out),
            0)
      << out;
  EXPECT_EQ(testing::NumericContent(dir.File("cluster/results.h5")),
            testing::NumericContent(dir.File("local/results.h5")));
}

}  // namespace
}  // namespace hb
