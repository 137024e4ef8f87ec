#include "experiments/runner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <cstring>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "experiments/run_commands.h"
#include "experiments/synthetic_source.h"
#include "experiments/yaml_config.h"
#include "tests/experiments/results_text.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

// A small but real experiment: 2 subjects, 1 s of letter A on a 4-camera
// ring, two detectors, two methods.
const char* kExperiment =
    "name: runner_test\n"
    "seed: 11\n"
    "data: {subjects: 2, tasks: [A], duration_s: 1, rig: ring, num_cameras: 4}\n"
    "detectors:\n"
    "  - {name: good, plugin: synthetic_error, preset: rtm_hand5}\n"
    "  - {name: bad, plugin: synthetic_error, preset: hrnet_onehand10k}\n"
    "methods:\n"
    "  - {name: dlt, plugin: dlt}\n"
    "  - {name: robust, plugin: robust_triangulation, num_threads: 1}\n";

ExperimentSpec Spec(const std::string& text = kExperiment) {
  return ParseExperiment(ParseYamlString(text, testing::SourcePath("tests/experiments/x.yaml")),
                         MakeBuiltinPlugins());
}

RunSummary RunSpec(const ExperimentSpec& spec, const std::string& out, int jobs, int k = 1, int n = 1,
               TrialSource trials = MakeTrialSource(), std::string* log_text = nullptr) {
  RunOptions o;
  o.out_dir = out;
  o.jobs = jobs;
  o.shard_k = k;
  o.shard_n = n;
  o.progress = false;
  std::ostringstream log;
  const RunSummary s = RunExperiment(spec, MakeBuiltinPlugins(), trials, MakeModelSource(), o, log);
  if (log_text) *log_text = log.str();
  return s;
}

using testing::NumericContent;

TEST(Runner, RunsEveryTaskAndMergesWithMetrics) {
  testing::TempDir dir;
  const RunSummary s = RunSpec(Spec(), dir.File("out"), 2);
  EXPECT_EQ(s.total, 8);
  EXPECT_EQ(s.ran, 8);
  EXPECT_EQ(s.failed, 0);
  ASSERT_FALSE(s.combined_path.empty());
  const ResultFile f = ResultFile::Open(s.combined_path);
  ASSERT_EQ(f.TaskIds().size(), 8u);
  EXPECT_EQ(f.TrialIds(), (std::vector<std::string>{"s01_A_1", "s02_A_1"}));
  const TaskRecord r = f.ReadTaskRecord(f.TaskIds()[0]);
  EXPECT_EQ(r.status, "ok");
  std::map<std::string, double> m(r.metrics.begin(), r.metrics.end());
  ASSERT_TRUE(m.count("gc_10px"));
  ASSERT_TRUE(m.count("true_mpjpe_hand_mm"));
  EXPECT_GT(m["gc_10px"], 0.3);
  EXPECT_LE(m["gc_10px"], 1.0);
  EXPECT_GT(m["true_mpjpe_hand_mm"], 0);
  EXPECT_LT(m["true_mpjpe_hand_mm"], 100);
  EXPECT_EQ(f.ReadMeta().kind, "results");
}

