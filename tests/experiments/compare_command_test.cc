#include "experiments/compare_command.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"
#include "experiments/report_commands.h"
#include "experiments/runner.h"
#include "experiments/synthetic_source.h"
#include "experiments/yaml_config.h"
#include "results/report.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

// Small experiments on the same data: 2 subjects, 1 s of letter A on a
// 4-camera ring, closed-form methods (deterministic and fast).
std::string Experiment(const std::string& name, const std::string& detectors,
                       const std::string& seed = "11", const std::string& data_extra = "",
                       const std::string& methods =
                           "  - {name: dlt, plugin: dlt}\n"
                           "  - {name: robust, plugin: robust_triangulation, num_threads: 1}\n") {
  return "name: " + name + "\nseed: " + seed +
         "\ndata: {subjects: 2, tasks: [A], duration_s: 1, rig: ring, num_cameras: 4" + data_extra +
         "}\ndetectors:\n" + detectors + "methods:\n" + methods +
         "compare: {baseline: dlt, tests: [paired_t, wilcoxon]}\n";
}
const char* kGood = "  - {name: good, plugin: synthetic_error, preset: rtm_hand5}\n";
const char* kBad = "  - {name: bad, plugin: synthetic_error, preset: hrnet_onehand10k}\n";

// Runs an experiment into `out` and returns its results.h5.
std::string RunExp(const std::string& text, const std::string& out, int jobs = 1) {
  const ExperimentSpec spec = ParseExperiment(
      ParseYamlString(text, testing::SourcePath("tests/experiments/x.yaml")), MakeBuiltinPlugins());
  RunOptions o;
  o.out_dir = out;
  o.jobs = jobs;
  o.progress = false;
  std::ostringstream log;
  const RunSummary s =
      RunExperiment(spec, MakeBuiltinPlugins(), MakeTrialSource(), MakeModelSource(), o, log);
  EXPECT_EQ(s.failed, 0) << log.str();
  return s.combined_path;
}

std::vector<TaskRecord> Records(const std::string& path) {
  return ReadTaskRecords(ResultFile::Open(path));
}

RunRecords Load(const std::string& path) {
  RunRecords r;
  r.name = fs::path(path).parent_path().filename().string() + ".h5";
  r.records = Records(path);
  r.code_version = ResultFile::Open(path).ReadMeta().code_version;
  return r;
}

// trial id -> its hash, checking that every task of the trial agrees.
std::map<std::string, std::string> HashByTrial(const std::vector<TaskRecord>& records) {
  std::map<std::string, std::string> out;
  for (const TaskRecord& r : records) {
    EXPECT_EQ(r.trial_data_hash.size(), 16u) << r.id;
    auto [it, inserted] = out.emplace(r.trial_id, r.trial_data_hash);
    if (!inserted) {
      EXPECT_EQ(it->second, r.trial_data_hash) << r.trial_id;
    }
  }
  return out;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(TrialDataHash, EqualUnderTwoExperimentNamesAndDiffersWithSeedOrData) {
  testing::TempDir dir;
  const auto a = HashByTrial(Records(RunExp(Experiment("one_name", kGood), dir.File("a"))));
  const auto b = HashByTrial(Records(RunExp(Experiment("another_name", kBad), dir.File("b"))));
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a, b);  // same data, other name and detector
  EXPECT_NE(a.at("s01_A_1"), a.at("s02_A_1"));
  const auto seed = HashByTrial(Records(RunExp(Experiment("one_name", kGood, "12"), dir.File("c"))));
  const auto tremor = HashByTrial(Records(
      RunExp(Experiment("one_name", kGood, "11", ", tremor_amplitude_deg: 0.5"), dir.File("d"))));
  for (const auto& [trial, h] : a) {
    EXPECT_NE(seed.at(trial), h) << trial;
    EXPECT_NE(tremor.at(trial), h) << trial;
  }
  // More subjects change the data block and the task ids, not s01's data.
  const auto three = HashByTrial(Records(RunExp(
      "name: one_name\nseed: 11\ndata: {subjects: 3, tasks: [A], duration_s: 1, rig: ring, "
      "num_cameras: 4}\ndetectors:\n" + std::string(kGood) +
          "methods:\n  - {name: dlt, plugin: dlt}\n",
      dir.File("e"))));
  EXPECT_EQ(three.at("s01_A_1"), a.at("s01_A_1"));
  EXPECT_EQ(three.at("s02_A_1"), a.at("s02_A_1"));
}

