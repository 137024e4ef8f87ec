#include "experiments/runner.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "core/error.h"
#include "core/random.h"
#include "core/trial_hash.h"
#include "core/version.h"
#include "experiments/detector_stats_commands.h"
#include "experiments/effective_config.h"
#include "experiments/recordings_source.h"
#include "experiments/run_progress.h"
#include "results/task_metrics.h"

namespace hb {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

std::string CodeVersion() { return StrCat(HandbenchVersion(), " (git ", GitRevision(), ")"); }

// The run directory's tasks/ (or data/) must be a directory, if it exists:
// a file there would make every task read as missing.
void CheckNotAFile(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    HB_THROW(dir, ": is a file, expected a directory (a run directory holds tasks/ and data/)");
}

void EnsureWritableDir(const std::string& dir) {
  CheckNotAFile(dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) HB_THROW(dir, ": cannot create output directory: ", ec.message());
  const std::string probe = dir + "/.handbench_write_test";
  {
    std::ofstream out(probe);
    out << "probe\n";
    out.flush();
    if (!out) HB_THROW(dir, ": output directory is not writable (or the disk is full)");
  }
  fs::remove(probe, ec);
}

std::string TaskPath(const std::string& out_dir, const std::string& id) {
  return out_dir + "/tasks/" + id + ".h5";
}
std::string DataPath(const std::string& out_dir, const std::string& id) {
  return out_dir + "/data/" + id + ".h5";
}

enum class TaskState { kMissing, kOk, kFailed, kCorrupt };

// Reads a task file's record if it exists, is readable and matches the task.
TaskState ProbeTaskFile(const std::string& path, const TaskSpec& task, std::string* detail) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return TaskState::kMissing;
  try {
    const ResultFile f = ResultFile::Open(path);
    const TaskRecord r = f.ReadTaskRecord(task.id);
    if (r.config_yaml != task.effective_config) {
      *detail = "its config differs from the task's";
      return TaskState::kCorrupt;
    }
    if (r.status == "ok") {
      // The reconstruction must be readable too.
      f.ReadReconstruction(r.trial_id, r.detector, r.method);
      if (!r.converged())
        *detail = StrCat(r.solves_not_converged, " of ", r.solves, " solves did not converge");
      return TaskState::kOk;
    }
    *detail = r.error;
    return TaskState::kFailed;
  } catch (const Error& e) {
    *detail = e.what();
    return TaskState::kCorrupt;
  }
}

// Caches values by key across the tasks of one run: each is computed once,
// by whichever worker needs it first (the others wait for it).
template <typename Entry>
class OnceCache {
 public:
  std::shared_ptr<const Entry> Get(const std::string& key,
                                   const std::function<std::shared_ptr<const Entry>()>& make) {
    std::shared_future<std::shared_ptr<const Entry>> future;
    std::promise<std::shared_ptr<const Entry>> promise;
    bool mine = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = entries_.find(key);
      if (it == entries_.end()) {
        future = promise.get_future().share();
        entries_.emplace(key, future);
        mine = true;
      } else {
        future = it->second;
      }
    }
    if (mine) {
      try {
        promise.set_value(make());
      } catch (...) {
        promise.set_exception(std::current_exception());
      }
    }
    return future.get();
  }

 private:
  std::mutex mutex_;
  std::map<std::string, std::shared_future<std::shared_ptr<const Entry>>> entries_;
};

// Trials and detections, by TaskSpec::detections_id.
struct DataEntry {
  Trial trial;            // rig, keypoints, ground truth + this detector's detections
  std::string detector;   // detector label
  std::vector<std::string> detector_notes;  // Detector::DetectWithNotes
  // TrialDataHashHex of the trial as loaded (detections are not hashed, so
  // a trial read back from a data file hashes as the one generated).
  std::string trial_data_hash;
};
using DataCache = OnceCache<DataEntry>;

// Detector metrics by DetectorMetricsKey: shared by the tasks of every method.
using DetectorMetricsCache = OnceCache<DetectorMetricsEntry>;

