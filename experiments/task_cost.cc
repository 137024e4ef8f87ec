// The runner's cost model and remaining-time estimate (declared in
// experiments/runner.h; docs/running.md "Order and progress"): expected
// seconds per task, which order the tasks and weight the estimate, never a
// result.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "experiments/runner.h"
#include "methods/end_to_end.h"
#include "methods/two_stage.h"

namespace hb {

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
// A two_stage task that takes its fit from the run's cache still turns it
// into a reconstruction (forward kinematics per frame): per frame x keypoint.
constexpr double kTwoStageReusedPerMarkerS = 0.5e-6;

// The cache key (TwoStageFitKey, methods/two_stage.h) of the two-stage fit a
// task computes through CachedTwoStageFit: of a two_stage task's own options,
// of end_to_end's initialisation (EndToEndOptions::InitOptions); "" for other
// methods, or options that do not parse (then nothing is shared).
std::string TwoStageFitOptions(const TaskSpec& task) {
  const std::set<std::string> ignored = {"name", "plugin"};
  try {
    TwoStageOptions two_stage;
    if (task.method->plugin == "two_stage") {
      TwoStageOptions::Fields().Apply(task.method->effective, &two_stage, ignored);
    } else if (task.method->plugin == "end_to_end") {
      EndToEndOptions e;
      EndToEndOptions::Fields().Apply(task.method->effective, &e, ignored);
      two_stage = e.InitOptions();
    } else {
      return "";
    }
    return TwoStageFitKey(two_stage);
  } catch (const Error&) {
    return "";
  }
}

// A task's expected cost; the part of it that is the two-stage fit of the
// main reconstruction (robust triangulation and the model fit; 0 for methods
// without one); what the task still costs when it takes that fit from the
// run's cache instead.
struct TaskCost {
  double total = 0;
  double two_stage_fit = 0;
  double with_cached_fit = 0;
};

TaskCost ExpectedCostParts(const ExperimentSpec& point, const TaskSpec& task) {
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
  TaskCost out;
  const std::string& plugin = task.method->plugin;
  const ConfigNode& options = task.method->effective;
  double cost = frames * kUnknownMethodPerFrameS;
  if (plugin == "dlt") {
    cost = frames * kDltPerViewS * views;
  } else if (plugin == "robust_triangulation") {
    cost = robust;
  } else if (plugin == "two_stage") {
    cost = two_stage;
    out.two_stage_fit = two_stage;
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
    out.two_stage_fit = two_stage;
  }
  // The held-out-camera metrics reconstruct once more without each camera
  // (those fits are never shared: the cache serves only the full rig).
  if (point.metrics.held_out_camera) cost *= 1 + cameras;
  out.total = cost;
  out.with_cached_fit = cost - out.two_stage_fit;
  if (plugin == "two_stage") out.with_cached_fit += frames * keypoints * kTwoStageReusedPerMarkerS;
  return out;
}

}  // namespace

double ExpectedTaskCost(const ExperimentSpec& point, const TaskSpec& task) {
  return ExpectedCostParts(point, task).total;
}

std::vector<double> ExpectedRunCosts(const ExpandedExperiment& expanded,
                                     const std::vector<const TaskSpec*>& tasks) {
  std::vector<TaskCost> parts(tasks.size());
  // Tasks computing the same two-stage fit in the run's cache: the scope the
  // runner gives the cache (detections and model of the sweep point) and the
  // fit's options.
  std::map<std::string, std::vector<size_t>> groups;
  for (size_t i = 0; i < tasks.size(); ++i) {
    const TaskSpec& t = *tasks[i];
    parts[i] = ExpectedCostParts(expanded.points[t.sweep_point], t);
    const std::string fit = TwoStageFitOptions(t);
    if (!fit.empty())
      groups[StrCat(t.detections_id, "\n", t.sweep_point, "\n", fit)].push_back(i);
  }
  std::vector<double> costs(tasks.size());
  for (size_t i = 0; i < tasks.size(); ++i) costs[i] = parts[i].total;
  for (const auto& [key, members] : groups) {
    // The costliest (the first of equals) starts first and computes the fit;
    // the others take it from the cache.
    size_t first = members[0];
    for (size_t i : members)
      if (parts[i].total > parts[first].total) first = i;
    for (size_t i : members)
      if (i != first) costs[i] = parts[i].with_cached_fit;
  }
  return costs;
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

}  // namespace hb