TEST(Runner, ModelBasedMethodsGetJointAngleAndScaleMetrics) {
  // two_stage reconstructs joint angles and scales: the runner scores them
  // against the ground truth (hinge coordinates only, by kind); a
  // triangulation method has none and gets neither metric, only the jitter.
  testing::TempDir dir;
  const ExperimentSpec spec = Spec(
      "name: runner_model_test\n"
      "seed: 3\n"
      "data: {subjects: 1, tasks: [A], duration_s: 1, rig: flir8}\n"
      "detectors:\n"
      "  - {name: good, plugin: synthetic_error, preset: rtm_hand5}\n"
      "methods:\n"
      "  - {name: dlt, plugin: dlt, num_threads: 1}\n"
      "  - {name: two_stage, plugin: two_stage}\n");
  const RunSummary s = RunSpec(spec, dir.File("out"), 1);
  ASSERT_EQ(s.failed, 0);
  const ResultFile f = ResultFile::Open(s.combined_path);
  for (const std::string& id : f.TaskIds()) {
    const TaskRecord r = f.ReadTaskRecord(id);
    std::map<std::string, double> m(r.metrics.begin(), r.metrics.end());
    SCOPED_TRACE(r.method);
    ASSERT_TRUE(m.count("jitter_rms_hand_m_s2"));
    EXPECT_GT(m["jitter_rms_hand_m_s2"], 0);
    if (r.method == "two_stage") {
      ASSERT_TRUE(m.count("joint_angle_rmse_deg"));
      ASSERT_TRUE(m.count("joint_angle_rmse_elbow_deg"));
      ASSERT_TRUE(m.count("scale_error_pct"));
      EXPECT_FALSE(m.count("joint_angle_rmse_root_deg"));
      EXPECT_GT(m["joint_angle_rmse_deg"], 0);
      EXPECT_LT(m["joint_angle_rmse_deg"], 45);
      EXPECT_LT(m["scale_error_pct"], 20);
      // The shipped model's kinds select its 28 hinges; the note says so.
      std::string note;
      for (const std::string& n : r.notes)
        if (n.rfind("joint_angle_rmse: ", 0) == 0) note = n;
      EXPECT_THAT(note, HasSubstr("joint angles: 28 of 34 coordinates, hinge by kind (from the "
                                  "ground truth); excluded 6: free_position 3, free_rotation 3"));
    } else {
      EXPECT_FALSE(m.count("joint_angle_rmse_deg"));
      EXPECT_FALSE(m.count("scale_error_pct"));
    }
  }
}

// A fit that stops at its iteration limit is "not converged": ok with a
// note and counts by default (status lists it), a failure under
// metrics.require_convergence.
TEST(Runner, NonConvergenceIsAStatus) {
  const std::string text =
      "name: runner_convergence_test\n"
      "seed: 3\n"
      "data: {subjects: 1, tasks: [A], duration_s: 1, rig: flir8}\n"
      "detectors:\n"
      "  - {name: good, plugin: synthetic_error, preset: rtm_hand5}\n"
      "methods:\n"
      "  - {name: two_stage, plugin: two_stage, ik_max_iterations: 1}\n";
  testing::TempDir dir;
  const ExperimentSpec spec = Spec(text);
  const RunSummary s = RunSpec(spec, dir.File("out"), 1);
  ASSERT_EQ(s.failed, 0);
  const ResultFile f = ResultFile::Open(s.combined_path);
  const TaskRecord r = f.ReadTaskRecord(f.TaskIds()[0]);
  EXPECT_EQ(r.status, "ok");
  EXPECT_GT(r.solves_not_converged, 0);
  EXPECT_EQ(r.solves, 31);  // 30 IK frames + the scaling
  EXPECT_FALSE(r.converged());
  bool noted = false;
  for (const std::string& n : r.notes) noted = noted || n.rfind("not converged: ", 0) == 0;
  EXPECT_TRUE(noted);
  const Reconstruction rec = f.ReadReconstruction(r.trial_id, r.detector, r.method);
  EXPECT_EQ(rec.summary.solves_not_converged, r.solves_not_converged);
  ASSERT_EQ(rec.frame_converged.size(), 30u);
  const RunStatus st = InspectRun(spec, MakeBuiltinPlugins(), dir.File("out"));
  ASSERT_EQ(st.not_converged.size(), 1u);
  EXPECT_THAT(st.not_converged[0], HasSubstr("solves did not converge"));
  std::ostringstream printed;
  PrintRunStatus(st, printed);
  EXPECT_THAT(printed.str(), HasSubstr("1 done (1 not converged)"));

  testing::TempDir strict_dir;
  const ExperimentSpec strict = Spec(text + "metrics: {require_convergence: true}\n");
  const RunSummary t = RunSpec(strict, strict_dir.File("out"), 1);
  EXPECT_EQ(t.failed, 1);
  const ResultFile g = ResultFile::Open(t.combined_path);
  const TaskRecord failed = g.ReadTaskRecord(g.TaskIds()[0]);
  EXPECT_EQ(failed.status, "failed");
  EXPECT_THAT(failed.error, AllOf(HasSubstr("did not converge"), HasSubstr("require_convergence")));
}