// The methods' shared intermediates (core/plugins.h IntermediateCache), one
// store for the run; each task sees it through a scope naming its
// detections (data id) and model (sweep point), for exactly the
// observations, rig and model the task passes its method.
using IntermediateStore = OnceCache<void>;
class ScopedIntermediates : public IntermediateCache {
 public:
  ScopedIntermediates(IntermediateStore* store, std::string scope,
                      const Observations2D* observations, const Rig* rig,
                      const KinematicModel* model)
      : store_(store), scope_(std::move(scope)), observations_(observations), rig_(rig),
        model_(model) {}
  bool Covers(const Observations2D* observations, const Rig* rig,
              const KinematicModel* model) const override {
    return observations == observations_ && rig == rig_ && model == model_;
  }
  std::shared_ptr<const void> GetOrCompute(
      const std::string& key, const std::function<std::shared_ptr<const void>()>& compute) override {
    return store_->Get(scope_ + "\n" + key, compute);
  }

 private:
  IntermediateStore* store_;
  std::string scope_;
  const Observations2D* observations_;
  const Rig* rig_;
  const KinematicModel* model_;
};

}  // namespace

// (declared in experiments/runner.h)
// Writes a file through `fill` into a temporary name in the same directory,
// then renames it into place, so a killed run never leaves a half-written
// file under the final name.
void AtomicWrite(const std::string& final_path, const std::function<void(ResultFile&)>& fill) {
  static std::atomic<int> counter{0};
  const std::string tmp =
      StrCat(final_path, ".tmp.", getpid(), ".", counter.fetch_add(1));
  try {
    ResultFile f = ResultFile::Create(tmp);
    fill(f);
    f.Flush();
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, final_path, ec);
  if (ec) {
    // The reason first: removing the temporary file resets ec ("Success").
    const std::string reason = ec.message();
    fs::remove(tmp, ec);
    HB_THROW(final_path, ": cannot move the finished file into place: ", reason);
  }
}

Observations2D DetectOnTrial(const ExperimentSpec& point, const TaskSpec& task, const Trial& trial,
                             const Plugins& plugins, std::vector<std::string>* notes) {
  auto detector = plugins.detectors.Create(task.detector->plugin, task.detector->options);
  DetectorInput in;
  in.rig = &trial.rig;
  in.keypoints = &trial.keypoints;
  in.ground_truth = trial.ground_truth ? &*trial.ground_truth : nullptr;
  in.num_frames =
      trial.ground_truth ? trial.ground_truth->keypoints_in_world.num_frames() : trial.num_frames;
  in.num_frames_estimated = !trial.ground_truth && trial.num_frames > 0;
  in.fps_hz = point.data.fps_hz;
  in.trial_id = task.trial_id;
  in.video_paths = trial.video_paths;
  in.config_dir = ExperimentConfigDir(point);
  if (point.data.source == "recordings") in.source_path = RecordingTrialDir(point, task.trial_id);
  in.seed = task.detection_seed;
  std::vector<std::string> detector_notes;
  Observations2D obs = detector->DetectWithNotes(in, &detector_notes);
  if (notes) *notes = std::move(detector_notes);
  obs.Validate(StrCat("detector '", task.detector->name, "'"));
  return obs;
}

std::string DetectorLabel(const TaskSpec& task, bool has_sweep) {
  return has_sweep ? StrCat(task.detector->name, "@p", task.sweep_point) : task.detector->name;
}

namespace {

// Which tasks of the shard to run: those without a matching "ok" result.
// Failed tasks are retried (a fixed bug or a transient error may pass now);
// unusable result files are said and redone.
std::vector<const TaskSpec*> PlanTasks(const std::vector<TaskSpec>& tasks,
                                       const std::string& out_dir, RunSummary* summary,
                                       std::ostream& log) {
  std::vector<const TaskSpec*> todo;
  for (const TaskSpec& t : tasks) {
    std::string detail;
    switch (ProbeTaskFile(TaskPath(out_dir, t.id), t, &detail)) {
      case TaskState::kOk: ++summary->skipped; break;
      case TaskState::kFailed: todo.push_back(&t); break;
      case TaskState::kCorrupt:
        log << "task " << t.id << ": result file unusable (" << detail << "); running it again\n";
        ++summary->redone;
        todo.push_back(&t);
        break;
      case TaskState::kMissing: todo.push_back(&t); break;
    }
  }
  return todo;
}

// What the tasks of one run share: its inputs and the caches filled by
// whichever task needs an entry first.
struct RunContext {
  const ExpandedExperiment& expanded;
  const Plugins& plugins;
  const TrialSource& trials;
  const ModelSource& models;
  const RunOptions& options;
  bool has_sweep = false;
  DataCache data;
  DetectorMetricsCache detector_metrics;
  IntermediateStore intermediates;
  std::mutex model_mutex;
  std::map<int, std::shared_ptr<const KinematicModel>> model_cache;

