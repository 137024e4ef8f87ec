#include "results/metrics.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "results/metrics_internal.h"

namespace hb {

namespace metrics_internal {

double Mean(const std::vector<double>& v) {
  HB_CHECK(!v.empty());
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

// Whether point (t, j) is a reconstruction the metric can evaluate: finite,
// and (when a status array is given) valid or interpolated.
bool IsReconstructed(const Points3D& points, const std::vector<PointStatus>& status, int t,
                     int j) {
  if (!status.empty()) {
    const PointStatus s = status[static_cast<size_t>(t) * points.num_points() + j];
    if (s != PointStatus::kValid && s != PointStatus::kInterpolated) return false;
  }
  return points.at(t, j).allFinite();
}

void CheckStatusSize(const Points3D& points, const std::vector<PointStatus>& status,
                     const char* what) {
  const size_t expected = static_cast<size_t>(points.num_frames()) * points.num_points();
  if (!status.empty() && status.size() != expected)
    HB_THROW(what, ": point_status has ", status.size(), " entries for ", points.num_frames(),
             " frames x ", points.num_points(), " points (", expected, " expected)");
}


MetricStatus StatusOf(const PointCounts& counts) {
  return counts.used > 0 ? MetricStatus::kOk : MetricStatus::kNoUsablePoints;
}

}  // namespace metrics_internal

// ---------------------------------------------------------------------------
// Records
// ---------------------------------------------------------------------------

const char* MetricStatusName(MetricStatus status) {
  switch (status) {
    case MetricStatus::kOk:
      return "ok";
    case MetricStatus::kNoUsablePoints:
      return "no_usable_points";
  }
  return "unknown";
}

const char* PointReasonName(PointReason reason) {
  switch (reason) {
    case PointReason::kMissingDetection:
      return "missing_detection";
    case PointReason::kLowConfidence:
      return "low_confidence";
    case PointReason::kMissingReconstruction:
      return "missing_reconstruction";
    case PointReason::kBehindCamera:
      return "behind_camera";
    case PointReason::kProjectionFailed:
      return "projection_failed";
    case PointReason::kNoGroundTruth:
      return "no_ground_truth";
    case PointReason::kDegenerate:
      return "degenerate";
    case PointReason::kUnobserved:
      return "unobserved";
  }
  return "unknown";
}

int64_t PointCounts::ExcludedTotal() const {
  return std::accumulate(excluded.begin(), excluded.end(), int64_t{0});
}

int64_t PointCounts::FailedTotal() const {
  return std::accumulate(failed.begin(), failed.end(), int64_t{0});
}

void PointCounts::Merge(const PointCounts& other) {
  considered += other.considered;
  used += other.used;
  for (int i = 0; i < kNumPointReasons; ++i) {
    excluded[i] += other.excluded[i];
    failed[i] += other.failed[i];
  }
}

std::string PointCounts::ToString() const {
  auto list = [](const std::array<int64_t, kNumPointReasons>& counts) {
    std::vector<std::string> parts;
    for (int i = 0; i < kNumPointReasons; ++i)
      if (counts[i] > 0)
        parts.push_back(StrCat(PointReasonName(static_cast<PointReason>(i)), " ", counts[i]));
    return parts.empty() ? std::string("none") : Join(parts, ", ");
  };
  return StrCat("used ", used, " of ", considered, "; excluded: ", list(excluded),
                "; failed: ", list(failed));
}

std::vector<int> ResolveKeypoints(const KeypointSet& keypoints, const std::string& subset,
                                  const std::vector<std::string>& names) {
  std::vector<int> out;
  if (!names.empty()) {
    for (const std::string& name : names) {
      const int index = keypoints.Find(name);
      if (index < 0)
        HB_THROW(UnknownNameMessage(StrCat("keypoint in set '", keypoints.name(), "'"), name,
                                    keypoints.names()));
      if (std::find(out.begin(), out.end(), index) != out.end())
        HB_THROW("keypoint_names: '", name, "' is listed twice");
      out.push_back(index);
    }
    return out;
  }
  if (subset == "hand") return keypoints.hand_indices();
  if (subset == "all") {
    out.resize(keypoints.size());
    std::iota(out.begin(), out.end(), 0);
    return out;
  }
  HB_THROW(UnknownNameMessage("keypoint_subset", subset, {"all", "hand"}));
}

const OptionFields<MetricKeypointOptions>& MetricKeypointOptions::Fields() {
  using O = MetricKeypointOptions;
  static const auto* f =
      &(*new OptionFields<O>("MetricKeypointOptions"))
           .Add("keypoint_subset", &O::keypoint_subset, "",
                "keypoints evaluated: hand (the paper's 21) or all", Rule::OneOf({"hand", "all"}))
           .Add("keypoint_names", &O::keypoint_names, "",
                "explicit keypoints (overrides keypoint_subset when non-empty)");
  return *f;
}

// ---------------------------------------------------------------------------
// MetricsOptions
// ---------------------------------------------------------------------------

const OptionFields<MetricsOptions>& MetricsOptions::Fields() {
  using O = MetricsOptions;
  static const auto* f =
      &(*new OptionFields<O>("MetricsOptions"))
           .Add("gc_thresholds_px", &O::gc_thresholds_px, "px", "d values reported as GC_d",
                Rule::NonNegative())
           .Add("confidence_threshold", &O::confidence_threshold, "",
                "lambda: detections with confidence above it count (GC and pixel MPJPE)",
                Rule::UnitInterval())
           .Add("gc_convention", &O::gc_convention, "",
                "paper: the formula of G.1; authors_code: >= lambda, 200/199 px grid, "
                "GC_d read on the grid",
                Rule::OneOf({"paper", "authors_code"}))
           .Add("confidence_inclusive", &O::confidence_inclusive, "",
                "confidence >= lambda instead of > (paper convention only)")
           .Add("distance_inclusive", &O::distance_inclusive, "",
                "error <= d instead of < (paper convention only)")
           .Add("curve_max_px", &O::curve_max_px, "px", "largest d of the GC curve",
                Rule::NonNegative())
           .Add("curve_step_px", &O::curve_step_px, "px",
                "spacing of the GC curve (paper convention only)", Rule::Positive())
           .Add("mpjpe_angle_model", &O::mpjpe_angle_model, "",
                "pixel MPJPE angle: paper (fov / resolution) or focal_length (atan(error / f))",
                Rule::OneOf({"paper", "focal_length"}))
           .AddGroup("", &O::keypoints, MetricKeypointOptions::Fields())
           .Add("held_out_camera", &O::held_out_camera, "",
                "also fit without each camera and report GC on it")
           .Add("require_convergence", &O::require_convergence, "",
                "a task whose method had a solve that did not converge is failed (false: ok, "
                "counted as not converged in status and reports)")
           .Add("detector_metrics", &O::detector_metrics, "",
                "detector 2D metrics per task: auto (ground truth when the trial has it, else "
                "agreement with the other cameras), ground_truth, agreement or off",
                Rule::OneOf({"auto", "ground_truth", "agreement", "off"}))
           .Add("pck_thresholds_px", &O::pck_thresholds_px, "px",
                "d of the detector metrics' PCK@d (finite, strictly increasing)", Rule::Positive())
           .Add("pck_auc_max_px", &O::pck_auc_max_px, "px",
                "the detector metrics' AUC integrates PCK(d) over 0..this, divided by it",
                Rule::Positive())
           .Add("detector_gross_px", &O::detector_gross_px, "px",
                "gross detector error for the AUROC of confidence", Rule::Positive())
           .Add("detector_confidence_bins", &O::detector_confidence_bins, "",
                "equal-count confidence bins of the detector calibration metrics",
                Rule::AtLeast(1));
  return *f;
}

void MetricsOptions::Check() const {
  Fields().Check(*this);
  for (size_t k = 0; k < pck_thresholds_px.size(); ++k) {
    const double d = pck_thresholds_px[k];
    if (!std::isfinite(d))
      HB_THROW("MetricsOptions::pck_thresholds_px[", k, "] = ", FormatDouble(d),
               ". Violated constraint: finite");
    if (k > 0 && !(d > pck_thresholds_px[k - 1]))
      HB_THROW("MetricsOptions::pck_thresholds_px[", k, "] = ", FormatDouble(d),
               " <= the threshold before it (", FormatDouble(pck_thresholds_px[k - 1]),
               "). Violated constraint: strictly increasing");
  }
  for (const auto& [name, v] : {std::make_pair("pck_auc_max_px", pck_auc_max_px),
                                std::make_pair("detector_gross_px", detector_gross_px)})
    if (!std::isfinite(v))
      HB_THROW("MetricsOptions::", name, " = ", FormatDouble(v), ". Violated constraint: finite");
}

GeometricConsistencyOptions MetricsOptions::Gc() const {
  GeometricConsistencyOptions o;
  if (gc_convention == "authors_code") {
    o = GeometricConsistencyOptions::AuthorsCode();
  } else {
    o.confidence_inclusive = confidence_inclusive;
    o.distance_inclusive = distance_inclusive;
    o.curve_step_px = curve_step_px;
  }
  o.confidence_threshold = confidence_threshold;
  o.thresholds_px = gc_thresholds_px;
  o.curve_max_px = curve_max_px;
  o.keypoints = keypoints;
  return o;
}

PixelMpjpeOptions MetricsOptions::PixelMpjpe() const {
  PixelMpjpeOptions o;
  o.confidence_threshold = confidence_threshold;
  o.confidence_inclusive = gc_convention == "authors_code" ? true : confidence_inclusive;
  o.angle_model = mpjpe_angle_model;
  o.keypoints = keypoints;
  return o;
}

}  // namespace hb