#include "experiments/runner.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <limits>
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

// Formats seconds as m:ss.
std::string Clock2(double s) {
  const int total = static_cast<int>(s + 0.5);
  return StrCat(total / 60, ":", total % 60 < 10 ? "0" : "", total % 60);
}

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


namespace {

// A number from a method's effective options, or `fallback` when absent or
// not a number.
double OptionNumber(const ConfigNode& options, const std::string& key, double fallback) {
  const ConfigNode* n = options.Find(key);
  if (!n || !n->IsScalar()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(n->scalar().c_str(), &end);
  return end && *end == '\0' && std::isfinite(v) ? v : fallback;
}

std::string OptionText(const ConfigNode& options, const std::string& key) {
  const ConfigNode* n = options.Find(key);
  return n && n->IsScalar() ? n->scalar() : std::string();
}

// The cost model's constants: seconds of one core of the 2-core build
// machine, from the per-method figures of docs/performance.md (8 cameras,
// 28 keypoints: dlt 2.5 us and robust triangulation 9.7 us per
// keypoint-frame; two_stage's fit beyond its triangulation ~1.5 ms per frame;
// the bspline fit ~10 ms per frame; the default mlp 47 ms per AdamW iteration
// of 900 frames, the paper-sized one 7.8 s).
constexpr double kDltPerViewS = 0.31e-6;               // per frame x keypoint x camera
constexpr double kRobustPerViewS = 0.16e-6;            // ... plus
constexpr double kRobustPerPairS = 0.3e-6;             // per frame x keypoint x camera pair
constexpr double kTwoStageFitPerMarkerS = 54e-6;       // per frame x keypoint
constexpr double kBSplinePerObservationS = 45e-6;      // per frame x keypoint x camera
constexpr double kMlpPerObservationS = 0.13e-6;        // per AdamW iteration x frame x keypoint x camera
constexpr double kMlpPerWeightS = 0.55e-9;             // per AdamW iteration x frame x network weight
constexpr double kMlpPretrainShare = 0.3;              // a pretraining iteration's share of a network pass
constexpr double kUnknownMethodPerFrameS = 1e-3;       // a plugin the model does not know

}  // namespace

double ExpectedTaskCost(const ExperimentSpec& point, const TaskSpec& task) {
  const DataOptions& data = point.data;
  const double frames =
      data.source == "synthetic" ? std::max(1.0, data.duration_s * data.fps_hz) : 300.0;
  const double cameras = data.source == "synthetic" && data.rig == "ring"
                             ? std::max(2, data.num_cameras)
                             : 8.0;
  const double keypoints = 28;
  const double views = keypoints * cameras;
  const double pairs = keypoints * cameras * (cameras - 1) / 2;
  const double robust = frames * (kRobustPerViewS * views + kRobustPerPairS * pairs);
  const double two_stage = robust + frames * kTwoStageFitPerMarkerS * keypoints;
  const std::string& plugin = task.method->plugin;
  const ConfigNode& options = task.method->effective;
  double cost = frames * kUnknownMethodPerFrameS;
  if (plugin == "dlt") {
    cost = frames * kDltPerViewS * views;
  } else if (plugin == "robust_triangulation") {
    cost = robust;
  } else if (plugin == "two_stage") {
    cost = two_stage;
  } else if (plugin == "end_to_end") {
    if (OptionText(options, "trajectory") == "mlp") {
      // Weights of the network: 2 L inputs, the hidden widths, one output per
      // coordinate (~34).
      double weights = 0, previous = 2 * OptionNumber(options, "mlp_encoding_frequencies", 17);
      if (const ConfigNode* widths = options.Find("mlp_hidden_widths");
          widths && widths->IsSequence())
        for (const ConfigNode& w : widths->items()) {
          const double width = w.IsScalar() ? std::strtod(w.scalar().c_str(), nullptr) : 0;
          weights += previous * width;
          previous = width;
        }
      weights += previous * 34;
      const double pass = kMlpPerWeightS * weights;
      cost = two_stage +
             frames * OptionNumber(options, "mlp_iterations", 2000) *
                 (pass + kMlpPerObservationS * views) +
             frames * OptionNumber(options, "mlp_pretrain_iterations", 500) * kMlpPretrainShare *
                 pass;
    } else {
      cost = two_stage + frames * kBSplinePerObservationS * views;
    }
  }
  // The held-out-camera metrics reconstruct once more without each camera.
  if (point.metrics.held_out_camera) cost *= 1 + cameras;
  return cost;
}

RemainingTimeEstimate::RemainingTimeEstimate(std::vector<double> costs, int jobs)
    : costs_(std::move(costs)),
      started_at_(costs_.size(), std::numeric_limits<double>::quiet_NaN()),
      finished_(costs_.size(), false),
      jobs_(std::max(1, jobs)) {
  // A task of no expected cost still takes some time.
  double largest = 0;
  for (double c : costs_) largest = std::max(largest, c);
  for (double& c : costs_) c = std::max(c, 1e-6 * std::max(largest, 1.0));
}

void RemainingTimeEstimate::Start(size_t task, double at_s) {
  HB_CHECK(task < costs_.size(), "task ", task, " of ", costs_.size());
  started_at_[task] = at_s;
}

void RemainingTimeEstimate::Finish(size_t task, double at_s) {
  HB_CHECK(task < costs_.size() && !finished_[task], "task ", task, " of ", costs_.size(),
           " finished twice or unknown");
  finished_[task] = true;
  const double started = std::isnan(started_at_[task]) ? at_s : started_at_[task];
  done_cost_ += costs_[task];
  done_seconds_ += std::max(0.0, at_s - started);
  ++done_;
}

double RemainingTimeEstimate::Remaining(double now_s) const {
  if (done_ == 0) return -1;
  const double seconds_per_cost = done_seconds_ / done_cost_;
  double work = 0, longest = 0;
  for (size_t i = 0; i < costs_.size(); ++i) {
    if (finished_[i]) continue;
    double left = seconds_per_cost * costs_[i];
    if (!std::isnan(started_at_[i])) left = std::max(0.0, left - (now_s - started_at_[i]));
    work += left;
    longest = std::max(longest, left);
  }
  return std::max(work / jobs_, longest);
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

// Progress of a run: on a terminal a bar with the remaining time
// (RemainingTimeEstimate over the tasks' expected costs) and, under it, one
// line per task running for more than kShowAfterS with what its method last
// reported (ProgressSink); without a terminal one line per task done, and a
// line per long task every kPlainEveryS. Failures always. Nothing here
// reaches a result.
class Progress {
 public:
  static constexpr double kShowAfterS = 2;     // a task's own line from then on
  static constexpr double kRedrawEveryS = 0.2;  // terminal redraws at most this often
  static constexpr double kPlainEveryS = 30;    // plain lines of a long task

  Progress(std::vector<double> costs, int jobs, bool enabled, std::ostream& log)
      : total_(costs.size()), enabled_(enabled), tty_(enabled && isatty(fileno(stderr))),
        log_(log), start_(Clock::now()), running_(costs.size()),
        estimate_(std::move(costs), jobs) {
    for (size_t i = 0; i < running_.size(); ++i) running_[i].sink = TaskSink(this, i);
  }
  ~Progress() {
    if (!tty_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    Draw();
    std::fprintf(stderr, "\n");
  }

  // Task i (of the costs given) starts; returns the sink its method reports to.
  ProgressSink* Start(size_t i, const TaskSpec& t) {
    std::lock_guard<std::mutex> lock(mutex_);
    Running& r = running_[i];
    r.active = true;
    r.started = Clock::now();
    r.last_plain = r.started;
    r.label = StrCat(t.trial_id, " ", t.detector->name, " ", t.method->name);
    estimate_.Start(i, Seconds(r.started));
    return &r.sink;
  }

  void Done(size_t i, const TaskSpec& t, const TaskRecord& r) {
    std::lock_guard<std::mutex> lock(mutex_);
    const int n = ++done_;
    if (r.status != "ok") ++failed_;
    running_[i].active = false;
    estimate_.Finish(i, Elapsed());
    if (r.status != "ok")
      log_ << (tty_ ? "\r\033[J" : "") << "task " << t.id << " (" << t.trial_id << " "
           << r.detector << " " << r.method << ") failed: " << r.error << "\n";
    if (tty_) {
      Draw();
    } else if (enabled_) {
      log_ << "[" << n << "/" << total_ << "] " << t.trial_id << " " << r.detector << " "
           << r.method << ": " << r.status << " ("
           << FormatDouble(std::round(r.wall_seconds * 100) / 100) << " s)\n";
    }
  }
  int done() const { return done_; }
  int failed() const { return failed_; }
  double Elapsed() const { return Seconds(Clock::now()); }

 private:
  class TaskSink : public ProgressSink {
   public:
    TaskSink() = default;
    TaskSink(Progress* progress, size_t task) : progress_(progress), task_(task) {}
    void Report(std::string_view stage, int iteration, int max_iterations, double cost) override {
      if (progress_) progress_->Report(task_, stage, iteration, max_iterations, cost);
    }

   private:
    Progress* progress_ = nullptr;
    size_t task_ = 0;
  };

  struct Running {
    TaskSink sink;
    bool active = false;
    Clock::time_point started, last_plain;
    std::string label;  // trial detector method
    std::string stage;  // "" until the method reports
    int iteration = 0, max_iterations = 0;
    double cost = 0;
  };

  double Seconds(Clock::time_point t) const {
    return std::chrono::duration<double>(t - start_).count();
  }

  void Report(size_t i, std::string_view stage, int iteration, int max_iterations, double cost) {
    if (!enabled_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    Running& r = running_[i];
    if (!r.active) return;
    if (r.stage != stage) r.stage.assign(stage.data(), stage.size());
    r.iteration = iteration;
    r.max_iterations = max_iterations;
    r.cost = cost;
    const Clock::time_point now = Clock::now();
    if (tty_) {
      if (Seconds(now) - last_draw_s_ >= kRedrawEveryS) Draw();
    } else if (std::chrono::duration<double>(now - r.last_plain).count() >= kPlainEveryS) {
      r.last_plain = now;
      log_ << "  " << r.label << ": " << TaskLine(r) << "\n";
    }
  }

  // "two_stage: IK 120/300, cost 0.0123"
  static std::string TaskLine(const Running& r) {
    std::string line = r.stage + " " + std::to_string(r.iteration);
    if (r.max_iterations > 0) line += "/" + std::to_string(r.max_iterations);
    if (std::isfinite(r.cost)) {
      char cost[32];
      std::snprintf(cost, sizeof cost, "%.4g", r.cost);
      line += StrCat(", cost ", cost);
    }
    return line;
  }

  // Redraws the bar and the running tasks' lines under it, leaving the
  // cursor on the bar's line (mutex held, terminal only).
  void Draw() {
    const double elapsed = Elapsed();
    last_draw_s_ = elapsed;
    const double remaining = estimate_.Remaining(elapsed);
    const int width = 30;
    const int filled = total_ ? static_cast<int>(width * done_ / total_) : width;
    std::string out = StrCat("\r\033[K[", std::string(filled, '#'), std::string(width - filled, ' '),
                             "] ", done_, "/", total_, " tasks, ", failed_, " failed, elapsed ",
                             Clock2(elapsed), ", remaining ~",
                             remaining < 0 ? std::string("?") : Clock2(remaining), " ");
    int lines = 0;
    const Clock::time_point now = Clock::now();
    for (const Running& r : running_) {
      if (!r.active || r.stage.empty() ||
          std::chrono::duration<double>(now - r.started).count() < kShowAfterS)
        continue;
      std::string line = StrCat("  ", r.label, ": ", TaskLine(r));
      if (line.size() > 120) line.resize(120);
      out += "\n\033[K" + line;
      ++lines;
    }
    for (int k = lines; k < drawn_lines_; ++k) out += "\n\033[K";
    const int down = std::max(lines, drawn_lines_);
    if (down > 0) out += StrCat("\033[", down, "A");
    drawn_lines_ = lines;
    std::fputs(out.c_str(), stderr);
    std::fflush(stderr);
  }

  const size_t total_;
  const bool enabled_, tty_;
  std::ostream& log_;
  const Clock::time_point start_;
  std::mutex mutex_;
  std::vector<Running> running_;  // by task index; active while it runs
  RemainingTimeEstimate estimate_;
  int done_ = 0, failed_ = 0;
  int drawn_lines_ = 0;  // task lines under the bar on the terminal
  double last_draw_s_ = -1;
};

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
  std::vector<double> costs(todo.size());
  for (size_t i = 0; i < todo.size(); ++i)
    costs[i] = ExpectedTaskCost(expanded.points[todo[i]->sweep_point], *todo[i]);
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
    Progress progress(costs, options.jobs, options.progress, log);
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
      << summary.failed << " in " << Clock2(elapsed) << "\n";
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