  std::shared_ptr<const KinematicModel> Model(const TaskSpec& t) {
    if (!models)
      HB_THROW("method '", t.method->name, "' needs a kinematic model, and none is configured");
    std::lock_guard<std::mutex> lock(model_mutex);
    auto& m = model_cache[t.sweep_point];
    if (!m) m = models(expanded.points[t.sweep_point]);
    return m;
  }
};

// A task's trial and detections: read back from OUT/data/<detections id>.h5
// when it holds them for this config, else made (trial source, then
// detector) and written there. Shared by the tasks of every method.
std::shared_ptr<const DataEntry> LoadTaskData(RunContext& run, const TaskSpec& t,
                                              const std::string& label) {
  return run.data.Get(t.detections_id, [&] {
    const ExperimentSpec& point = run.expanded.points[t.sweep_point];
    const std::string path = DataPath(run.options.out_dir, t.detections_id);
    auto entry = std::make_shared<DataEntry>();
    entry->detector = label;
    std::error_code ec;
    if (fs::exists(path, ec)) {
      try {
        const ResultFile f = ResultFile::Open(path);
        // One detector per data file; its label is the one of the task that
        // made it (tasks of other sweep points share the file when only a
        // method option is swept).
        if (f.ReadMeta().config_yaml == t.detections_config) {
          entry->trial = f.ReadTrial(t.trial_id);
          if (entry->trial.observations.size() == 1) {
            entry->detector = entry->trial.observations.begin()->first;
            entry->detector_notes = f.ReadDetectionNotes(t.trial_id, entry->detector);
            entry->trial_data_hash = TrialDataHashHex(entry->trial, point.data.fps_hz);
            return std::shared_ptr<const DataEntry>(entry);
          }
        }
      } catch (const Error&) {
        // Unreadable: regenerate below.
      }
    }
    entry->trial = run.trials(point, t);
    entry->trial.observations.clear();
    entry->trial_data_hash = TrialDataHashHex(entry->trial, point.data.fps_hz);
    Observations2D obs = DetectOnTrial(point, t, entry->trial, run.plugins, &entry->detector_notes);
    entry->trial.observations.emplace(label, std::move(obs));
    AtomicWrite(path, [&](ResultFile& f) {
      f.WriteMeta({t.detections_config, point.seed, CodeVersion(), DependencyVersions(), "data"});
      f.WriteRig(entry->trial.rig);
      f.WriteTrial(entry->trial);
      f.WriteTrialDataHash(t.trial_id, entry->trial_data_hash);
      f.WriteDetectionNotes(t.trial_id, label, entry->detector_notes);
    });
    return std::shared_ptr<const DataEntry>(entry);
  });
}

// The record of a task before it runs: who it is.
TaskRecord NewRecord(const TaskSpec& t, bool has_sweep) {
  TaskRecord record;
  record.id = t.id;
  record.trial_id = t.trial_id;
  record.subject = t.subject;
  record.task = t.task;
  record.detector = DetectorLabel(t, has_sweep);
  record.method = t.method->name;
  record.sweep_point = t.sweep_point;
  record.sweep_label = t.sweep_label;
  record.config_yaml = t.effective_config;
  return record;
}

// The method's solves: counted, and not converged either noted or (with
// metrics.require_convergence) an error.
void RecordConvergence(const ExperimentSpec& point, const TaskSpec& t, const Reconstruction& rec,
                       TaskRecord* record) {
  record->solves = rec.summary.solves;
  record->solves_not_converged = rec.summary.solves_not_converged;
  if (rec.summary.solves_not_converged == 0) return;
  const std::string what =
      StrCat(rec.summary.solves_not_converged, " of ", rec.summary.solves, " solves of method '",
             t.method->name, "' stopped without meeting their convergence test");
  if (point.metrics.require_convergence)
    HB_THROW("did not converge: ", what, " (metrics.require_convergence: true)");
  record->notes.push_back("not converged: " + what);
}

// Runs one task: its data, its method, its metrics. Returns its record, with
// status "failed" and the error when anything fails (the reconstruction is
// then empty).
TaskRecord RunTask(RunContext& run, const TaskSpec& t, ProgressSink* progress,
                   std::optional<Reconstruction>* rec) {
  const ExperimentSpec& point = run.expanded.points[t.sweep_point];
  TaskRecord record = NewRecord(t, run.has_sweep);
  const auto task_start = Clock::now();
  try {
    const auto data = LoadTaskData(run, t, record.detector);
    const Trial& trial = data->trial;
    record.trial_data_hash = data->trial_data_hash;
    const Observations2D& obs = trial.observations.at(data->detector);
    for (const std::string& n : data->detector_notes) record.notes.push_back("detector: " + n);
    auto method = run.plugins.methods.Create(t.method->plugin, t.method->options);
    MethodInput in;
    in.observations = &obs;
    in.rig = &trial.rig;
    in.seed = DeriveSeed(DeriveSeed(point.seed, t.trial_id), t.id);
    std::shared_ptr<const KinematicModel> model;
    if (method->NeedsModel()) model = run.Model(t);
    in.model = model.get();
    ScopedIntermediates scope(&run.intermediates,
                              StrCat(t.detections_id, "|model of sweep point ", t.sweep_point),
                              &obs, &trial.rig, in.model);
    in.intermediates = &scope;
    in.progress = progress;
    if (point.data.source == "recordings")
      for (const std::string& w : RecordingWarnings(point, t.trial_id))
        record.notes.push_back("warning: " + w);
    *rec = method->Reconstruct(in);
    RecordConvergence(point, t, **rec, &record);
    const std::string determinacy = DeterminacySummary(**rec);
    if (!determinacy.empty()) record.notes.push_back("observability: " + determinacy);
    const GroundTruth* truth = trial.ground_truth ? &*trial.ground_truth : nullptr;
    AppendTaskMetrics(point.metrics, trial.rig, trial.keypoints, obs, **rec, truth, &record);
    const auto det = run.detector_metrics.Get(DetectorMetricsKey(t.detections_id, point.metrics), [&] {
      return std::make_shared<const DetectorMetricsEntry>(ComputeDetectorMetricsEntry(
          point.metrics, trial.rig, obs, truth, RobustTriangulatePoints));
    });
    record.metrics.insert(record.metrics.end(), det->metrics.begin(), det->metrics.end());
    record.notes.insert(record.notes.end(), det->notes.begin(), det->notes.end());
    if (point.metrics.held_out_camera)
      AppendHeldOutMetrics(point.metrics, trial.rig, obs,
                           [&](const Rig& rig, const Observations2D& sub) {
                             MethodInput held = in;
                             held.rig = &rig;
                             held.observations = &sub;
                             return method->Reconstruct(held);
                           },
                           &record);
    record.status = "ok";
  } catch (const Error& e) {
    record.status = "failed";
    record.error = e.what();
    rec->reset();
  } catch (const std::exception& e) {
    record.status = "failed";
    record.error = StrCat("internal error: ", e.what());
    rec->reset();
  }
  record.wall_seconds = std::chrono::duration<double>(Clock::now() - task_start).count();
  return record;
}

// The task's result file: its record and, when it succeeded, the reconstruction.
void WriteTaskResult(const RunContext& run, const TaskSpec& t, const TaskRecord& record,
                     const std::optional<Reconstruction>& rec) {
  AtomicWrite(TaskPath(run.options.out_dir, t.id), [&](ResultFile& f) {
    f.WriteMeta({t.effective_config, run.expanded.points[t.sweep_point].seed, CodeVersion(),
                 DependencyVersions(), "task"});
    f.WriteTaskRecord(record);
    if (rec) f.WriteReconstruction(t.trial_id, record.detector, record.method, *rec);
  });
}

// Runs `run_one` on each of `n` items with `jobs` worker threads pulling them
// in order. The first exception ends the run (after the running items) and is
// rethrown.
void RunInWorkers(size_t n, int jobs, const std::function<void(size_t)>& run_one) {
  std::atomic<size_t> next{0};
  std::vector<std::thread> workers;
  std::exception_ptr fatal;
  std::mutex fatal_mutex;
  const int n_workers = std::min<int>(jobs, std::max<size_t>(n, 1));
  for (int w = 0; w < n_workers; ++w) {
    workers.emplace_back([&] {
      for (size_t i = next++; i < n; i = next++) {
        try {
          run_one(i);
        } catch (...) {
          std::lock_guard<std::mutex> lock(fatal_mutex);
          if (!fatal) fatal = std::current_exception();
          next = n;
        }
      }
    });
  }
  for (std::thread& w : workers) w.join();
  if (fatal) std::rethrow_exception(fatal);
}

}  // namespace

