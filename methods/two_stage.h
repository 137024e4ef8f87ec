#pragma once

// The `two_stage` method (paper sections E.1 and E.2, docs/architecture.md s.6): the
// traditional biomechanics pipeline, in which the OpenSim scaling and IK tools
// of the paper are replaced by Ceres solves on the project's kinematic model
// (docs/methods/two_stage.md):
// 1. robust triangulation of every keypoint-frame (methods/triangulation.h,
//    RobustTriangulatePoint) with its 3D confidence;
// 2. a running median filter per keypoint coordinate over the valid points,
//    then linear interpolation over gaps (points below min_point_confidence or
//    not triangulated) of at most max_gap_frames frames
//    (methods/temporal_filter.h);
// 3. scaling: the frames with least marker motion are picked as "static"
//    frames; scales (one per scale group, bounded), marker offsets (in the
//    marker's body frame, with an L2 penalty) and one pose per static frame
//    are fitted together to the triangulated markers;
// 4. per-frame inverse kinematics (methods/inverse_kinematics.h): weighted
//    marker least squares (weight = 3D confidence), joint limits as parameter
//    bounds, warm start from the previous frame; the first fitted frame is
//    initialised by a rigid alignment of the thorax markers and a few
//    restarts.
// Only keypoints with a model marker of the same name take part; the others
// get status no_marker in the Reconstruction. Every solve is single-threaded
// (bit-identical results whatever runs beside it, docs/architecture.md s.11).

#include <memory>
#include <string>

#include "core/data.h"
#include "core/kinematics.h"
#include "core/options.h"
#include "core/plugins.h"
#include "methods/model_fit.h"
#include "methods/view_selection.h"

namespace hb {

struct TwoStageOptions {
  // --- stage 1: robust triangulation (as RobustTriangulationOptions) ---
  // Spread of the pairwise weights exp(-d^2 / sigma^2), metres.
  double sigma_m = 0.02;
  // Which 2D detections take part and when a point counts as seen (keys
  // min_confidence, min_cameras, min_ray_angle_deg); a point seen too
  // rarely is a gap.
  ViewSelectionOptions views;

  // --- stage 2: filtering and gaps ---
  // Running-median window over valid points, frames; odd; 1 = no filter (the
  // paper used 5).
  int median_window = 5;
  // Triangulated points with a 3D confidence below this are gaps (treated as
  // missing before filtering and interpolated over).
  double min_point_confidence = 0.2;
  // Gaps of at most this many frames between two valid points are filled by
  // linear interpolation; longer gaps (and gaps at the ends of the trial)
  // stay missing. 0 = no interpolation.
  int max_gap_frames = 10;

  // --- stage 3: scaling from static frames ---
  // How many frames to fit the scales and offsets on: those with least marker
  // motion (mean marker speed) among the frames where most markers are seen.
  int num_static_frames = 10;
  // Static frames are at least this many frames apart (so that a held pose
  // does not supply every one of them).
  int static_frame_spacing = 10;
  // The scaling cost is a MAP estimate:
  //   sum over static frames and markers of confidence |x - y|^2 / marker_sigma_m^2
  //   + sum over markers of |offset|^2 / offset_sigma_m^2.
  // Only the ratio of the two matters. marker_sigma_m: expected error of a
  // triangulated, filtered marker, metres.
  double marker_sigma_m = 0.005;
  // Prior standard deviation of each marker-offset component, metres (the L2
  // penalty that keeps offsets small, so the scales do the work).
  double offset_sigma_m = 0.01;
  // Scales are bounded to [min_scale, max_scale].
  double min_scale = 0.5;
  double max_scale = 2;
  // Levenberg-Marquardt iteration limit of the scaling solve.
  int scaling_max_iterations = 100;

  // --- stage 4: per-frame inverse kinematics ---
  // Frames with fewer valid markers than this are not fitted: their
  // coordinates are interpolated from the neighbouring fitted frames (status
  // interpolated), or the frame fails when there is no fitted frame on both
  // sides (status failed).
  int min_markers = 4;
  // Levenberg-Marquardt iteration limit per frame.
  int ik_max_iterations = 50;
  // Ceres function tolerance (relative cost decrease) of every solve (1e-10
  // before 2026-12-22: the same accuracy at ~1.5x the iterations,
  // docs/performance.md "Two-stage").
  double function_tolerance = 1e-6;
  // Ceres parameter tolerance (relative step) of every solve (1e-10 before
  // 2026-12-22).
  double parameter_tolerance = 1e-6;
  // Linear solver of each IK step: dense_normal_cholesky (Cholesky of the
  // normal equations, the faster) or dense_qr (QR of the Jacobian, the
  // default before 2026-12-22). The scaling solve uses DENSE_SCHUR either way.
  std::string ik_linear_solver = "dense_normal_cholesky";
  // Extra initial guesses for the first fitted frame (forearm rotation and
  // shoulder axial rotation flipped: the local minima of the arm's
  // rotations); the best final cost wins. 0 = the neutral pose only.
  int first_frame_restarts = 4;

  // Worker threads of the triangulation stage; results do not depend on it.
  // The solves are always single-threaded.
  int num_threads = 1;

  void Check() const { Fields().Check(*this); }
  static const OptionFields<TwoStageOptions>& Fields();
};

// Robust triangulation -> median filter -> gap interpolation -> scaling from
// static frames -> per-frame IK. Returns coordinates for every frame with a
// status (valid, interpolated, failed: failed rows are NaN), the fitted scales
// and offsets, and a summary (iterations summed over every solve, initial and
// final costs summed over the IK frames, wall seconds, converged = every solve
// converged, a message with the frame counts). Throws hb::Error for unusable
// input: fewer than two cameras, a camera count that differs between rig and
// observations, observations that fail Observations2D::Validate, no keypoint
// that matches a model marker, or no frame with enough markers to scale on.
// `progress` (nullable) is told the stages "two_stage: static frames" (IK
// solves on the static frames), "two_stage: scaling" (its LM iterations) and
// "two_stage: IK" (frames fitted of all, with the frame's final cost); it
// does not change the fit.
ModelFit FitTwoStage(const Observations2D& observations, const Rig& rig, const KinematicModel& model,
                     const TwoStageOptions& options, ProgressSink* progress = nullptr);

// FitTwoStage(*input.observations, *input.rig, *input.model, options,
// input.progress)
// through the input's intermediate cache (core/plugins.h), keyed by the
// effective options: the two_stage method and end_to_end's initialisation
// of one trial and detector share one fit when their options agree
// (bit-identical to a fit of its own). Needs observations, rig and model.
std::shared_ptr<const ModelFit> CachedTwoStageFit(const MethodInput& input,
                                                  const TwoStageOptions& options);
// The key CachedTwoStageFit files the fit of `options` under (within the
// cache's scope of one trial, detector and model): fits of equal keys are one
// computation. The runner's cost model groups tasks by it.
std::string TwoStageFitKey(const TwoStageOptions& options);

class TwoStageMethod : public Method {
 public:
  explicit TwoStageMethod(const TwoStageOptions& options);
  bool NeedsModel() const override { return true; }
  // ModelFitToReconstruction(FitTwoStage(...)) for the observations'
  // keypoint set (the fit through CachedTwoStageFit). Throws hb::Error without observations, rig or model, and
  // for the input FitTwoStage refuses.
  Reconstruction Reconstruct(const MethodInput& input) const override;
  const TwoStageOptions& options() const { return options_; }

 private:
  TwoStageOptions options_;
};

}  // namespace hb
