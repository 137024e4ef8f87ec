#include "results/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/median.h"
#include "results/metrics_internal.h"

namespace hb {

// The helpers the metric files share.
using namespace metrics_internal;  // NOLINT(build/namespaces)

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool PassesConfidence(double confidence, double threshold, bool inclusive) {
  return inclusive ? confidence >= threshold : confidence > threshold;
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

// One detection of one camera scored against the reconstruction: a
// confident detection (neither missing nor below the confidence threshold)
// whose reconstructed point projects into the camera is scored (its point
// and projection given); any other is not, and `reason` says why.
struct DetectionScore {
  int t = 0;
  int j = 0;
  const Detection2D* detection = nullptr;
  bool confident = false;  // false: excluded before the reconstruction is looked at
  bool scored = false;
  PointReason reason = PointReason::kMissingDetection;  // when !scored
  Eigen::Vector3d point_in_world;                       // when scored
  Eigen::Vector2d pixel;                                // when scored
};

// The one loop over the detections that the image-space metrics share:
// frames in order, then `keypoints` in order, for camera `c`; `visit` gets
// each DetectionScore.
template <typename Visit>
void ScoreDetections(const Rig& rig, int c, const Observations2D& observations,
                     const std::vector<int>& keypoints, const Points3D& points,
                     const std::vector<PointStatus>& status, double confidence_threshold,
                     bool confidence_inclusive, Visit&& visit) {
  const Camera& camera = rig[c];
  for (int t = 0; t < observations.num_frames(); ++t) {
    for (int j : keypoints) {
      DetectionScore s;
      s.t = t;
      s.j = j;
      s.detection = &observations.at(t, c, j);
      const Detection2D& det = *s.detection;
      if (det.IsMissing()) {
        s.reason = PointReason::kMissingDetection;
      } else if (!PassesConfidence(det.confidence, confidence_threshold, confidence_inclusive)) {
        s.reason = PointReason::kLowConfidence;
      } else {
        s.confident = true;
        if (!IsReconstructed(points, status, t, j)) {
          s.reason = PointReason::kMissingReconstruction;
        } else {
          s.point_in_world = points.at(t, j);
          if (!camera.InFront(s.point_in_world)) {
            s.reason = PointReason::kBehindCamera;
          } else {
            s.pixel = camera.Project(s.point_in_world);
            if (!s.pixel.allFinite()) {
              s.reason = PointReason::kProjectionFailed;
            } else {
              s.scored = true;
            }
          }
        }
      }
      visit(s);
    }
  }
}

}  // namespace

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
           .AddGroup("", &O::keypoints, MetricKeypointOptions::Fields())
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
      observations.keypoints(), options.keypoints.keypoint_subset,
      options.keypoints.keypoint_names);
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
    CameraConsistency cam;
    cam.camera = c;
    std::vector<double> errors;
    ScoreDetections(rig, c, observations, keypoints, points_in_world, point_status,
                    options.confidence_threshold, options.confidence_inclusive,
                    [&](const DetectionScore& s) {
                      if (!s.confident) {
                        cam.counts.AddExcluded(s.reason);
                      } else if (!s.scored) {
                        // A confident detection stays in the denominator: a point the
                        // method could not place (or placed behind the camera) is a
                        // failure, not a skip.
                        cam.counts.AddFailed(s.reason);
                        errors.push_back(kInf);
                      } else {
                        cam.counts.AddUsed();
                        errors.push_back(
                            (s.pixel - Eigen::Vector2d(s.detection->u, s.detection->v)).norm());
                      }
                    });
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
           .AddGroup("", &O::keypoints, MetricKeypointOptions::Fields())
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
      observations.keypoints(), options.keypoints.keypoint_subset,
      options.keypoints.keypoint_names);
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
    ScoreDetections(rig, c, observations, keypoints, points, status, options.confidence_threshold,
                    options.confidence_inclusive, [&](const DetectionScore& s) {
                      if (!s.scored) {
                        cam.counts.AddExcluded(s.reason);
                        return;
                      }
                      const Eigen::Vector2d delta =
                          s.pixel - Eigen::Vector2d(s.detection->u, s.detection->v);
                      const double dtheta_x =
                          paper ? delta.x() * rad_per_px_x : std::atan(delta.x() / fx);
                      const double dtheta_y =
                          paper ? delta.y() * rad_per_px_y : std::atan(delta.y() / fy);
                      const double distance_m = (s.point_in_world - center).norm();
                      sum_m += distance_m * std::hypot(std::tan(dtheta_x), std::tan(dtheta_y));
                      cam.counts.AddUsed();
                    });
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
}  // namespace hb