RunSummary RunExperiment(const ExperimentSpec& spec, const Plugins& plugins,
                         const TrialSource& trials, const ModelSource& models,
                         const RunOptions& options, std::ostream& log) {
  if (options.jobs < 1) HB_THROW("--jobs ", options.jobs, ": need at least 1");
  const ExpandedExperiment expanded = ExpandTasks(spec, plugins);
  const std::vector<TaskSpec> tasks =
      ShardTasks(expanded.tasks, options.shard_k, options.shard_n);
  EnsureWritableDir(options.out_dir + "/tasks");
  EnsureWritableDir(options.out_dir + "/data");

  RunSummary summary;
  summary.total = static_cast<int>(tasks.size());
  std::vector<const TaskSpec*> todo = PlanTasks(tasks, options.out_dir, &summary, log);
  log << spec.name << ": " << tasks.size() << " tasks";
  if (options.shard_n > 1) log << " in shard " << options.shard_k << "/" << options.shard_n;
  log << ", " << summary.skipped << " already done, " << todo.size() << " to run with "
      << options.jobs << " job" << (options.jobs > 1 ? "s" : "") << "\n";

  // Longest first (ties in the experiment's order), so that the last task
  // to start is a short one and the jobs finish together.
  // A task that takes a fit another computes for the run's cache costs what
  // remains (ExpectedRunCosts).
  std::vector<double> costs = ExpectedRunCosts(expanded, todo);
  {
    std::vector<size_t> order(todo.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return costs[a] > costs[b]; });
    std::vector<const TaskSpec*> sorted_todo;
    std::vector<double> sorted_costs;
    for (size_t i : order) {
      sorted_todo.push_back(todo[i]);
      sorted_costs.push_back(costs[i]);
    }
    todo.swap(sorted_todo);
    costs.swap(sorted_costs);
  }

  RunContext run{expanded, plugins, trials, models, options, !spec.sweep.empty(), {}, {}, {}, {}, {}};
  double elapsed = 0;
  {
    RunProgress progress(costs, options.jobs, options.progress, log);
    // Each task's numbers depend only on its own inputs and seeds, so the
    // outputs are the same for any number of jobs. Only writing a result
    // can end the run (disk full, directory gone): a task's own failure is
    // recorded in its file.
    RunInWorkers(todo.size(), options.jobs, [&](size_t i) {
      const TaskSpec& t = *todo[i];
      std::optional<Reconstruction> rec;
      ProgressSink* sink = progress.Start(i, t);
      const TaskRecord record = RunTask(run, t, sink, &rec);
      WriteTaskResult(run, t, record, rec);
      progress.Done(i, t, record);
    });
    summary.ran = progress.done();
    summary.failed = progress.failed();
    elapsed = progress.Elapsed();
  }
  log << spec.name << ": ran " << summary.ran << ", skipped " << summary.skipped << ", failed "
      << summary.failed << " in " << MinutesSeconds(elapsed) << "\n";
  if (options.merge && options.shard_n == 1)
    summary.combined_path = MergeRun(spec, plugins, options.out_dir, log);
  return summary;
}

