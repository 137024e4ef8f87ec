#include "results/metrics.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>

#include "core/error.h"
#include "core/median.h"
#include "results/metrics_internal.h"

namespace hb {

// The helpers the metric files share.
using namespace metrics_internal;  // NOLINT(build/namespaces)

namespace {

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

// ---------------------------------------------------------------------------
// Ground-truth position errors
// ---------------------------------------------------------------------------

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

}  // namespace hb
