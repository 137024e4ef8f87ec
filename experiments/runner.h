#pragma once

// The experiment runner (docs/architecture.md s.8): runs the tasks of an experiment in
// parallel, writes each task's result atomically (temporary file, then
// rename), skips tasks whose result exists and matches their config (so a
// killed run resumes), records failures and carries on, and merges the task
// files into one combined HDF5 file (docs/hdf5_schema.md).
//
// Output directory layout:
//   OUT/tasks/<task id>.h5   one per task: /meta, /tasks/<id>, the reconstruction
//   OUT/data/<data id>.h5    one per (trial, detector config): trial + detections
//   OUT/results.h5           the combined file (handbench merge)

#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "core/data.h"
#include "experiments/experiment.h"
#include "results/hdf5_store.h"

namespace hb {

// Makes a task's trial: rig, keypoint set and (for synthetic data) ground
// truth, without detections. Must be a pure function of (point, task): the
// runner may call it from several threads and for several tasks.
using TrialSource = std::function<Trial(const ExperimentSpec& point, const TaskSpec& task)>;
// Loads the kinematic model of a sweep point (for methods that need one).
using ModelSource =
    std::function<std::shared_ptr<const KinematicModel>(const ExperimentSpec& point)>;

struct RunOptions {
  std::string out_dir = "handbench_out";  // output directory (created)
  int jobs = 1;                           // tasks run at once
  int shard_k = 1;                        // run shard k of n (1-based)
  int shard_n = 1;
  bool merge = true;     // write OUT/results.h5 at the end (shard_n == 1 only)
  // Progress bar on a terminal, with the running tasks' own progress
  // (ProgressSink, core/plugins.h) under it; plain lines otherwise.
  bool progress = true;
};

struct RunSummary {
  int total = 0;        // tasks in this shard
  int skipped = 0;      // already done (result present and matching)
  int ran = 0;          // run now
  int failed = 0;       // of those run (and of those skipped), failed
  int redone = 0;       // result files found unreadable or stale, run again
  std::string combined_path;  // "" when not merged
};

// The expected cost of a task in seconds of one core of the 2-core build
// machine, from its method (plugin and the options that set its work: the
// end_to_end trajectory, the mlp iterations and network widths), the trial's
// frames (data.duration_s x data.fps_hz; 300 for recordings, whose length is
// known only once read), cameras (flir8: 8, ring: data.num_cameras, a rig
// file: 8) and keypoints (arm_hand_28: 28, another set: 28), and the
// held-out-camera metrics (one more reconstruction per camera). A
// simple model calibrated on the per-method costs of docs/performance.md
// (docs/running.md "Order and progress"); it orders the tasks (longest
// first) and weights the remaining-time estimate, never a result. Defined in
// experiments/task_cost.cc, as are ExpectedRunCosts and RemainingTimeEstimate.
double ExpectedTaskCost(const ExperimentSpec& point, const TaskSpec& task);

// The expected costs of the tasks of one run (ExpectedTaskCost each),
// knowing which tasks share a two-stage fit through the run's cache
// (CachedTwoStageFit, methods/two_stage.h): the two_stage and end_to_end tasks
// of the same detections and sweep point whose two-stage options agree
// (end_to_end's initialisation is the two-stage defaults with its
// min_confidence). The costliest of them (the first of equals) starts first
// and is charged the fit; each other is charged what it costs with the fit
// given (a two_stage task: turning it into a reconstruction, almost nothing;
// an end_to_end task: its trajectory fit). Held-out-camera fits are never
// shared.
std::vector<double> ExpectedRunCosts(const ExpandedExperiment& expanded,
                                     const std::vector<const TaskSpec*>& tasks);

// The remaining wall time of a run of tasks with expected costs (any
// positive unit, e.g. ExpectedTaskCost), `jobs` at a time: the seconds per
// unit of cost the finished tasks took (their wall seconds over their
// costs) times the cost still to do (tasks not started, and what each
// running task should still need), shared by the jobs, and never less than
// the longest of those alone. Times are seconds on any one clock.
class RemainingTimeEstimate {
 public:
  RemainingTimeEstimate(std::vector<double> costs, int jobs);
  void Start(size_t task, double at_s);
  void Finish(size_t task, double at_s);
  // Seconds left at now_s; negative (unknown) until a task has finished.
  double Remaining(double now_s) const;

 private:
  std::vector<double> costs_;
  std::vector<double> started_at_;  // NaN: not started
  std::vector<bool> finished_;
  int jobs_;
  double done_cost_ = 0, done_seconds_ = 0;
  int done_ = 0;
};

// Runs the experiment's tasks (of the shard), the longest first
// (ExpectedTaskCost; ties in the experiment's order). Throws hb::Error when the
// output directory cannot be created or written.
RunSummary RunExperiment(const ExperimentSpec& spec, const Plugins& plugins,
                         const TrialSource& trials, const ModelSource& models,
                         const RunOptions& options, std::ostream& log);

// Runs the task's detector on `trial` (which must carry the rig, keypoints and,
// for synthetic data, ground truth), seeded by TaskSpec::detection_seed,
// and validates the output. Throws hb::Error naming the detector.
// `notes` (nullable) receives the detector's notes (Detector::DetectWithNotes).
Observations2D DetectOnTrial(const ExperimentSpec& point, const TaskSpec& task, const Trial& trial,
                             const Plugins& plugins, std::vector<std::string>* notes = nullptr);
// Detector label in results: its name, plus "@p<k>" under a sweep.
std::string DetectorLabel(const TaskSpec& task, bool has_sweep);

// What is done, failed and missing in an output directory.
struct RunStatus {
  int total = 0;
  std::vector<std::string> done;     // task ids with an "ok" result
  // "id (trial detector method): k of n solves did not converge" for the ok
  // tasks whose method had a solve that did not meet its convergence test.
  std::vector<std::string> not_converged;
  std::vector<std::string> failed;   // "id: message"
  std::vector<std::string> missing;  // "id (trial detector method)"
  std::vector<std::string> corrupt;  // unreadable or stale task files
};
RunStatus InspectRun(const ExperimentSpec& spec, const Plugins& plugins, const std::string& out_dir);
// Writes a result file through `fill` into a temporary name in the same
// directory, then renames it into place: a killed or failed write never
// leaves a half-written file under the final name, nor the temporary one.
void AtomicWrite(const std::string& final_path, const std::function<void(ResultFile&)>& fill);

void PrintRunStatus(const RunStatus& status, std::ostream& out);

// Merges the task and data files into OUT/results.h5 (written atomically).
// Missing and failed tasks are reported on `log` (their /tasks records say
// why; no /summary group is written, docs/hdf5_schema.md);
// returns the path.
std::string MergeRun(const ExperimentSpec& spec, const Plugins& plugins,
                     const std::string& out_dir, std::ostream& log);

}  // namespace hb