TEST(TrialDataHash, SameForAnyNumberOfJobsShardsAndTrialsReadBackFromDataFiles) {
  testing::TempDir dir;
  const std::string text = Experiment("jobs", std::string(kGood) + kBad);
  const auto one = HashByTrial(Records(RunExp(text, dir.File("j1"), 1)));
  const auto two = HashByTrial(Records(RunExp(text, dir.File("j2"), 3)));
  EXPECT_EQ(one, two);
  // Shards (the Slurm array's tasks run `handbench run --shard K/N`), then
  // the merge.
  const ExperimentSpec spec = ParseExperiment(
      ParseYamlString(text, testing::SourcePath("tests/experiments/x.yaml")), MakeBuiltinPlugins());
  for (int k = 1; k <= 2; ++k) {
    RunOptions o;
    o.out_dir = dir.File("shards");
    o.shard_k = k;
    o.shard_n = 2;
    o.progress = false;
    std::ostringstream log;
    RunExperiment(spec, MakeBuiltinPlugins(), MakeTrialSource(), MakeModelSource(), o, log);
  }
  std::ostringstream log;
  EXPECT_EQ(HashByTrial(Records(MergeRun(spec, MakeBuiltinPlugins(), dir.File("shards"), log))), one);
  // A second experiment in the same directory with one more method reuses
  // the data files: its new tasks hash the trial read back from them.
  const std::string more = Experiment("jobs", std::string(kGood) + kBad, "11", "",
                                      "  - {name: dlt, plugin: dlt}\n"
                                      "  - {name: robust, plugin: robust_triangulation, num_threads: 1}\n"
                                      "  - {name: dlt2, plugin: dlt, min_cameras: 3}\n");
  const std::string merged = RunExp(more, dir.File("j1"), 2);
  const auto reused = HashByTrial(Records(merged));
  EXPECT_EQ(reused, one);
  // /trials/<id> of the merged file and of every data file carry it too.
  const ResultFile f = ResultFile::Open(merged);
  for (const auto& [trial, h] : one) EXPECT_EQ(f.ReadTrialDataHash(trial), h);
  int data_files = 0;
  for (const auto& e : fs::directory_iterator(dir.File("j1/data"))) {
    const ResultFile d = ResultFile::Open(e.path().string());
    for (const std::string& trial : d.TrialIds()) EXPECT_EQ(d.ReadTrialDataHash(trial), one.at(trial));
    ++data_files;
  }
  EXPECT_EQ(data_files, 4);  // 2 trials x 2 detectors
}