// Sweeping only a method option: every sweep point shares the trial's
// detections (one data file), each point's tasks run (formerly every point
// after the first failed with "internal error: map::at"), and the merged
// file has the detections under every point's detector label.
TEST(Runner, SweepOfAMethodOptionSharesTheDetections) {
  testing::TempDir dir;
  const ExperimentSpec spec = Spec(
      "name: runner_method_sweep\n"
      "seed: 5\n"
      "data: {subjects: 1, tasks: [A], duration_s: 1, rig: ring, num_cameras: 4}\n"
      "detectors:\n"
      "  - {name: good, plugin: synthetic_error, preset: rtm_hand5}\n"
      "methods:\n"
      "  - {name: robust, plugin: robust_triangulation, num_threads: 1}\n"
      "sweep: {methods.0.sigma_m: [0.01, 0.02, 0.04]}\n");
  const RunSummary s = RunSpec(spec, dir.File("out"), 2);
  EXPECT_EQ(s.total, 3);
  EXPECT_EQ(s.failed, 0);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.File("out/data")), fs::directory_iterator()),
            1);
  const ResultFile f = ResultFile::Open(s.combined_path);
  for (const std::string& id : f.TaskIds()) {
    const TaskRecord r = f.ReadTaskRecord(id);
    EXPECT_EQ(r.status, "ok") << r.error;
    EXPECT_EQ(f.ReadObservations(r.trial_id, r.detector).num_frames(), 30) << r.detector;
  }
  EXPECT_EQ(f.Detectors("s01_A_1"), (std::vector<std::string>{"good@p0", "good@p1", "good@p2"}));
}

TEST(Runner, SameSeedSameNumbersForAnyNumberOfJobs) {
  testing::TempDir dir;
  const ExperimentSpec spec = Spec();
  RunSpec(spec, dir.File("j1"), 1);
  RunSpec(spec, dir.File("j3"), 3);
  const std::string a = NumericContent(dir.File("j1/results.h5"));
  EXPECT_GT(a.size(), 1000u);
  EXPECT_EQ(a, NumericContent(dir.File("j3/results.h5")));
}

// The remaining-time estimate weights tasks by their expected cost: after a
// task of cost 4 took 4 s, what is left (2 + 1 + 1) takes 4 s, where a count
// of tasks would say 12 s; jobs share the work, running tasks count what
// they should still need, and nothing is known before a task finished.
TEST(RemainingTimeEstimate, WeightsTasksByTheirExpectedCost) {
  RemainingTimeEstimate one({4, 2, 1, 1}, 1);
  one.Start(0, 0);
  EXPECT_LT(one.Remaining(1), 0);
  one.Finish(0, 4);
  EXPECT_DOUBLE_EQ(one.Remaining(4), 4);
  one.Start(1, 4);
  EXPECT_DOUBLE_EQ(one.Remaining(5), 3);   // 1 s of task 1 left, then 1 + 1
  EXPECT_DOUBLE_EQ(one.Remaining(7), 2);   // task 1 overdue: counts 0
  one.Finish(1, 8);                        // 4 + 4 s for cost 4 + 2
  EXPECT_DOUBLE_EQ(one.Remaining(8), 2 * 8.0 / 6);
  // Two jobs: the work is shared, but never below the longest task left.
  RemainingTimeEstimate two({4, 4, 1, 1}, 2);
  two.Start(0, 0);
  two.Start(1, 0);
  two.Finish(0, 4);
  EXPECT_DOUBLE_EQ(two.Remaining(4), 1);  // (0 + 1 + 1) / 2
  RemainingTimeEstimate tail({1, 10}, 2);
  tail.Start(0, 0);
  tail.Finish(0, 1);
  EXPECT_DOUBLE_EQ(tail.Remaining(1), 10);  // one task of 10 s left: 10, not 5
}

