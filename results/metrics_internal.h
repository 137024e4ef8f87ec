#pragma once

// The helpers that the metric files of results/metrics.h share and that are
// not its interface: results/metrics.cc (records, keypoint subsets,
// MetricsOptions), results/metrics_image.cc (geometric consistency, the
// pixel-derived MPJPE), results/metrics_3d.cc (position errors against ground
// truth, temporal jitter) and results/metrics_model.cc (joint angles, scales).

#include <limits>
#include <vector>

#include "core/data.h"
#include "results/metrics.h"

namespace hb::metrics_internal {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Mean of a non-empty vector (HB_CHECK).
double Mean(const std::vector<double>& v);

// Whether point (t, j) is a reconstruction the metric can evaluate: finite,
// and (when a status array is given) valid or interpolated.
bool IsReconstructed(const Points3D& points, const std::vector<PointStatus>& status, int t, int j);

// Throws hb::Error naming `what` unless `status` is empty or has one entry
// per (frame, point).
void CheckStatusSize(const Points3D& points, const std::vector<PointStatus>& status,
                     const char* what);

// kOk when any point was used, else kNoUsablePoints.
MetricStatus StatusOf(const PointCounts& counts);

}  // namespace hb::metrics_internal