TEST(CompareRuns, DetectorRunsOnTheSameDataPairAllTrialsAndEqualOneRunWithBoth) {
  testing::TempDir dir;
  const std::string a = RunExp(Experiment("run_a", kGood), dir.File("a"));
  const std::string b = RunExp(Experiment("run_b", kBad), dir.File("b"));
  const std::string both = RunExp(Experiment("run_both", std::string(kGood) + kBad), dir.File("both"));

  const MergedRunRecords merged = MergeRunRecords(Load(a), Load(b));
  EXPECT_EQ(merged.shared_trials, (std::vector<std::string>{"s01_A_1", "s02_A_1"}));
  EXPECT_EQ(merged.records.size(), 8u);

  CompareRunsOptions o;
  o.out_dir = dir.File("cmp");
  o.factor = "method";
  std::ostringstream log;
  // New = b, baseline = a: rows in a's detector order, then b's (good, bad).
  const CompareSummary s = CompareRuns(b, a, o, log);
  EXPECT_EQ(s.factor, "method");
  // The same numbers as one run with both detectors: the CSV (which has no
  // source line) is byte-identical to that run's report.
  ReportOptions ro;
  ro.out_dir = dir.File("report_both");
  std::ostringstream rlog;
  WriteReportTables(both, ro, rlog);
  EXPECT_EQ(testing::ReadFile(dir.File("cmp/table2.csv")),
            testing::ReadFile(dir.File("report_both/table2.csv")));
  const std::string md = testing::ReadFile(dir.File("cmp/table2.md"));
  EXPECT_THAT(md, AllOf(HasSubstr("Source: b/results.h5 (new run) and a/results.h5 (baseline run)."),
                        HasSubstr("Factor: method (--factor)"),
                        HasSubstr("2 trial id(s) are in both b/results.h5 and a/results.h5 with "
                                  "equal trial data hashes"),
                        HasSubstr("| good |"), HasSubstr("| bad |")));
  EXPECT_TRUE(fs::exists(dir.File("cmp/table2.tex")));

  // Without --factor the rule picks "detector" (the detector sets differ,
  // the method sets are equal) with a's first detector as the baseline: the
  // same table as the one run's report along the detector factor.
  CompareRunsOptions by_rule;
  by_rule.out_dir = dir.File("cmp_rule");
  const CompareSummary r = CompareRuns(b, a, by_rule, log);
  EXPECT_EQ(r.factor, "detector");
  EXPECT_EQ(r.files, (std::vector<std::string>{"comparison_detector.md", "comparison_detector.tex",
                                               "comparison_detector.csv"}));
  ReportOptions rd;
  rd.out_dir = dir.File("report_both_detector");
  rd.factor = "detector";
  rd.baseline = "good";
  WriteReportTables(both, rd, rlog);
  EXPECT_EQ(testing::ReadFile(dir.File("cmp_rule/comparison_detector.csv")),
            testing::ReadFile(dir.File("report_both_detector/comparison_detector.csv")));
  const std::string rule_md = testing::ReadFile(dir.File("cmp_rule/comparison_detector.md"));
  EXPECT_THAT(rule_md,
              AllOf(HasSubstr("Factor: detector (the rule without --factor: detector when the two "
                              "files' detector sets differ and their method sets are equal, else "
                              "method; detectors {bad} vs {good}"),
                    HasSubstr("Baseline: good (the first detector of a/results.h5)."),
                    HasSubstr("| dlt |"), HasSubstr("| robust |"), HasSubstr("p Holm")));
  // --correction none drops the Holm columns.
  CompareRunsOptions none = by_rule;
  none.out_dir = dir.File("cmp_none");
  none.correction = "none";
  CompareRuns(b, a, none, log);
  EXPECT_THAT(testing::ReadFile(dir.File("cmp_none/comparison_detector.md")),
              ::testing::Not(HasSubstr("p Holm")));
  // Deterministic: a second compare gives byte-identical files.
  CompareRunsOptions again = o;
  again.out_dir = dir.File("cmp2");
  CompareRuns(b, a, again, log);
  for (const char* f : {"table2.md", "table2.tex", "table2.csv"})
    EXPECT_EQ(testing::ReadFile(dir.File(std::string("cmp/") + f)),
              testing::ReadFile(dir.File(std::string("cmp2/") + f)));
}

TEST(CompareRuns, FactorRuleAndTests) {
  testing::TempDir dir;
  const auto a = Records(RunExp(Experiment("run_a", kGood), dir.File("a")));
  const auto b = Records(RunExp(Experiment("run_b", kBad), dir.File("b")));
  std::string reason;
  EXPECT_EQ(ChooseCompareFactor(a, b, &reason), "detector");
  EXPECT_THAT(reason, HasSubstr("detectors {good} vs {bad}, methods {dlt, robust} vs {dlt, robust}"));
  EXPECT_EQ(ChooseCompareFactor(a, a), "method");  // same detectors
  std::vector<TaskRecord> only_dlt;
  for (const TaskRecord& r : b)
    if (r.method == "dlt") only_dlt.push_back(r);
  EXPECT_EQ(ChooseCompareFactor(a, only_dlt), "method");  // method sets differ
  CompareRunsOptions o;
  o.out_dir = dir.File("x");
  o.correction = "bonferroni";
  EXPECT_THAT(ErrorOf([&] { o.Check(); }), HasSubstr("--correction 'bonferroni' is not allowed; use holm or none"));
}