// The cost model (docs/running.md "Order and progress"): linear in frames,
// growing with cameras, and in the order of the measured per-method costs.
TEST(ExpectedTaskCost, OrdersMethodsAndGrowsWithTheTrial) {
  const ExperimentSpec spec = Spec(
      "name: cost_test\n"
      "seed: 1\n"
      "data: {subjects: 1, tasks: [A], duration_s: 10, rig: ring, num_cameras: 8}\n"
      "detectors:\n"
      "  - {name: good, plugin: synthetic_error, preset: rtm_hand5}\n"
      "methods:\n"
      "  - {name: dlt, plugin: dlt}\n"
      "  - {name: robust, plugin: robust_triangulation}\n"
      "  - {name: two_stage, plugin: two_stage}\n"
      "  - {name: bspline, plugin: end_to_end}\n"
      "  - {name: mlp, plugin: end_to_end, trajectory: mlp}\n"
      "  - {name: paper, plugin: end_to_end, trajectory: mlp, mlp_preset: paper}\n");
  const ExpandedExperiment expanded = ExpandTasks(spec, MakeBuiltinPlugins());
  ASSERT_EQ(expanded.tasks.size(), 6u);
  std::map<std::string, double> cost;
  for (const TaskSpec& t : expanded.tasks)
    cost[t.method->name] = ExpectedTaskCost(expanded.points[t.sweep_point], t);
  EXPECT_GT(cost["dlt"], 0);
  EXPECT_LT(cost["dlt"], cost["robust"]);
  EXPECT_LT(cost["robust"], cost["two_stage"]);
  EXPECT_LT(cost["two_stage"], cost["bspline"]);
  EXPECT_LT(cost["bspline"], cost["mlp"]);
  EXPECT_LT(100 * cost["mlp"], cost["paper"]);
  // The measured figures of docs/performance.md, within a factor of two: a
  // 300-frame two_stage fit ~0.6 s, a 300-frame default mlp fit ~35 s.
  EXPECT_GT(cost["two_stage"], 0.3);
  EXPECT_LT(cost["two_stage"], 1.2);
  EXPECT_GT(cost["mlp"], 17);
  EXPECT_LT(cost["mlp"], 70);
  // Twice the frames, twice the cost; more cameras cost more.
  ExperimentSpec longer = expanded.points[0];
  longer.data.duration_s = 20;
  ExperimentSpec more_cameras = expanded.points[0];
  more_cameras.data.num_cameras = 16;
  for (const TaskSpec& t : expanded.tasks) {
    EXPECT_DOUBLE_EQ(ExpectedTaskCost(longer, t), 2 * cost[t.method->name]) << t.method->name;
    EXPECT_GT(ExpectedTaskCost(more_cameras, t), cost[t.method->name]) << t.method->name;
  }
}

// A run of two_stage and end_to_end computes the two-stage fit once per
// trial and detector (CachedTwoStageFit): the costliest task of those whose
// two-stage options agree is charged it, the others what they cost with the
// fit given; tasks of another trial, with other two-stage options, or not in
// the run compute their own (docs/running.md "Order and progress").
TEST(ExpectedRunCosts, ChargesATwoStageFitSharedThroughTheCacheOnce) {
  const std::string head =
      "name: shared_cost_test\n"
      "seed: 1\n"
      "data: {subjects: 2, tasks: [A], duration_s: 10, rig: ring, num_cameras: 8}\n"
      "detectors:\n"
      "  - {name: good, plugin: synthetic_error, preset: rtm_hand5}\n"
      "methods:\n"
      "  - {name: two_stage, plugin: two_stage}\n"
      "  - {name: bspline, plugin: end_to_end}\n"
      "  - {name: mlp, plugin: end_to_end, trajectory: mlp}\n"
      "  - {name: strict, plugin: two_stage, min_confidence: 0.5}\n"
      "  - {name: dlt, plugin: dlt}\n";
  for (const bool held_out : {false, true}) {
    SCOPED_TRACE(held_out ? "held-out-camera metrics" : "no held-out-camera metrics");
    const ExpandedExperiment expanded = ExpandTasks(
        Spec(head + (held_out ? "metrics: {held_out_camera: true}\n" : "")), MakeBuiltinPlugins());
    ASSERT_EQ(expanded.tasks.size(), 10u);
    std::vector<const TaskSpec*> all;
    for (const TaskSpec& t : expanded.tasks) all.push_back(&t);
    const std::vector<double> costs = ExpectedRunCosts(expanded, all);
    ASSERT_EQ(costs.size(), all.size());
    std::map<std::string, std::map<std::string, double>> alone, run;  // [trial][method]
    for (size_t i = 0; i < all.size(); ++i) {
      const TaskSpec& t = *all[i];
      alone[t.trial_id][t.method->name] = ExpectedTaskCost(expanded.points[t.sweep_point], t);
      run[t.trial_id][t.method->name] = costs[i];
    }
    ASSERT_EQ(run.size(), 2u);
    const double cameras = 8;
    for (auto& [trial, c] : run) {
      SCOPED_TRACE(trial);
      std::map<std::string, double>& a = alone[trial];
      // The costliest computes the fit; two_stage and bspline take it.
      EXPECT_DOUBLE_EQ(c["mlp"], a["mlp"]);
      const double fit = held_out ? a["two_stage"] / (1 + cameras) : a["two_stage"];
      EXPECT_NEAR(c["bspline"], a["bspline"] - fit, 1e-9 * a["bspline"]);
      EXPECT_GT(c["two_stage"], 0);
      EXPECT_LT(c["two_stage"] - (a["two_stage"] - fit), 0.01 * fit);
      EXPECT_LT(c["two_stage"], c["dlt"] + (a["two_stage"] - fit));
      // Other two-stage options: its own fit. No fit: unchanged.
      EXPECT_DOUBLE_EQ(c["strict"], a["strict"]);
      EXPECT_DOUBLE_EQ(c["dlt"], a["dlt"]);
    }
    // A two_stage task whose end_to_end task is not in the run (done
    // before) computes the fit itself.
    std::vector<const TaskSpec*> two_stage_only;
    for (const TaskSpec* t : all)
      if (t->method->name == "two_stage") two_stage_only.push_back(t);
    const std::vector<double> alone_costs = ExpectedRunCosts(expanded, two_stage_only);
    for (size_t i = 0; i < two_stage_only.size(); ++i)
      EXPECT_DOUBLE_EQ(alone_costs[i], alone[two_stage_only[i]->trial_id]["two_stage"]);
  }
}

