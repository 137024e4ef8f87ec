#include "methods/reprojection_objective.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/median.h"

namespace hb {

void ReprojectionObjectiveOptions::Check() const {
  if (!(huber_px > 0))
    HB_THROW("ReprojectionObjectiveOptions::huber_px = ", huber_px,
             ". Violated constraint: huber_px > 0");
  if (!(offset_weight >= 0))
    HB_THROW("ReprojectionObjectiveOptions::offset_weight = ", offset_weight,
             ". Violated constraint: offset_weight >= 0");
  if (!(min_confidence >= 0 && min_confidence <= 1))
    HB_THROW("ReprojectionObjectiveOptions::min_confidence = ", min_confidence,
             ". Violated constraint: 0 <= min_confidence <= 1");
}

namespace {

// Checks the fit against the observations, rig and model (the messages of
// EvaluateReprojectionObjective), then calls visit(detection, error_px) for
// every detection that takes part in the objective and whose marker projects
// (in front of the camera, finite pixel), and counts every one that takes part.
// Returns J, the number of keypoints with a model marker.
template <typename Visit>
int ForEachReprojection(const Observations2D& observations, const Rig& rig,
                        const KinematicModel& model, const ModelFit& fit,
                        const ReprojectionObjectiveOptions& options, int64_t* num_detections,
                        Visit&& visit) {
  const int T = observations.num_frames();
  const int C = observations.num_cameras();
  const int M = model.num_markers();
  options.Check();
  if (static_cast<int>(rig.size()) != C)
    HB_THROW("EvaluateReprojectionObjective: the observations have ", C, " cameras, the rig has ",
             rig.size());
  if (fit.coordinates.rows() != T || fit.coordinates.cols() != model.num_coordinates())
    HB_THROW("EvaluateReprojectionObjective: the fit's coordinates are ", fit.coordinates.rows(),
             " x ", fit.coordinates.cols(), ", expected ", T, " frames x ", model.num_coordinates(),
             " coordinates of model '", model.name(), "'");
  if (static_cast<int>(fit.frame_status.size()) != T)
    HB_THROW("EvaluateReprojectionObjective: ", fit.frame_status.size(), " frame statuses for ", T,
             " frames");
  if (fit.scales.size() != model.num_scales() || fit.offsets.rows() != M)
    HB_THROW("EvaluateReprojectionObjective: the fit has ", fit.scales.size(), " scales and ",
             fit.offsets.rows(), " offsets, model '", model.name(), "' has ", model.num_scales(),
             " scale groups and ", M, " markers");
  if (!fit.scales.allFinite() || !fit.offsets.allFinite())
    HB_THROW("EvaluateReprojectionObjective: the fit's scales or offsets are not finite");

  const std::vector<int> marker = MarkerIndexForKeypoints(model, observations.keypoints());
  int J = 0;
  for (int m : marker) J += m >= 0;
  KinematicsResult kin;
  for (int t = 0; t < T; ++t) {
    if (fit.frame_status[t] == PointStatus::kFailed) continue;
    const Eigen::VectorXd q = fit.coordinates.row(t).transpose();
    // Evaluate checks the row (finite values) and names it on failure.
    model.Evaluate(q, fit.scales, fit.offsets, false, &kin);
    for (int c = 0; c < C; ++c) {
      const Camera& camera = rig[c];
      for (int j = 0; j < observations.num_keypoints(); ++j) {
        if (marker[j] < 0) continue;
        const Detection2D& d = observations.at(t, c, j);
        if (!UsesDetection(d, options)) continue;
        ++*num_detections;
        const Eigen::Vector3d x = kin.markers.row(marker[j]).transpose();
        const Eigen::Vector3d x_in_cam = camera.cam_from_world() * x;
        if (!(x_in_cam.z() > 0)) continue;
        const Eigen::Vector2d pixel = camera.ProjectFromCamera(x_in_cam);
        if (!pixel.allFinite()) continue;
        visit(t, c, j, d, std::hypot(pixel.x() - d.u, pixel.y() - d.v));
      }
    }
  }
  return J;
}

}  // namespace

ReprojectionObjectiveValue EvaluateReprojectionObjective(
    const Observations2D& observations, const Rig& rig, const KinematicModel& model,
    const ModelFit& fit, const ReprojectionObjectiveOptions& options) {
  ReprojectionObjectiveValue value;
  double sum = 0;
  const int J = ForEachReprojection(observations, rig, model, fit, options, &value.num_detections,
                                    [&](int, int, int, const Detection2D& d, double e) {
                                      sum += d.confidence * HuberPx(e, options.huber_px);
                                    });
  const int M = model.num_markers();
  const double denominator =
      static_cast<double>(observations.num_frames()) * J * observations.num_cameras();
  value.reprojection = denominator > 0 ? sum / denominator : 0;
  value.offsets = M > 0 ? fit.offsets.squaredNorm() / (3.0 * M) : 0;
  value.total = value.reprojection + options.offset_weight * value.offsets;
  return value;
}

std::vector<double> ReprojectionErrorsPx(const Observations2D& observations, const Rig& rig,
                                         const KinematicModel& model, const ModelFit& fit,
                                         const ReprojectionObjectiveOptions& options) {
  std::vector<double> errors;
  int64_t count = 0;
  ForEachReprojection(observations, rig, model, fit, options, &count,
                      [&](int, int, int, const Detection2D&, double e) { errors.push_back(e); });
  return errors;
}

Observations2D GateDetectionsByReprojection(const Observations2D& observations, const Rig& rig,
                                            const KinematicModel& model, const ModelFit& fit,
                                            const ReprojectionObjectiveOptions& options,
                                            double gate_px, int64_t* num_used,
                                            int64_t* num_dropped) {
  if (!(gate_px > 0))
    HB_THROW("GateDetectionsByReprojection: gate_px = ", gate_px, "; must be > 0");
  Observations2D gated = observations;
  int64_t used = 0, dropped = 0;
  ForEachReprojection(observations, rig, model, fit, options, &used,
                      [&](int t, int c, int j, const Detection2D&, double e) {
                        if (e > gate_px) {
                          gated.at(t, c, j).confidence = 0;
                          ++dropped;
                        }
                      });
  if (num_used != nullptr) *num_used = used;
  if (num_dropped != nullptr) *num_dropped = dropped;
  return gated;
}

double AdaptiveHuberPx(std::vector<double> errors_px, double median_factor, double floor_px) {
  if (!(median_factor > 0) || !(floor_px > 0))
    HB_THROW("AdaptiveHuberPx: median_factor = ", median_factor, ", floor_px = ", floor_px,
             "; both must be > 0");
  if (errors_px.empty()) return floor_px;
  const double median = MedianInPlace(&errors_px);
  return std::max(floor_px, median_factor * median);
}

}  // namespace hb