TEST(CompareRuns, DifferentTrialDataIsAnErrorNamingTrialsHashesAndTheSeed) {
  testing::TempDir dir;
  const std::string a = RunExp(Experiment("run_a", kGood), dir.File("a"));
  const std::string b = RunExp(Experiment("run_b", kBad, "12"), dir.File("b"));
  const auto ha = HashByTrial(Records(a));
  const auto hb = HashByTrial(Records(b));
  const std::string e = ErrorOf([&] { MergeRunRecords(Load(a), Load(b)); });
  EXPECT_THAT(e, AllOf(HasSubstr("a.h5 and b.h5 do not share trial data: 2 of 2 trial ids"),
                       HasSubstr("s01_A_1 (" + ha.at("s01_A_1") + " in a.h5, " + hb.at("s01_A_1") +
                                 " in b.h5)"),
                       HasSubstr("s02_A_1"), HasSubstr("seed: 11 in a.h5, 12 in b.h5")));
  EXPECT_THAT(e, ::testing::Not(HasSubstr("experiment:")));  // the name is not a difference
  const std::string d =
      RunExp(Experiment("run_d", kBad, "11", ", tremor_amplitude_deg: 0.5"), dir.File("d"));
  EXPECT_THAT(ErrorOf([&] { MergeRunRecords(Load(a), Load(d)); }),
              HasSubstr("What differs in the tasks' configs (trial s01_A_1): "
                        "data.tremor_amplitude_deg: 0.2 in a.h5, 0.5 in d.h5."));
}

TEST(CompareRuns, NoSharedTrialIdIsAnErrorNamingEachFilesTrials) {
  testing::TempDir dir;
  const std::string a = RunExp(Experiment("run_a", kGood), dir.File("a"));
  const std::string b = RunExp(
      "name: run_b\nseed: 11\ndata: {subjects: 1, tasks: [B], duration_s: 1, rig: ring, "
      "num_cameras: 4}\ndetectors:\n" + std::string(kBad) + "methods:\n  - {name: dlt, plugin: dlt}\n",
      dir.File("b"));
  EXPECT_THAT(ErrorOf([&] { MergeRunRecords(Load(a), Load(b)); }),
              AllOf(HasSubstr("a.h5 and b.h5 share no trial"),
                    HasSubstr("a.h5: s01_A_1, s02_A_1; b.h5: s01_B_1")));
}

TEST(CompareRuns, TrialsInOneFileOnlyAreLeftOutWithANote) {
  testing::TempDir dir;
  const std::string a = RunExp(Experiment("run_a", kGood), dir.File("a"));
  const std::string b = RunExp(
      "name: run_b\nseed: 11\ndata: {subjects: 3, tasks: [A], duration_s: 1, rig: ring, "
      "num_cameras: 4}\ndetectors:\n" + std::string(kBad) +
          "methods:\n  - {name: dlt, plugin: dlt}\n  - {name: robust, plugin: robust_triangulation, "
          "num_threads: 1}\ncompare: {baseline: dlt}\n",
      dir.File("b"));
  const MergedRunRecords m = MergeRunRecords(Load(a), Load(b));
  EXPECT_EQ(m.shared_trials, (std::vector<std::string>{"s01_A_1", "s02_A_1"}));
  EXPECT_EQ(m.records.size(), 8u);
  for (const TaskRecord& r : m.records) EXPECT_NE(r.trial_id, "s03_A_1");
  EXPECT_THAT(Join(m.notes, "\n"), HasSubstr("Trials only in b.h5, left out: s03_A_1"));
  CompareRunsOptions o;
  o.out_dir = dir.File("cmp");
  o.factor = "method";
  std::ostringstream log;
  CompareRuns(a, b, o, log);
  EXPECT_THAT(testing::ReadFile(dir.File("cmp/table2.md")),
              HasSubstr("Trials only in b/results.h5, left out: s03_A_1."));
}

