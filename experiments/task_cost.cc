// The runner's cost model and remaining-time estimate (declared in
// experiments/runner.h; docs/running.md "Order and progress"): expected
// seconds per task, which order the tasks and weight the estimate, never a
// result.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "core/error.h"
#include "experiments/runner.h"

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

}  // namespace hb