// Tasks start longest first (end_to_end, then dlt, then two_stage, which
// takes end_to_end's fit from the run's cache and costs almost nothing; the
// plain progress lines say the order with one job), and neither the order
// nor the progress reporting changes a number: the same results as a run
// without progress, with two jobs, and as runs of each method alone (where
// two_stage computes its own fit instead of taking the one end_to_end left
// in the run's cache).
TEST(Runner, RunsLongestFirstAndProgressChangesNoResult) {
  testing::TempDir dir;
  const std::string methods =
      "methods:\n"
      "  - {name: dlt, plugin: dlt, num_threads: 1}\n"
      "  - {name: two_stage, plugin: two_stage}\n"
      "  - {name: end_to_end, plugin: end_to_end}\n";
  const std::string head =
      "name: order_test\n"
      "seed: 5\n"
      "data: {subjects: 2, tasks: [A], duration_s: 1, rig: ring, num_cameras: 4}\n"
      "detectors:\n"
      "  - {name: good, plugin: synthetic_error, preset: rtm_hand5}\n";
  RunOptions o;
  o.out_dir = dir.File("told");
  o.jobs = 1;
  o.progress = true;  // not a terminal here: plain lines in the log
  std::ostringstream log;
  RunExperiment(Spec(head + methods), MakeBuiltinPlugins(), MakeTrialSource(), MakeModelSource(), o,
                log);
  std::vector<std::string> ran;
  std::istringstream lines(log.str());
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("[", 0) == 0) ran.push_back(line.substr(line.find("] ") + 2));
  ASSERT_EQ(ran.size(), 6u) << log.str();
  for (int k = 0; k < 6; ++k)
    EXPECT_THAT(ran[k], HasSubstr(k < 2 ? " end_to_end: ok" : k < 4 ? " dlt: ok" : " two_stage: ok"))
        << k;
  RunSpec(Spec(head + methods), dir.File("plain"), 2);
  const std::string told = NumericContent(dir.File("told/results.h5"));
  EXPECT_GT(told.size(), 1000u);
  EXPECT_EQ(told, NumericContent(dir.File("plain/results.h5")));
  // Each method alone: its reconstructions are those of the shared run.
  for (const std::string method : {"dlt", "two_stage", "end_to_end"}) {
    const std::string alone = dir.File("alone_" + method);
    RunSpec(Spec(head + "methods:\n  - {name: " + method + ", plugin: " + method +
                 (method == "dlt" ? ", num_threads: 1" : "") + "}\n"),
            alone, 1);
    const ResultFile a = ResultFile::Open(alone + "/results.h5");
    const ResultFile b = ResultFile::Open(dir.File("told/results.h5"));
    for (const std::string& id : a.TaskIds()) {
      const TaskRecord r = a.ReadTaskRecord(id);
      const Reconstruction ra = a.ReadReconstruction(r.trial_id, r.detector, r.method);
      const Reconstruction rb = b.ReadReconstruction(r.trial_id, r.detector, r.method);
      ASSERT_EQ(ra.keypoints_in_world.num_frames(), rb.keypoints_in_world.num_frames());
      for (int t = 0; t < ra.keypoints_in_world.num_frames(); ++t)
        for (int j = 0; j < ra.keypoints_in_world.num_points(); ++j) {
          const Eigen::Vector3d pa = ra.keypoints_in_world.at(t, j);
          const Eigen::Vector3d pb = rb.keypoints_in_world.at(t, j);
          EXPECT_TRUE(std::memcmp(pa.data(), pb.data(), sizeof(double) * 3) == 0)
              << method << " " << r.trial_id << " frame " << t << " keypoint " << j;
        }
    }
  }
}