TEST(CompareRuns, SameTaskIsKeptOnceAndConflictingTaskIdsAreAnError) {
  testing::TempDir dir;
  // Same experiment name and data: the `good` tasks have the same ids.
  const std::string a = RunExp(Experiment("shared", kGood), dir.File("a"));
  const std::string b = RunExp(Experiment("shared", std::string(kGood) + kBad), dir.File("b"));
  const MergedRunRecords m = MergeRunRecords(Load(a), Load(b));
  EXPECT_EQ(m.records.size(), 8u);  // 4 good tasks once + 4 bad
  EXPECT_THAT(Join(m.notes, "\n"), HasSubstr("4 task(s) are in both files with the same task id"));
  // Another name: the same (detector, method, trial) with other task ids.
  const std::string c = RunExp(Experiment("renamed", kGood), dir.File("c"));
  EXPECT_THAT(ErrorOf([&] { MergeRunRecords(Load(c), Load(b)); }),
              AllOf(HasSubstr("4 task(s) are in both files under the same detector and method with "
                              "different task ids"),
                    HasSubstr("trial s01_A_1, detector good, method dlt: task "),
                    HasSubstr("Rename the detector or the method in the new run")));
}

// A task missing from the new run (e.g. one trial's task of the new detector
// was never run): its trial is paired on the intersection in that row, and
// the table's notes say which trial was dropped.
TEST(CompareRuns, MissingTasksArePairedOnTheIntersectionWithANote) {
  testing::TempDir dir;
  const std::string a = RunExp(Experiment("run_a", kGood), dir.File("a"));
  const std::string b = RunExp(Experiment("run_b", kBad), dir.File("b"));
  fs::create_directories(dir.File("partial"));
  const std::string partial = dir.File("partial/partial.h5");
  {
    const ResultFile in = ResultFile::Open(b);
    ResultFile out = ResultFile::Create(partial);
    out.WriteMeta(in.ReadMeta());
    for (const TaskRecord& r : ReadTaskRecords(in))
      if (!(r.trial_id == "s02_A_1" && r.method == "robust")) out.WriteTaskRecord(r);
  }
  CompareRunsOptions o;
  o.out_dir = dir.File("cmp");
  std::ostringstream log;
  const CompareSummary s = CompareRuns(partial, a, o, log);
  EXPECT_EQ(s.factor, "detector");
  const std::string md = testing::ReadFile(dir.File("cmp/comparison_detector.md"));
  EXPECT_THAT(md, AllOf(HasSubstr("paired on the intersection: 1 trials"), HasSubstr("s02_A_1")));
  // The dlt row still pairs both trials, the robust row one.
  EXPECT_THAT(md, HasSubstr("| 2 | 0 | 0 |"));
  EXPECT_THAT(md, HasSubstr("| 1 | 0 | 0 |"));
}

// Rewrites a results file's task records without their trial data hash,
// as files written before the hash existed are.
void StripHashes(const std::string& from, const std::string& to) {
  const ResultFile in = ResultFile::Open(from);
  ResultFile out = ResultFile::Create(to);
  out.WriteMeta(in.ReadMeta());
  for (TaskRecord r : ReadTaskRecords(in)) {
    r.trial_data_hash.clear();
    out.WriteTaskRecord(r);
  }
  out.Flush();
}

