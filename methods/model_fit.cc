#include "methods/model_fit.h"

#include <limits>

#include "core/error.h"

namespace hb {

std::vector<int> MarkerIndexForKeypoints(const KinematicModel& model, const KeypointSet& keypoints) {
  std::vector<int> index(keypoints.size(), -1);
  const std::vector<KinematicMarker>& markers = model.markers();
  for (int j = 0; j < keypoints.size(); ++j) {
    for (int m = 0; m < static_cast<int>(markers.size()); ++m) {
      if (markers[m].keypoint == keypoints.Name(j)) {
        index[j] = m;
        break;
      }
    }
  }
  return index;
}

Reconstruction ModelFitToReconstruction(const KinematicModel& model, const KeypointSet& keypoints,
                                        const ModelFit& fit) {
  const int T = static_cast<int>(fit.coordinates.rows());
  const int J = keypoints.size();
  const int M = model.num_markers();
  if (fit.coordinates.cols() != model.num_coordinates())
    HB_THROW("ModelFitToReconstruction: the fit has ", fit.coordinates.cols(),
             " coordinates per frame, model '", model.name(), "' has ", model.num_coordinates());
  if (fit.scales.size() != model.num_scales())
    HB_THROW("ModelFitToReconstruction: the fit has ", fit.scales.size(), " scales, model '",
             model.name(), "' has ", model.num_scales(), " scale groups");
  if (fit.offsets.rows() != M)
    HB_THROW("ModelFitToReconstruction: the fit has ", fit.offsets.rows(), " marker offsets, model '",
             model.name(), "' has ", M, " markers");
  if (static_cast<int>(fit.frame_status.size()) != T)
    HB_THROW("ModelFitToReconstruction: ", fit.frame_status.size(), " frame statuses for ", T,
             " frames");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<int> marker = MarkerIndexForKeypoints(model, keypoints);

  Reconstruction r;
  r.keypoints_in_world = Points3D(T, J);
  r.point_status.assign(static_cast<size_t>(T) * J, PointStatus::kFailed);
  KinematicsResult kin;
  for (int t = 0; t < T; ++t) {
    const PointStatus s = fit.frame_status[t];
    const bool usable = s != PointStatus::kFailed && fit.coordinates.row(t).allFinite();
    if (usable) {
      const Eigen::VectorXd q = fit.coordinates.row(t).transpose();
      model.Evaluate(q, fit.scales, fit.offsets, false, &kin);
    }
    for (int j = 0; j < J; ++j) {
      PointStatus& out = r.point_status[static_cast<size_t>(t) * J + j];
      if (marker[j] < 0) {
        out = PointStatus::kNoMarker;
      } else if (usable) {
        out = s;
        r.keypoints_in_world.at(t, j) = kin.markers.row(marker[j]).transpose();
      }
    }
  }
  r.joint_names = model.CoordinateNames();
  for (const Coordinate& c : model.coordinates()) r.joint_kinds.push_back(c.kind);
  r.joint_angles.resize(static_cast<size_t>(T) * model.num_coordinates());
  for (int t = 0; t < T; ++t)
    for (int q = 0; q < model.num_coordinates(); ++q)
      r.joint_angles[static_cast<size_t>(t) * model.num_coordinates() + q] =
          fit.frame_status[t] == PointStatus::kFailed ? nan : fit.coordinates(t, q);
  for (const ScaleGroup& g : model.scale_groups()) r.scale_group_names.push_back(g.name);
  r.scales.assign(fit.scales.data(), fit.scales.data() + fit.scales.size());
  r.marker_offsets_m.assign(static_cast<size_t>(J) * 3, nan);
  for (int j = 0; j < J; ++j)
    if (marker[j] >= 0)
      for (int k = 0; k < 3; ++k) r.marker_offsets_m[j * 3 + k] = fit.offsets(marker[j], k);
  r.summary = fit.summary;
  if (!fit.frame_converged.empty()) {
    if (static_cast<int>(fit.frame_converged.size()) != T)
      HB_THROW("ModelFitToReconstruction: ", fit.frame_converged.size(),
               " frame convergence flags for ", T, " frames");
    r.frame_converged = fit.frame_converged;
  }
  const Observability& o = fit.observability;
  if (!o.coordinates.empty()) {
    if (static_cast<int>(o.coordinates.size()) != model.num_coordinates() ||
        static_cast<int>(o.scales.size()) != model.num_scales())
      HB_THROW("ModelFitToReconstruction: the observability is for ", o.coordinates.size(),
               " coordinates and ", o.scales.size(), " scales");
    r.joint_determinacy = o.coordinates;
    r.joint_std = o.coordinate_std;
    r.scale_determinacy = o.scales;
    r.scale_std = o.scale_std;
  }
  return r;
}

}  // namespace hb