RunStatus InspectRun(const ExperimentSpec& spec, const Plugins& plugins, const std::string& out_dir) {
  CheckNotAFile(out_dir + "/tasks");
  const ExpandedExperiment expanded = ExpandTasks(spec, plugins);
  RunStatus s;
  s.total = static_cast<int>(expanded.tasks.size());
  for (const TaskSpec& t : expanded.tasks) {
    std::string detail;
    switch (ProbeTaskFile(TaskPath(out_dir, t.id), t, &detail)) {
      case TaskState::kOk:
        s.done.push_back(t.id);
        if (!detail.empty())
          s.not_converged.push_back(StrCat(t.id, " (", t.trial_id, " ", t.detector->name, " ",
                                           t.method->name, "): ", detail));
        break;
      case TaskState::kFailed: s.failed.push_back(t.id + ": " + detail); break;
      case TaskState::kCorrupt: s.corrupt.push_back(t.id + ": " + detail); break;
      case TaskState::kMissing:
        s.missing.push_back(StrCat(t.id, " (", t.trial_id, " ", t.detector->name, " ",
                                   t.method->name, t.sweep_label.empty() ? "" : " " + t.sweep_label,
                                   ")"));
        break;
    }
  }
  return s;
}

void PrintRunStatus(const RunStatus& s, std::ostream& out) {
  out << s.total << " tasks: " << s.done.size() << " done (" << s.not_converged.size()
      << " not converged), " << s.failed.size() << " failed, " << s.missing.size() << " missing, "
      << s.corrupt.size() << " unreadable\n";
  for (const std::string& f : s.failed) out << "  failed  " << f << "\n";
  for (const std::string& n : s.not_converged) out << "  not converged " << n << "\n";
  for (const std::string& m : s.missing) out << "  missing " << m << "\n";
  for (const std::string& c : s.corrupt) out << "  unreadable " << c << "\n";
}