TEST(CompareRuns, AFileWithoutTrialHashesMustBeRerun) {
  testing::TempDir dir;
  const std::string a = RunExp(Experiment("run_a", kGood), dir.File("a"));
  const std::string b = RunExp(Experiment("run_b", kBad), dir.File("b"));
  fs::create_directories(dir.File("old"));
  StripHashes(b, dir.File("old/old.h5"));
  // Everything else of the file still reads.
  const std::vector<TaskRecord> old = Records(dir.File("old/old.h5"));
  ASSERT_EQ(old.size(), 4u);
  EXPECT_TRUE(old[0].trial_data_hash.empty());
  CompareRunsOptions o;
  o.out_dir = dir.File("cmp");
  o.factor = "method";
  std::ostringstream log;
  EXPECT_THAT(ErrorOf([&] { CompareRuns(a, dir.File("old/old.h5"), o, log); }),
              AllOf(HasSubstr("old.h5: 4 of 4 succeeded tasks have no trial data hash"),
                    HasSubstr("the file predates trial data hashes"),
                    HasSubstr("Rerun its experiment"), HasSubstr("handbench merge OUT_DIR")));
  EXPECT_FALSE(fs::exists(dir.File("cmp/table2.md")));
}

TaskRecord Record(const std::string& id, const std::string& trial, const std::string& detector,
                  const std::string& method, const std::string& hash,
                  const std::string& status = "ok", const std::string& sweep_label = "") {
  TaskRecord r;
  r.id = id;
  r.trial_id = trial;
  r.detector = detector;
  r.method = method;
  r.trial_data_hash = hash;
  r.status = status;
  r.sweep_label = sweep_label;
  return r;
}

TEST(MergeRunRecords, RecordLevelRules) {
  const std::string h1 = "0123456789abcdef", h2 = "fedcba9876543210";
  RunRecords a{"a.h5", {Record("t1", "s01", "d1", "dlt", h1), Record("t2", "s02", "d1", "dlt", "",
                                                                    "failed")},
               "v1"};
  RunRecords b{"b.h5", {Record("t3", "s01", "d2", "dlt", h1), Record("t4", "s02", "d2", "dlt", h2)},
               "v1"};
  // s02 failed everywhere in a.h5 before its data loaded: kept, unchecked, noted.
  const MergedRunRecords m = MergeRunRecords(a, b);
  EXPECT_EQ(m.shared_trials, (std::vector<std::string>{"s01"}));
  EXPECT_EQ(m.records.size(), 4u);
  EXPECT_THAT(Join(m.notes, "\n"),
              HasSubstr("could not be checked (their failed tasks are counted as failed): s02 (no "
                        "task of a.h5 loaded its data: all failed)"));
  // Two hashes for one trial within a file.
  RunRecords mixed{"m.h5", {Record("t5", "s01", "d1", "dlt", h1), Record("t6", "s01", "d1", "robust", h2)},
                   "v1"};
  EXPECT_THAT(ErrorOf([&] { MergeRunRecords(mixed, b); }),
              HasSubstr("m.h5: trial s01 has two trial data hashes: " + h1 + " (task t5) and " + h2 +
                        " (task t6)"));
  // The same detector label at two sweep points.
  RunRecords swept{"s.h5", {Record("t7", "s01", "d2", "dlt", h1, "ok", "detectors.0.epe_px=2")}, "v1"};
  EXPECT_THAT(ErrorOf([&] { MergeRunRecords(swept, b); }),
              HasSubstr("detector 'd2' is at sweep point 'detectors.0.epe_px=2' in s.h5 and '' in b.h5"));
  // Configs that agree: the code that made the data differs.
  RunRecords other{"o.h5", {Record("t8", "s01", "d3", "dlt", h2)}, "v2"};
  EXPECT_THAT(ErrorOf([&] { MergeRunRecords(other, b); }),
              HasSubstr("so the code that made the data differs (o.h5: v2; b.h5: v1)"));
}