// Detector metrics (docs/metrics.md "Detector metrics"): every task gets
// them from its detections, against the ground truth on synthetic trials by
// default; they do not depend on the method.
TEST(Runner, RecordsDetectorMetricsThatDoNotDependOnTheMethod) {
  testing::TempDir dir;
  const RunSummary s = RunSpec(Spec(), dir.File("out"), 2);
  ASSERT_EQ(s.failed, 0);
  const ResultFile f = ResultFile::Open(s.combined_path);
  std::map<std::pair<std::string, std::string>, std::vector<std::pair<std::string, double>>> by_data;
  std::map<std::string, double> epe_by_detector;
  for (const std::string& id : f.TaskIds()) {
    const TaskRecord r = f.ReadTaskRecord(id);
    std::vector<std::pair<std::string, double>> det;
    for (const auto& [n, v] : r.metrics) {
      EXPECT_EQ(n.find("det_agree_"), std::string::npos) << n;
      if (n.rfind("det_", 0) == 0) det.emplace_back(n, v);
    }
    std::map<std::string, double> m(det.begin(), det.end());
    SCOPED_TRACE(r.trial_id + " " + r.detector + " " + r.method);
    for (const char* name : {"det_epe_px", "det_epe_median_px", "det_pck_2px", "det_pck_5px",
                             "det_pck_10px", "det_auc_30px", "det_detected_share", "det_epe_hand_px",
                             "det_pck_arm_5px", "det_auc_fingertips_30px", "det_auroc_gross_10px",
                             "det_epe_median_confbin1_px", "det_epe_p90_confbin5_px"})
      EXPECT_TRUE(m.count(name)) << name;
    EXPECT_GT(m["det_epe_px"], 0);
    EXPECT_LE(m["det_pck_2px"], m["det_pck_5px"]);
    EXPECT_LE(m["det_pck_5px"], m["det_pck_10px"]);
    EXPECT_LE(m["det_pck_10px"], m["det_detected_share"]);
    EXPECT_GT(m["det_auc_30px"], 0);
    EXPECT_LT(m["det_auc_30px"], 1);
    // Every method of a trial x detector has the same values, bit for bit.
    const auto key = std::make_pair(r.trial_id, r.detector);
    if (by_data.count(key)) {
      EXPECT_EQ(by_data[key], det);
    } else {
      by_data[key] = det;
    }
    epe_by_detector[r.detector] += m["det_epe_px"];
    bool noted = false;
    for (const std::string& n : r.notes)
      noted = noted || n.find("det_metrics: ") == 0;
    EXPECT_TRUE(noted);
  }
  EXPECT_EQ(by_data.size(), 4u);
  // rtm_hand5 is the better detector (smaller errors) than hrnet_onehand10k.
  EXPECT_LT(epe_by_detector["good"], epe_by_detector["bad"]);
}

