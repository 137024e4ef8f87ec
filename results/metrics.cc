#include "results/metrics.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <set>

#include "core/angles.h"
#include "core/error.h"
#include "core/median.h"

namespace hb {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();


double Mean(const std::vector<double>& v) {
  HB_CHECK(!v.empty());
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

bool PassesConfidence(double confidence, double threshold, bool inclusive) {
  return inclusive ? confidence >= threshold : confidence > threshold;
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

// Sizes of rig, observations and points must agree.
void CheckShapes(const Rig& rig, const Observations2D& observations, const Points3D& points,
                 const std::vector<PointStatus>& status, const char* what) {
  if (static_cast<int>(rig.size()) != observations.num_cameras())
    HB_THROW(what, ": the rig has ", rig.size(), " cameras but the observations have ",
             observations.num_cameras());
  if (points.num_frames() != observations.num_frames() ||
      points.num_points() != observations.num_keypoints())
    HB_THROW(what, ": the reconstruction has ", points.num_frames(), " frames x ",
             points.num_points(), " points but the observations have ",
             observations.num_frames(), " frames x ", observations.num_keypoints(),
             " keypoints");
  CheckStatusSize(points, status, what);
}

void CheckGroundTruthShape(const Points3D& estimate, const Points3D& ground_truth,
                           const KeypointSet& keypoints, const char* what) {
  if (estimate.num_frames() != ground_truth.num_frames() ||
      estimate.num_points() != ground_truth.num_points())
    HB_THROW(what, ": the reconstruction has ", estimate.num_frames(), " frames x ",
             estimate.num_points(), " points but the ground truth has ",
             ground_truth.num_frames(), " frames x ", ground_truth.num_points());
  if (estimate.num_points() != keypoints.size())
    HB_THROW(what, ": the reconstruction has ", estimate.num_points(),
             " points but keypoint set '", keypoints.name(), "' has ", keypoints.size());
}

std::vector<int> ResolveCameras(const Rig& rig, const std::vector<int>& camera_indices,
                                const char* what) {
  std::vector<int> cameras;
  if (camera_indices.empty()) {
    for (size_t c = 0; c < rig.size(); ++c) cameras.push_back(static_cast<int>(c));
    return cameras;
  }
  for (int c : camera_indices) {
    if (c < 0 || c >= static_cast<int>(rig.size()))
      HB_THROW(what, ": camera index ", c, " is out of range; the rig has ", rig.size(),
               " cameras (", Join(rig.Names(), ", "), "), allowed 0..",
               static_cast<int>(rig.size()) - 1);
    cameras.push_back(c);
  }
  return cameras;
}

// Fraction of sorted errors within d.
double FractionWithin(const std::vector<double>& sorted, double d, bool inclusive) {
  if (sorted.empty()) return kNaN;
  const auto it = inclusive ? std::upper_bound(sorted.begin(), sorted.end(), d)
                            : std::lower_bound(sorted.begin(), sorted.end(), d);
  return static_cast<double>(it - sorted.begin()) / static_cast<double>(sorted.size());
}

MetricStatus StatusOf(const PointCounts& counts) {
  return counts.used > 0 ? MetricStatus::kOk : MetricStatus::kNoUsablePoints;
}

}  // namespace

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

// ---------------------------------------------------------------------------
// Geometric consistency
// ---------------------------------------------------------------------------

GeometricConsistencyOptions GeometricConsistencyOptions::AuthorsCode() {
  GeometricConsistencyOptions o;
  o.confidence_inclusive = true;
  o.distance_inclusive = false;
  o.curve_step_px = 200.0 / 199.0;
  o.read_on_grid = true;
  return o;
}

const OptionFields<GeometricConsistencyOptions>& GeometricConsistencyOptions::Fields() {
  using O = GeometricConsistencyOptions;
  static const auto* f =
      &(*new OptionFields<O>("GeometricConsistencyOptions"))
           .Add("confidence_threshold", &O::confidence_threshold, "",
                "lambda: detections with confidence above it count", Rule::UnitInterval())
           .Add("confidence_inclusive", &O::confidence_inclusive, "",
                "false: confidence > lambda (paper); true: >= (authors' code)")
           .Add("distance_inclusive", &O::distance_inclusive, "",
                "false: error < d (paper, authors' code); true: error <= d")
           .Add("thresholds_px", &O::thresholds_px, "px", "d values reported as GC_d",
                Rule::NonNegative())
           .Add("curve_max_px", &O::curve_max_px, "px", "largest d of the GC curve",
                Rule::NonNegative())
           .Add("curve_step_px", &O::curve_step_px, "px",
                "spacing of the GC curve (authors' code: 200/199)", Rule::Positive())
           .Add("read_on_grid", &O::read_on_grid, "",
                "read GC_d at the curve grid point nearest d (authors' code)")
           .Add("keypoint_subset", &O::keypoint_subset, "",
                "keypoints evaluated: hand (the paper's 21) or all",
                Rule::OneOf({"hand", "all"}))
           .Add("keypoint_names", &O::keypoint_names, "",
                "explicit keypoints (overrides keypoint_subset when non-empty)")
           .Add("camera_indices", &O::camera_indices, "", "cameras evaluated (empty: all)",
                Rule::NonNegative());
  return *f;
}

double GeometricConsistencyResult::At(double d_px) const {
  return FractionWithin(sorted_errors_px, d_px, distance_inclusive);
}

GeometricConsistencyResult GeometricConsistency(const Rig& rig,
                                                const Observations2D& observations,
                                                const Points3D& points_in_world,
                                                const std::vector<PointStatus>& point_status,
                                                const GeometricConsistencyOptions& options) {
  options.Check();
  CheckShapes(rig, observations, points_in_world, point_status, "GeometricConsistency");
  const std::vector<int> keypoints = ResolveKeypoints(
      observations.keypoints(), options.keypoint_subset, options.keypoint_names);
  const std::vector<int> cameras =
      ResolveCameras(rig, options.camera_indices, "GeometricConsistency");

  GeometricConsistencyResult result;
  result.distance_inclusive = options.distance_inclusive;
  result.thresholds_px = options.thresholds_px;
  const double step = options.curve_step_px;
  auto effective = [&](double d) {
    return options.read_on_grid ? std::round(d / step) * step : d;
  };
  for (double d : options.thresholds_px) result.effective_thresholds_px.push_back(effective(d));
  // The grid includes curve_max_px itself when it is a multiple of the step
  // (up to rounding of max / step).
  const int num_curve = static_cast<int>(std::floor(options.curve_max_px / step + 1e-9)) + 1;
  for (int k = 0; k < num_curve; ++k) result.curve_thresholds_px.push_back(k * step);

  for (int c : cameras) {
    const Camera& camera = rig[c];
    CameraConsistency cam;
    cam.camera = c;
    std::vector<double> errors;
    for (int t = 0; t < observations.num_frames(); ++t) {
      for (int j : keypoints) {
        const Detection2D& det = observations.at(t, c, j);
        if (det.IsMissing()) {
          cam.counts.AddExcluded(PointReason::kMissingDetection);
          continue;
        }
        if (!PassesConfidence(det.confidence, options.confidence_threshold,
                              options.confidence_inclusive)) {
          cam.counts.AddExcluded(PointReason::kLowConfidence);
          continue;
        }
        // A confident detection stays in the denominator: a point the method
        // could not place (or placed behind the camera) is a failure, not a skip.
        if (!IsReconstructed(points_in_world, point_status, t, j)) {
          cam.counts.AddFailed(PointReason::kMissingReconstruction);
          errors.push_back(kInf);
          continue;
        }
        const Eigen::Vector3d p = points_in_world.at(t, j);
        if (!camera.InFront(p)) {
          cam.counts.AddFailed(PointReason::kBehindCamera);
          errors.push_back(kInf);
          continue;
        }
        const Eigen::Vector2d pixel = camera.Project(p);
        if (!pixel.allFinite()) {
          cam.counts.AddFailed(PointReason::kProjectionFailed);
          errors.push_back(kInf);
          continue;
        }
        cam.counts.AddUsed();
        errors.push_back((pixel - Eigen::Vector2d(det.u, det.v)).norm());
      }
    }
    std::sort(errors.begin(), errors.end());
    cam.status = StatusOf(cam.counts);
    for (double d : result.effective_thresholds_px)
      cam.values.push_back(FractionWithin(errors, d, options.distance_inclusive));
    result.counts.Merge(cam.counts);
    result.sorted_errors_px.insert(result.sorted_errors_px.end(), errors.begin(), errors.end());
    result.per_camera.push_back(std::move(cam));
  }
  std::sort(result.sorted_errors_px.begin(), result.sorted_errors_px.end());
  result.status = StatusOf(result.counts);
  for (double d : result.effective_thresholds_px) result.values.push_back(result.At(d));
  for (double d : result.curve_thresholds_px) result.curve.push_back(result.At(d));
  result.gc5 = result.At(effective(5));
  result.gc10 = result.At(effective(10));
  return result;
}

GeometricConsistencyResult GeometricConsistency(const Rig& rig,
                                                const Observations2D& observations,
                                                const Reconstruction& reconstruction,
                                                const GeometricConsistencyOptions& options) {
  return GeometricConsistency(rig, observations, reconstruction.keypoints_in_world,
                              reconstruction.point_status, options);
}

GeometricConsistencyResult HeldOutCameraConsistency(
    const Rig& rig, const Observations2D& observations,
    const Reconstruction& fitted_without_camera, int held_out_camera,
    const GeometricConsistencyOptions& options) {
  if (held_out_camera < 0 || held_out_camera >= static_cast<int>(rig.size()))
    HB_THROW("HeldOutCameraConsistency: held-out camera index ", held_out_camera,
             " is out of range; the rig has ", rig.size(), " cameras (",
             Join(rig.Names(), ", "), "), allowed 0..", static_cast<int>(rig.size()) - 1);
  GeometricConsistencyOptions held_out = options;
  held_out.camera_indices = {held_out_camera};
  return GeometricConsistency(rig, observations, fitted_without_camera, held_out);
}

// ---------------------------------------------------------------------------
// Pixel-derived MPJPE
// ---------------------------------------------------------------------------

const OptionFields<PixelMpjpeOptions>& PixelMpjpeOptions::Fields() {
  using O = PixelMpjpeOptions;
  static const auto* f =
      &(*new OptionFields<O>("PixelMpjpeOptions"))
           .Add("confidence_threshold", &O::confidence_threshold, "",
                "detections with confidence above it count (the paper does not say; "
                "same as GC by default)",
                Rule::UnitInterval())
           .Add("confidence_inclusive", &O::confidence_inclusive, "",
                "false: confidence > threshold; true: >=")
           .Add("angle_model", &O::angle_model, "",
                "paper: error * fov / resolution; focal_length: atan(error / f)",
                Rule::OneOf({"paper", "focal_length"}))
           .Add("keypoint_subset", &O::keypoint_subset, "",
                "keypoints evaluated: hand (the paper's 21) or all",
                Rule::OneOf({"hand", "all"}))
           .Add("keypoint_names", &O::keypoint_names, "",
                "explicit keypoints (overrides keypoint_subset when non-empty)")
           .Add("camera_indices", &O::camera_indices, "", "cameras evaluated (empty: all)",
                Rule::NonNegative());
  return *f;
}

PixelMpjpeResult PixelDerivedMpjpe(const Rig& rig, const Observations2D& observations,
                                   const Reconstruction& reconstruction,
                                   const PixelMpjpeOptions& options) {
  options.Check();
  const Points3D& points = reconstruction.keypoints_in_world;
  const std::vector<PointStatus>& status = reconstruction.point_status;
  CheckShapes(rig, observations, points, status, "PixelDerivedMpjpe");
  const std::vector<int> keypoints = ResolveKeypoints(
      observations.keypoints(), options.keypoint_subset, options.keypoint_names);
  const std::vector<int> cameras = ResolveCameras(rig, options.camera_indices, "PixelDerivedMpjpe");
  const bool paper = options.angle_model == "paper";

  PixelMpjpeResult result;
  std::vector<double> camera_means_mm;
  for (int c : cameras) {
    const Camera& camera = rig[c];
    if (!camera.lens().HasCore())
      HB_THROW("PixelDerivedMpjpe: camera '", camera.name(), "' has lens model ",
               camera.lens().Name(),
               ", which has no focal length; the pixel-derived MPJPE needs a model with a "
               "core (fx, fy, cx, cy)");
    // Radians per pixel along x and y.
    const Eigen::Vector2d fov = camera.FieldOfView();
    const double rad_per_px_x = fov.x() / camera.width();
    const double rad_per_px_y = fov.y() / camera.height();
    const double fx = camera.intrinsics()[0];
    const double fy = camera.intrinsics()[1];
    const Eigen::Vector3d center = camera.CenterInWorld();

    CameraMpjpe cam;
    cam.camera = c;
    double sum_m = 0;
    for (int t = 0; t < observations.num_frames(); ++t) {
      for (int j : keypoints) {
        const Detection2D& det = observations.at(t, c, j);
        if (det.IsMissing()) {
          cam.counts.AddExcluded(PointReason::kMissingDetection);
          continue;
        }
        if (!PassesConfidence(det.confidence, options.confidence_threshold,
                              options.confidence_inclusive)) {
          cam.counts.AddExcluded(PointReason::kLowConfidence);
          continue;
        }
        if (!IsReconstructed(points, status, t, j)) {
          cam.counts.AddExcluded(PointReason::kMissingReconstruction);
          continue;
        }
        const Eigen::Vector3d p = points.at(t, j);
        if (!camera.InFront(p)) {
          cam.counts.AddExcluded(PointReason::kBehindCamera);
          continue;
        }
        const Eigen::Vector2d pixel = camera.Project(p);
        if (!pixel.allFinite()) {
          cam.counts.AddExcluded(PointReason::kProjectionFailed);
          continue;
        }
        const Eigen::Vector2d delta = pixel - Eigen::Vector2d(det.u, det.v);
        const double dtheta_x = paper ? delta.x() * rad_per_px_x : std::atan(delta.x() / fx);
        const double dtheta_y = paper ? delta.y() * rad_per_px_y : std::atan(delta.y() / fy);
        const double distance_m = (p - center).norm();
        sum_m += distance_m * std::hypot(std::tan(dtheta_x), std::tan(dtheta_y));
        cam.counts.AddUsed();
      }
    }
    cam.status = StatusOf(cam.counts);
    if (cam.counts.used > 0) {
      cam.mpjpe_mm = 1000 * sum_m / static_cast<double>(cam.counts.used);
      camera_means_mm.push_back(cam.mpjpe_mm);
    } else {
      cam.mpjpe_mm = kNaN;
    }
    result.counts.Merge(cam.counts);
    result.per_camera.push_back(cam);
  }
  result.cameras_used = static_cast<int>(camera_means_mm.size());
  result.status = StatusOf(result.counts);
  if (camera_means_mm.empty()) {
    result.median_mm = result.mean_mm = kNaN;
  } else {
    result.median_mm = Median(camera_means_mm);
    result.mean_mm = Mean(camera_means_mm);
  }
  return result;
}

// ---------------------------------------------------------------------------
// Ground-truth position errors
// ---------------------------------------------------------------------------

namespace {

// Fills the summary fields of a position-error record from per-point errors.
void SummarisePositionErrors(const std::vector<double>& errors_m,
                             const std::vector<std::vector<double>>& per_keypoint_m,
                             PositionErrorResult* result) {
  result->status = StatusOf(result->counts);
  for (const std::vector<double>& e : per_keypoint_m)
    result->per_keypoint_mm.push_back(e.empty() ? kNaN : 1000 * Mean(e));
  if (errors_m.empty()) {
    result->mean_mm = result->median_mm = result->rmse_mm = kNaN;
    return;
  }
  result->mean_mm = 1000 * Mean(errors_m);
  result->median_mm = 1000 * Median(errors_m);
  double sq = 0;
  for (double e : errors_m) sq += e * e;
  result->rmse_mm = 1000 * std::sqrt(sq / static_cast<double>(errors_m.size()));
}

}  // namespace

PositionErrorResult Mpjpe(const KeypointSet& keypoints, const Reconstruction& reconstruction,
                          const Points3D& ground_truth, const std::string& subset,
                          const std::vector<std::string>& names) {
  const Points3D& est = reconstruction.keypoints_in_world;
  CheckGroundTruthShape(est, ground_truth, keypoints, "Mpjpe");
  CheckStatusSize(est, reconstruction.point_status, "Mpjpe");
  PositionErrorResult result;
  result.keypoint_indices = ResolveKeypoints(keypoints, subset, names);
  std::vector<double> errors_m;
  std::vector<std::vector<double>> per_keypoint_m(result.keypoint_indices.size());
  for (int t = 0; t < est.num_frames(); ++t) {
    for (size_t k = 0; k < result.keypoint_indices.size(); ++k) {
      const int j = result.keypoint_indices[k];
      if (!ground_truth.at(t, j).allFinite()) {
        result.counts.AddExcluded(PointReason::kNoGroundTruth);
        continue;
      }
      if (!IsReconstructed(est, reconstruction.point_status, t, j)) {
        result.counts.AddExcluded(PointReason::kMissingReconstruction);
        continue;
      }
      const double e = (est.at(t, j) - ground_truth.at(t, j)).norm();
      errors_m.push_back(e);
      per_keypoint_m[k].push_back(e);
      result.counts.AddUsed();
    }
  }
  SummarisePositionErrors(errors_m, per_keypoint_m, &result);
  return result;
}

PositionErrorResult ProcrustesMpjpe(const KeypointSet& keypoints,
                                    const Reconstruction& reconstruction,
                                    const Points3D& ground_truth, const std::string& subset,
                                    const std::vector<std::string>& names) {
  const Points3D& est = reconstruction.keypoints_in_world;
  CheckGroundTruthShape(est, ground_truth, keypoints, "ProcrustesMpjpe");
  CheckStatusSize(est, reconstruction.point_status, "ProcrustesMpjpe");
  PositionErrorResult result;
  result.keypoint_indices = ResolveKeypoints(keypoints, subset, names);
  std::vector<double> errors_m;
  std::vector<std::vector<double>> per_keypoint_m(result.keypoint_indices.size());
  double scale_sum = 0;
  for (int t = 0; t < est.num_frames(); ++t) {
    // The frame's usable points (both estimate and ground truth present).
    std::vector<size_t> usable;
    for (size_t k = 0; k < result.keypoint_indices.size(); ++k) {
      const int j = result.keypoint_indices[k];
      if (!ground_truth.at(t, j).allFinite()) {
        result.counts.AddExcluded(PointReason::kNoGroundTruth);
      } else if (!IsReconstructed(est, reconstruction.point_status, t, j)) {
        result.counts.AddExcluded(PointReason::kMissingReconstruction);
      } else {
        usable.push_back(k);
      }
    }
    const int n = static_cast<int>(usable.size());
    Eigen::Matrix3Xd src(3, n), dst(3, n);
    for (int i = 0; i < n; ++i) {
      const int j = result.keypoint_indices[usable[i]];
      src.col(i) = est.at(t, j);
      dst.col(i) = ground_truth.at(t, j);
    }
    // A similarity needs 3 non-collinear points on both sides.
    auto spread = [](const Eigen::Matrix3Xd& m) {
      const Eigen::Matrix3Xd centred = m.colwise() - m.rowwise().mean();
      const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues();
      return sv(0) > 0 && sv(1) > 1e-9 * sv(0);
    };
    if (n < 3 || !spread(src) || !spread(dst)) {
      for (int i = 0; i < n; ++i) result.counts.AddExcluded(PointReason::kDegenerate);
      continue;
    }
    const Eigen::Matrix4d dst_from_src = Eigen::umeyama(src, dst, /*with_scaling=*/true);
    const Eigen::Matrix3d sR = dst_from_src.topLeftCorner<3, 3>();
    const Eigen::Vector3d translation = dst_from_src.topRightCorner<3, 1>();
    scale_sum += std::cbrt(sR.determinant());
    ++result.frames_aligned;
    for (int i = 0; i < n; ++i) {
      const double e = (sR * src.col(i) + translation - dst.col(i)).norm();
      errors_m.push_back(e);
      per_keypoint_m[usable[i]].push_back(e);
      result.counts.AddUsed();
    }
  }
  SummarisePositionErrors(errors_m, per_keypoint_m, &result);
  result.mean_alignment_scale =
      result.frames_aligned > 0 ? scale_sum / result.frames_aligned : kNaN;
  return result;
}

// ---------------------------------------------------------------------------
// Joint angles and scales
// ---------------------------------------------------------------------------

namespace {

// Frame count of a [T][Q] row-major array; throws when it does not divide.
int FramesOf(const std::vector<double>& values, size_t num_names, const char* what) {
  if (num_names == 0) {
    if (!values.empty())
      HB_THROW("JointAngleRmse: ", what, " has ", values.size(),
               " joint angles but no joint names");
    return 0;
  }
  if (values.size() % num_names != 0)
    HB_THROW("JointAngleRmse: ", what, " has ", values.size(), " joint angles for ", num_names,
             " joint names; expected frames x ", num_names);
  return static_cast<int>(values.size() / num_names);
}

std::string PrefixGroup(const std::string& joint) { return joint.substr(0, joint.find('_')); }

// Throws unless `kinds` is empty (unknown) or has one kind per name.
void CheckKinds(const std::vector<CoordinateKind>& kinds, size_t num_names, const char* what) {
  if (!kinds.empty() && kinds.size() != num_names)
    HB_THROW("JointAngleRmse: ", what, " has ", kinds.size(), " joint kinds for ", num_names,
             " joint names; expected one per name, or none when unknown");
}

// The fallback for data without kinds: free and ball joint coordinates are
// named <joint>_tx _ty _tz _rx _ry _rz (core/kinematics.h).
bool HasPoseSuffix(const std::string& name) {
  static const char* kSuffixes[] = {"_tx", "_ty", "_tz", "_rx", "_ry", "_rz"};
  for (const char* suffix : kSuffixes)
    if (name.size() > 3 && name.compare(name.size() - 3, 3, suffix) == 0) return true;
  return false;
}

// Which ground-truth coordinates are joint angles, and the note saying why.
struct CoordinateSelection {
  std::vector<size_t> selected;       // ground-truth indices, in order
  std::vector<std::string> excluded;  // ground-truth names, in order
  std::string note;
};

CoordinateSelection SelectJointAngles(const Reconstruction& reconstruction,
                                      const GroundTruth& ground_truth) {
  const std::vector<std::string>& gt_names = ground_truth.joint_names;
  std::map<std::string, CoordinateKind> est_kind;
  for (size_t q = 0; q < reconstruction.joint_kinds.size(); ++q)
    est_kind[reconstruction.joint_names[q]] = reconstruction.joint_kinds[q];
  // Coordinates the method marks unobserved (held at neutral, not a result).
  std::set<std::string> unobserved;
  if (reconstruction.joint_determinacy.size() == reconstruction.joint_names.size())
    for (size_t q = 0; q < reconstruction.joint_names.size(); ++q)
      if (reconstruction.joint_determinacy[q] == Determinacy::kUnobserved)
        unobserved.insert(reconstruction.joint_names[q]);
  std::vector<std::string> excluded_unobserved;

  CoordinateSelection out;
  int from_truth = 0, from_estimate = 0, by_suffix = 0;
  std::map<CoordinateKind, int> excluded_by_kind;
  std::vector<std::string> excluded_by_suffix;
  for (size_t q = 0; q < gt_names.size(); ++q) {
    const auto est = est_kind.find(gt_names[q]);
    bool joint_angle;
    if (!ground_truth.joint_kinds.empty()) {
      const CoordinateKind kind = ground_truth.joint_kinds[q];
      if (est != est_kind.end() && est->second != kind)
        HB_THROW("JointAngleRmse: coordinate '", gt_names[q], "' is ", CoordinateKindName(kind),
                 " in the ground truth but ", CoordinateKindName(est->second),
                 " in the reconstruction");
      ++from_truth;
      joint_angle = kind == CoordinateKind::kHinge;
      if (!joint_angle) ++excluded_by_kind[kind];
    } else if (est != est_kind.end()) {
      ++from_estimate;
      joint_angle = est->second == CoordinateKind::kHinge;
      if (!joint_angle) ++excluded_by_kind[est->second];
    } else {
      ++by_suffix;
      joint_angle = !HasPoseSuffix(gt_names[q]);
      if (!joint_angle) excluded_by_suffix.push_back(gt_names[q]);
    }
    if (joint_angle && unobserved.count(gt_names[q])) {
      joint_angle = false;
      excluded_unobserved.push_back(gt_names[q]);
    }
    if (joint_angle) {
      out.selected.push_back(q);
    } else {
      out.excluded.push_back(gt_names[q]);
    }
  }

  // "joint angles: 28 of 34 coordinates, hinge by kind (from the ground
  // truth); excluded 6: free_position 3, free_rotation 3".
  std::vector<std::string> sources;
  const bool mixed = (from_truth > 0) + (from_estimate > 0) + (by_suffix > 0) > 1;
  auto source = [&](int n, const std::string& what) {
    if (n > 0) sources.push_back(mixed ? StrCat(what, " for ", n) : what);
  };
  source(from_truth, "hinge by kind (from the ground truth)");
  source(from_estimate, "hinge by kind (from the reconstruction)");
  source(by_suffix, "kinds unknown: by name suffix");
  std::vector<std::string> reasons;
  for (const auto& [kind, n] : excluded_by_kind)
    reasons.push_back(StrCat(CoordinateKindName(kind), " ", n));
  if (!excluded_by_suffix.empty())
    reasons.push_back(StrCat("named *_tx/_ty/_tz/_rx/_ry/_rz (free or ball joint pose) ",
                             excluded_by_suffix.size(), " (", Join(excluded_by_suffix, ", "), ")"));
  if (!excluded_unobserved.empty())
    reasons.push_back(StrCat("unobserved by the method's keypoints ", excluded_unobserved.size(),
                             " (", Join(excluded_unobserved, ", "), ")"));
  out.note =
      StrCat("joint angles: ", out.selected.size(), " of ", gt_names.size(), " coordinates, ",
             sources.empty() ? std::string("none") : Join(sources, ", "), "; excluded ",
             out.excluded.size(), reasons.empty() ? std::string() : ": " + Join(reasons, ", "));
  return out;
}

bool InGroup(const JointGroup& group, const std::string& joint) {
  for (const std::string& j : group.joints)
    if (j == joint) return true;
  for (const std::string& p : group.prefixes)
    if (joint.compare(0, p.size(), p) == 0) return true;
  return false;
}

}  // namespace

JointAngleResult JointAngleRmse(const Reconstruction& reconstruction,
                                const GroundTruth& ground_truth,
                                const std::vector<JointGroup>& groups) {
  const std::vector<std::string>& gt_names = ground_truth.joint_names;
  const std::vector<std::string>& est_names = reconstruction.joint_names;
  const int num_frames = FramesOf(ground_truth.joint_angles, gt_names.size(), "ground truth");
  const int est_frames =
      FramesOf(reconstruction.joint_angles, est_names.size(), "the reconstruction");
  if (!est_names.empty() && est_frames != num_frames)
    HB_THROW("JointAngleRmse: the reconstruction has ", est_frames,
             " frames of joint angles but the ground truth has ", num_frames);
  CheckKinds(ground_truth.joint_kinds, gt_names.size(), "the ground truth");
  CheckKinds(reconstruction.joint_kinds, est_names.size(), "the reconstruction");

  std::map<std::string, int> est_index;
  for (size_t q = 0; q < est_names.size(); ++q) est_index[est_names[q]] = static_cast<int>(q);

  JointAngleResult result;
  // Only joint angles are candidates (see the header).
  const CoordinateSelection selection = SelectJointAngles(reconstruction, ground_truth);
  std::vector<std::string> selected_names;
  for (size_t q : selection.selected) selected_names.push_back(gt_names[q]);
  result.excluded_coordinates = selection.excluded;
  result.selection = selection.note;
  for (size_t q = 0; q < est_names.size(); ++q) {
    const bool joint_angle = reconstruction.joint_kinds.empty()
                                 ? !HasPoseSuffix(est_names[q])
                                 : reconstruction.joint_kinds[q] == CoordinateKind::kHinge;
    if (joint_angle && std::find(gt_names.begin(), gt_names.end(), est_names[q]) == gt_names.end())
      result.unmatched_joints.push_back(est_names[q]);
  }

  // Groups: explicit, or one per name prefix in ground-truth order.
  std::vector<JointGroup> effective = groups;
  if (effective.empty()) {
    for (const std::string& name : selected_names) {
      const std::string prefix = PrefixGroup(name);
      auto it = std::find_if(effective.begin(), effective.end(),
                             [&](const JointGroup& g) { return g.name == prefix; });
      if (it == effective.end()) effective.push_back({prefix, {prefix + "_"}, {name}});
      else it->joints.push_back(name);
    }
  }
  std::vector<double> group_sq(effective.size(), 0.0);
  for (const JointGroup& g : effective) {
    JointGroupError ge;
    ge.name = g.name;
    for (const std::string& name : selected_names)
      if (InGroup(g, name)) ge.joints.push_back(name);
    result.groups.push_back(std::move(ge));
  }

  double total_sq = 0;
  for (size_t q : selection.selected) {
    const auto found = est_index.find(gt_names[q]);
    std::vector<size_t> member_of;
    for (size_t g = 0; g < effective.size(); ++g)
      if (InGroup(effective[g], gt_names[q])) member_of.push_back(g);
    for (int t = 0; t < num_frames; ++t) {
      const double truth = ground_truth.JointAngle(t, static_cast<int>(q));
      const double estimate =
          found == est_index.end()
              ? kNaN
              : reconstruction.joint_angles[static_cast<size_t>(t) * est_names.size() +
                                            found->second];
      PointReason reason = PointReason::kMissingDetection;  // placeholder until set below
      bool usable = true;
      if (!std::isfinite(truth)) {
        usable = false;
        reason = PointReason::kNoGroundTruth;
      } else if (!std::isfinite(estimate)) {
        usable = false;
        reason = PointReason::kMissingReconstruction;
      }
      // Wrapped to [-pi, pi] so that 359 deg vs 1 deg is a 2 deg error.
      const double diff = usable ? std::remainder(estimate - truth, 2 * kPi) : 0;
      if (usable) {
        result.counts.AddUsed();
        total_sq += diff * diff;
      } else {
        result.counts.AddExcluded(reason);
      }
      for (size_t g : member_of) {
        if (usable) {
          result.groups[g].counts.AddUsed();
          group_sq[g] += diff * diff;
        } else {
          result.groups[g].counts.AddExcluded(reason);
        }
      }
    }
  }
  auto rmse_deg = [&](double sq, const PointCounts& c) {
    return c.used > 0 ? RadToDeg(std::sqrt(sq / static_cast<double>(c.used))) : kNaN;
  };
  result.status = StatusOf(result.counts);
  result.rmse_deg = rmse_deg(total_sq, result.counts);
  for (size_t g = 0; g < result.groups.size(); ++g) {
    result.groups[g].status = StatusOf(result.groups[g].counts);
    result.groups[g].rmse_deg = rmse_deg(group_sq[g], result.groups[g].counts);
  }
  return result;
}

ScaleErrorResult ScaleError(const Reconstruction& reconstruction,
                            const GroundTruth& ground_truth) {
  if (ground_truth.scale_group_names.size() != ground_truth.scales.size())
    HB_THROW("ScaleError: the ground truth has ", ground_truth.scale_group_names.size(),
             " scale group names but ", ground_truth.scales.size(), " scales");
  if (reconstruction.scale_group_names.size() != reconstruction.scales.size())
    HB_THROW("ScaleError: the reconstruction has ", reconstruction.scale_group_names.size(),
             " scale group names but ", reconstruction.scales.size(), " scales");
  ScaleErrorResult result;
  result.names = ground_truth.scale_group_names;
  double abs_sum = 0;
  for (size_t i = 0; i < result.names.size(); ++i) {
    const double truth = ground_truth.scales[i];
    const auto& est_names = reconstruction.scale_group_names;
    const auto it = std::find(est_names.begin(), est_names.end(), result.names[i]);
    const double estimate =
        it == est_names.end() ? kNaN : reconstruction.scales[it - est_names.begin()];
    const bool unobserved =
        it != est_names.end() && reconstruction.scale_determinacy.size() == est_names.size() &&
        reconstruction.scale_determinacy[it - est_names.begin()] == Determinacy::kUnobserved;
    if (!(std::isfinite(truth) && truth > 0)) {
      result.counts.AddExcluded(PointReason::kNoGroundTruth);
      result.error_percent.push_back(kNaN);
    } else if (unobserved) {
      result.counts.AddExcluded(PointReason::kUnobserved);
      result.error_percent.push_back(kNaN);
    } else if (!std::isfinite(estimate)) {
      result.counts.AddExcluded(PointReason::kMissingReconstruction);
      result.error_percent.push_back(kNaN);
    } else {
      const double e = 100 * (estimate / truth - 1);
      result.counts.AddUsed();
      result.error_percent.push_back(e);
      abs_sum += std::abs(e);
    }
  }
  result.status = StatusOf(result.counts);
  result.mean_abs_error_percent =
      result.counts.used > 0 ? abs_sum / static_cast<double>(result.counts.used) : kNaN;
  return result;
}

// ---------------------------------------------------------------------------
// Temporal jitter
// ---------------------------------------------------------------------------

JitterResult TemporalJitter(const KeypointSet& keypoints, const Points3D& points_in_world,
                            const std::vector<double>& timestamps_s, const std::string& subset,
                            const std::vector<std::string>& names) {
  const int num_frames = points_in_world.num_frames();
  if (static_cast<int>(timestamps_s.size()) != num_frames)
    HB_THROW("TemporalJitter: ", timestamps_s.size(), " timestamps for ", num_frames,
             " frames");
  if (points_in_world.num_points() != keypoints.size())
    HB_THROW("TemporalJitter: the points have ", points_in_world.num_points(),
             " keypoints but keypoint set '", keypoints.name(), "' has ", keypoints.size());
  for (int t = 1; t < num_frames; ++t)
    if (!(timestamps_s[t] > timestamps_s[t - 1]))
      HB_THROW("TemporalJitter: timestamps must increase; frame ", t, " has ",
               timestamps_s[t], " s after ", timestamps_s[t - 1], " s");
  const std::vector<int> selected = ResolveKeypoints(keypoints, subset, names);
  JitterResult result;
  double sum = 0;
  for (int t = 1; t + 1 < num_frames; ++t) {
    const double t0 = timestamps_s[t - 1], t1 = timestamps_s[t], t2 = timestamps_s[t + 1];
    for (int j : selected) {
      const Eigen::Vector3d p0 = points_in_world.at(t - 1, j);
      const Eigen::Vector3d p1 = points_in_world.at(t, j);
      const Eigen::Vector3d p2 = points_in_world.at(t + 1, j);
      if (!(p0.allFinite() && p1.allFinite() && p2.allFinite())) {
        result.counts.AddExcluded(PointReason::kMissingReconstruction);
        continue;
      }
      // Second divided difference: twice the leading coefficient of the
      // parabola through the three samples.
      const Eigen::Vector3d a = 2 * ((p2 - p1) / (t2 - t1) - (p1 - p0) / (t1 - t0)) / (t2 - t0);
      sum += a.squaredNorm();
      result.counts.AddUsed();
    }
  }
  result.status = StatusOf(result.counts);
  if (result.counts.used > 0) {
    result.mean_squared_acceleration_m2_s4 = sum / static_cast<double>(result.counts.used);
    result.rms_acceleration_m_s2 = std::sqrt(result.mean_squared_acceleration_m2_s4);
  } else {
    result.mean_squared_acceleration_m2_s4 = result.rms_acceleration_m_s2 = kNaN;
  }
  return result;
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
           .Add("keypoint_subset", &O::keypoint_subset, "",
                "keypoints evaluated: hand (the paper's 21) or all", Rule::OneOf({"hand", "all"}))
           .Add("keypoint_names", &O::keypoint_names, "",
                "explicit keypoints (overrides keypoint_subset when non-empty)")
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
  o.keypoint_subset = keypoint_subset;
  o.keypoint_names = keypoint_names;
  return o;
}

PixelMpjpeOptions MetricsOptions::PixelMpjpe() const {
  PixelMpjpeOptions o;
  o.confidence_threshold = confidence_threshold;
  o.confidence_inclusive = gc_convention == "authors_code" ? true : confidence_inclusive;
  o.angle_model = mpjpe_angle_model;
  o.keypoint_subset = keypoint_subset;
  o.keypoint_names = keypoint_names;
  return o;
}

}  // namespace hb