TEST(MergeRun, AddsTrialHashesToTasksRunWithoutThem) {
  testing::TempDir dir;
  const std::string text = Experiment("old_run", kGood);
  const std::string results = RunExp(text, dir.File("out"));
  const auto before = HashByTrial(Records(results));
  // Task files as an older handbench wrote them: no trial_data_hash.
  for (const auto& entry : fs::directory_iterator(dir.File("out/tasks"))) {
    const std::string path = entry.path().string();
    const std::string copy = path + ".copy";
    {
      const ResultFile in = ResultFile::Open(path);
      ResultFile out = ResultFile::Create(copy);
      out.WriteMeta(in.ReadMeta());
      const std::string id = in.TaskIds().at(0);
      TaskRecord r = in.ReadTaskRecord(id);
      r.trial_data_hash.clear();
      out.WriteTaskRecord(r);
      out.WriteReconstruction(r.trial_id, r.detector, r.method,
                              in.ReadReconstruction(r.trial_id, r.detector, r.method));
    }
    fs::rename(copy, path);
    EXPECT_TRUE(ResultFile::Open(path).ReadTaskRecord(entry.path().stem().string())
                    .trial_data_hash.empty());
  }
  const ExperimentSpec spec = ParseExperiment(
      ParseYamlString(text, testing::SourcePath("tests/experiments/x.yaml")), MakeBuiltinPlugins());
  std::ostringstream log;
  MergeRun(spec, MakeBuiltinPlugins(), dir.File("out"), log);
  EXPECT_EQ(HashByTrial(Records(results)), before);
}

TEST(ExportTaskRecords, WritesASmallRecordsOnlyFileThatCompareAndReportRead) {
  testing::TempDir dir;
  const std::string a = RunExp(Experiment("run_a", kGood), dir.File("a"));
  const std::string b = RunExp(Experiment("run_b", kBad), dir.File("b"));
  std::ostringstream log;
  const std::string tasks = dir.File("b/tasks.h5");
  ExportTaskRecords(b, tasks, log);
  const ResultFile f = ResultFile::Open(tasks);
  EXPECT_EQ(f.ReadMeta().kind, "tasks");
  EXPECT_EQ(f.ReadMeta().config_yaml, ResultFile::Open(b).ReadMeta().config_yaml);
  EXPECT_TRUE(f.TrialIds().empty());
  EXPECT_EQ(f.TaskIds(), ResultFile::Open(b).TaskIds());
  const std::vector<TaskRecord> exported = Records(tasks);
  const std::vector<TaskRecord> original = Records(b);
  ASSERT_EQ(exported.size(), original.size());
  for (size_t i = 0; i < exported.size(); ++i) {
    EXPECT_EQ(exported[i].trial_data_hash, original[i].trial_data_hash);
    EXPECT_EQ(exported[i].metrics, original[i].metrics);
    EXPECT_EQ(exported[i].notes, original[i].notes);
  }
  // Small: about 10 kB per task (config text and notes), no trial arrays.
  EXPECT_LT(fs::file_size(tasks), 15000u * exported.size());
  EXPECT_LT(fs::file_size(tasks) * 5, fs::file_size(b));
  // `report --tables-only` gives the same CSV from it as from results.h5.
  ReportOptions ro;
  ro.out_dir = dir.File("r_results");
  WriteReportTables(b, ro, log);
  ro.out_dir = dir.File("r_tasks");
  WriteReportTables(tasks, ro, log);
  EXPECT_EQ(testing::ReadFile(dir.File("r_tasks/table2.csv")),
            testing::ReadFile(dir.File("r_results/table2.csv")));
  // `compare` against it equals compare against results.h5, numbers and all.
  CompareRunsOptions o;
  o.factor = "method";
  o.out_dir = dir.File("c_results");
  CompareRuns(a, b, o, log);
  o.out_dir = dir.File("c_tasks");
  CompareRuns(a, tasks, o, log);
  EXPECT_EQ(testing::ReadFile(dir.File("c_tasks/table2.csv")),
            testing::ReadFile(dir.File("c_results/table2.csv")));
  EXPECT_THAT(ErrorOf([&] { ExportTaskRecords(dir.File("missing.h5"), dir.File("t.h5"), log); }),
              HasSubstr("missing.h5"));
}

}  // namespace
}  // namespace hb