TEST(Runner, AgreementDetectorMetricsAreTheSameForAnyNumberOfJobs) {
  testing::TempDir dir;
  const std::string text = std::string(kExperiment) +
                           "metrics: {detector_metrics: agreement, pck_thresholds_px: [3, 8], "
                           "pck_auc_max_px: 20}\n";
  const ExperimentSpec spec = Spec(text);
  RunSpec(spec, dir.File("j1"), 1);
  RunSpec(spec, dir.File("j3"), 3);
  const std::string a = NumericContent(dir.File("j1/results.h5"));
  EXPECT_EQ(a, NumericContent(dir.File("j3/results.h5")));
  EXPECT_THAT(a, AllOf(HasSubstr("det_agree_pck_3px="), HasSubstr("det_agree_auc_20px="),
                       HasSubstr("det_agree_epe_hand_px="), HasSubstr("det_agree_auroc_gross_10px=")));
  EXPECT_THAT(a, ::testing::Not(HasSubstr("det_pck_")));
  EXPECT_THAT(a, ::testing::Not(HasSubstr("det_agree_pck_5px")));
  // Off: no detector metric at all.
  RunSpec(Spec(std::string(kExperiment) + "metrics: {detector_metrics: off}\n"), dir.File("off"), 2);
  EXPECT_THAT(NumericContent(dir.File("off/results.h5")), ::testing::Not(HasSubstr("det_")));
}

TEST(Runner, DetectorMetricOptionsAreChecked) {
  EXPECT_THAT(testing::ErrorOf([] { Spec(std::string(kExperiment) + "metrics: {detector_metrics: gt}\n"); }),
              AllOf(HasSubstr("detector_metrics = 'gt'"), HasSubstr("auto, ground_truth, agreement, off")));
  EXPECT_THAT(testing::ErrorOf([] {
                Spec(std::string(kExperiment) + "metrics: {pck_thresholds_px: [5, 2]}\n");
              }),
              HasSubstr("pck_thresholds_px[1] = 2 <= the threshold before it (5)"));
  EXPECT_THAT(testing::ErrorOf([] {
                Spec(std::string(kExperiment) + "metrics: {pck_thresholds_px: [-1]}\n");
              }),
              HasSubstr("pck_thresholds_px = -1"));
}

TEST(Runner, RerunSkipsFinishedTasksAndRedoesDamagedOnes) {
  testing::TempDir dir;
  const ExperimentSpec spec = Spec();
  RunSpec(spec, dir.File("out"), 2);
  const std::string before = NumericContent(dir.File("out/results.h5"));
  RunSummary s = RunSpec(spec, dir.File("out"), 2);
  EXPECT_EQ(s.skipped, 8);
  EXPECT_EQ(s.ran, 0);
  // Truncate one task file and remove another: exactly those two run again.
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir.File("out/tasks"))) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), 8u);
  const std::string bytes = testing::ReadFile(files[0].string());
  testing::WriteFile(files[0].string(), bytes.substr(0, bytes.size() / 3));
  fs::remove(files[1]);
  std::string log;
  s = RunSpec(spec, dir.File("out"), 2, 1, 1, MakeTrialSource(), &log);
  EXPECT_EQ(s.skipped, 6);
  EXPECT_EQ(s.ran, 2);
  EXPECT_EQ(s.redone, 1);
  EXPECT_THAT(log, HasSubstr("result file unusable"));
  EXPECT_EQ(before, NumericContent(dir.File("out/results.h5")));
}

TEST(Runner, FailedTasksAreRecordedAndTheRunCarriesOn) {
  testing::TempDir dir;
  const TrialSource real = MakeTrialSource();
  const TrialSource flaky = [real](const ExperimentSpec& p, const TaskSpec& t) {
    if (t.subject == "s02") throw Error("subject s02's recording is unreadable");
    return real(p, t);
  };
  std::string log;
  const RunSummary s = RunSpec(Spec(), dir.File("out"), 2, 1, 1, flaky, &log);
  EXPECT_EQ(s.ran, 8);
  EXPECT_EQ(s.failed, 4);
  EXPECT_THAT(log, HasSubstr("subject s02's recording is unreadable"));
  const ResultFile f = ResultFile::Open(s.combined_path);
  int failed = 0;
  for (const std::string& id : f.TaskIds()) {
    const TaskRecord r = f.ReadTaskRecord(id);
    if (r.status == "failed") {
      ++failed;
      EXPECT_THAT(r.error, HasSubstr("unreadable"));
      EXPECT_TRUE(r.metrics.empty());
    }
  }
  EXPECT_EQ(failed, 4);
  // Status reports them; a rerun retries them.
  const RunStatus st = InspectRun(Spec(), MakeBuiltinPlugins(), dir.File("out"));
  EXPECT_EQ(st.done.size(), 4u);
  EXPECT_EQ(st.failed.size(), 4u);
  const RunSummary again = RunSpec(Spec(), dir.File("out"), 2);
  EXPECT_EQ(again.skipped, 4);
  EXPECT_EQ(again.ran, 4);
  EXPECT_EQ(again.failed, 0);
}

