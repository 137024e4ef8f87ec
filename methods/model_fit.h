#pragma once

// What the model-based methods (`two_stage`, `end_to_end`) estimate and hand to
// each other: a joint-coordinate trajectory, the subject's scales and marker
// offsets, a status per frame, and the conversion of such a fit into a
// Reconstruction (marker positions by forward kinematics).
//
// Keypoints and markers are matched by name: keypoint j of the observations is
// marker MarkerIndexForKeypoints(...)[j] of the model, or -1 when the model has
// no marker of that name (its points get status no_marker).

#include <Eigen/Core>
#include <vector>

#include "core/data.h"
#include "core/keypoint_set.h"
#include "core/kinematics.h"
#include "methods/observability.h"

namespace hb {

// [T x Q] coordinates, one row per frame (KinematicModel coordinate order).
using CoordinateTrajectory = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct ModelFit {
  CoordinateTrajectory coordinates;  // [T x Q] SI (rad, m)
  Eigen::VectorXd scales;            // [G] per scale group, dimensionless
  MarkerPoints offsets;              // [M x 3] per model marker, m, in the marker's body frame
  // [T] kValid: fitted on this frame's data; kInterpolated: the frame had too
  // little data and its coordinates were filled from neighbouring frames;
  // kFailed: no usable value (its row is NaN).
  std::vector<PointStatus> frame_status;
  // [T] 1 = the solve that produced the frame met its convergence test (0
  // for frames that were not fitted); empty = not recorded.
  std::vector<uint8_t> frame_converged;
  // Which coordinates and scale groups the data determine
  // (methods/observability.h); empty vectors = not analysed.
  Observability observability;
  SolverSummary summary;
};

// For every keypoint of `keypoints`, the index of the model marker of the same
// name, or -1.
std::vector<int> MarkerIndexForKeypoints(const KinematicModel& model, const KeypointSet& keypoints);

// keypoints_in_world from forward kinematics of every frame whose status is not
// kFailed; point_status = the frame's status for keypoints with a marker, and
// kNoMarker (NaN point) for keypoints without one; joint angles (with the
// model's coordinate names and kinds), scales, offsets (per keypoint: the
// marker's offset, NaN for no_marker keypoints), the summary, the frames'
// convergence flags and the observability copied.
// Throws hb::Error when the fit's sizes do not match the model.
Reconstruction ModelFitToReconstruction(const KinematicModel& model, const KeypointSet& keypoints,
                                        const ModelFit& fit);

}  // namespace hb