std::string MergeRun(const ExperimentSpec& spec, const Plugins& plugins, const std::string& out_dir,
                     std::ostream& log) {
  CheckNotAFile(out_dir + "/tasks");
  const ExpandedExperiment expanded = ExpandTasks(spec, plugins);
  const bool has_sweep = !spec.sweep.empty();
  const std::string path = out_dir + "/results.h5";
  int missing = 0, failed = 0, ok = 0;
  AtomicWrite(path, [&](ResultFile& out) {
    out.WriteMeta({spec.root.ToYaml(), spec.seed, CodeVersion(), DependencyVersions(), "results"});
    out.WriteEffectiveConfig(EffectiveExperimentYaml(spec));
    bool rig_written = false;
    std::set<std::string> data_written;
    std::map<std::string, std::string> data_hash;  // data id -> TrialDataHashHex of its trial
    std::set<std::string> labels_written;  // "<trial>/<detector label>" with detections in `out`
    for (const TaskSpec& t : expanded.tasks) {
      std::string detail;
      const TaskState state = ProbeTaskFile(TaskPath(out_dir, t.id), t, &detail);
      if (state == TaskState::kMissing || state == TaskState::kCorrupt) {
        ++missing;
        log << "merge: task " << t.id << " (" << t.trial_id << " " << t.detector->name << " "
            << t.method->name << ") is "
            << (state == TaskState::kMissing ? "missing" : "unreadable: " + detail) << "\n";
        continue;
      }
      const ResultFile tf = ResultFile::Open(TaskPath(out_dir, t.id));
      TaskRecord record = tf.ReadTaskRecord(t.id);
      // Trial data and detections, once each.
      const std::string& data_id = t.detections_id;
      const std::string dpath = DataPath(out_dir, data_id);
      if (!data_written.count(data_id) && fs::exists(dpath)) {
        const ResultFile df = ResultFile::Open(dpath);
        Trial trial = df.ReadTrial(t.trial_id);
        data_hash[data_id] = TrialDataHashHex(trial, expanded.points[t.sweep_point].data.fps_hz);
        if (!rig_written) {
          out.WriteRig(trial.rig);
          rig_written = true;
        }
        out.WriteTrial(trial);
        out.WriteTrialDataHash(t.trial_id, data_hash[data_id]);
        data_written.insert(data_id);
        for (const auto& [label, obs] : trial.observations)
          labels_written.insert(t.trial_id + "/" + label);
      }
      // Sweep points that share detections (a swept method option) each have
      // them under their own label, next to their reconstructions.
      const std::string label = DetectorLabel(t, has_sweep);
      if (fs::exists(dpath) && labels_written.insert(t.trial_id + "/" + label).second) {
        const ResultFile df = ResultFile::Open(dpath);
        const std::vector<std::string> dets = df.Detectors(t.trial_id);
        if (dets.size() == 1)
          out.WriteObservations(t.trial_id, label, df.ReadObservations(t.trial_id, dets[0]));
      }
      // A task run before trial data hashes were recorded gets the hash of
      // its data file (the trial as the run loaded it).
      if (record.trial_data_hash.empty()) {
        const auto h = data_hash.find(data_id);
        if (h != data_hash.end()) record.trial_data_hash = h->second;
      }
      out.WriteTaskRecord(record);
      if (record.status == "ok") {
        ++ok;
        out.WriteReconstruction(t.trial_id, DetectorLabel(t, has_sweep), t.method->name,
                                tf.ReadReconstruction(t.trial_id, record.detector, record.method));
      } else {
        ++failed;
        log << "merge: task " << t.id << " (" << t.trial_id << " " << record.detector << " "
            << record.method << ") failed: " << record.error << "\n";
      }
    }
  });
  log << "merge: " << ok << " ok, " << failed << " failed, " << missing << " missing of "
      << expanded.tasks.size() << " tasks -> " << path << "\n";
  return path;
}

}  // namespace hb