TEST(Runner, ShardsMergeToTheSameResultAsOneRun) {
  testing::TempDir dir;
  const ExperimentSpec spec = Spec();
  RunSpec(spec, dir.File("full"), 2);
  for (int k = 1; k <= 3; ++k) {
    const RunSummary s = RunSpec(spec, dir.File("sharded"), 1, k, 3);
    EXPECT_TRUE(s.combined_path.empty());
  }
  std::ostringstream log;
  MergeRun(spec, MakeBuiltinPlugins(), dir.File("sharded"), log);
  EXPECT_THAT(log.str(), HasSubstr("8 ok, 0 failed, 0 missing"));
  EXPECT_EQ(NumericContent(dir.File("full/results.h5")),
            NumericContent(dir.File("sharded/results.h5")));
}

TEST(Runner, MergeReportsMissingTasks) {
  testing::TempDir dir;
  const ExperimentSpec spec = Spec();
  RunSpec(spec, dir.File("out"), 1, 1, 2);  // half the tasks
  std::ostringstream log;
  MergeRun(spec, MakeBuiltinPlugins(), dir.File("out"), log);
  EXPECT_THAT(log.str(), HasSubstr("4 ok, 0 failed, 4 missing"));
  const RunStatus st = InspectRun(spec, MakeBuiltinPlugins(), dir.File("out"));
  EXPECT_EQ(st.missing.size(), 4u);
}

TEST(Runner, UnwritableOutputIsAClearError) {
  testing::TempDir dir;
  testing::WriteFile(dir.File("file"), "x");
  try {
    RunSpec(Spec(), dir.File("file/out"), 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot create output directory"));
  }
}

TEST(Runner, KilledRunResumesWithoutRedoingFinishedTasks) {
  testing::TempDir dir;
  const std::string config = dir.File("exp.yaml");
  // Bigger than kExperiment (16 tasks of 4 s trials) so that the run is
  // still going when it is killed.
  std::string text = kExperiment;
  text.replace(text.find("subjects: 2"), 11, "subjects: 4");
  text.replace(text.find("duration_s: 1"), 13, "duration_s: 4");
  testing::WriteFile(config, text + "model: " + testing::SourcePath("models/arm_hand_right.xml") +
                                 "\n");
  const std::string exe = testing::HandbenchExe();
  const std::string out = dir.File("killed");
  // Start a run, kill -9 it once a few tasks have finished.
  const std::string cmd = "(" + exe + " run " + config + " -o " + out + " -j 1 & pid=$!; " +
                          "for i in $(seq 1 600); do n=$(ls " + out +
                          "/tasks 2>/dev/null | grep -c '\\.h5$'); "
                          "[ \"$n\" -ge 2 ] && break; sleep 0.02; done; kill -9 $pid; wait $pid)";
  std::string output;
  testing::RunCommand(cmd, &output);
  int finished = 0;
  for (const auto& e : fs::directory_iterator(out + "/tasks"))
    if (e.path().extension() == ".h5") ++finished;
  ASSERT_GE(finished, 2) << output;
  if (finished == 16) GTEST_SKIP() << "the run finished before it could be killed";
  std::string log;
  ASSERT_EQ(testing::RunCommand(exe + " run " + config + " -o " + out + " -j 2", &log), 0) << log;
  EXPECT_THAT(log, HasSubstr(std::to_string(finished) + " already done, " +
                             std::to_string(16 - finished) + " to run"));
  ASSERT_EQ(testing::RunCommand(exe + " run " + config + " -o " + dir.File("clean") + " -j 2", &log),
            0)
      << log;
  EXPECT_EQ(NumericContent(out + "/results.h5"), NumericContent(dir.File("clean/results.h5")));
  // status and merge work on the directory alone.
  ASSERT_EQ(testing::RunCommand(exe + " status " + out, &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("16 tasks: 16 done (0 not converged), 0 failed, 0 missing"));
}

}  // namespace
}  // namespace hb
