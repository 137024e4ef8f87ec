#pragma once

// The B-spline trajectory of the `end_to_end` method (`trajectory: bspline`,
// docs/methods/end_to_end.md): one uniform cubic B-spline per coordinate
// (methods/bspline.h), fitted jointly with the subject's scales and marker
// offsets to the 2D keypoints of every camera through the reprojection
// objective of methods/reprojection_objective.h (paper F.4), by Ceres
// Levenberg-Marquardt with SPARSE_NORMAL_CHOLESKY (Eigen's sparse Cholesky or
// SuiteSparse) on the banded normal equations, joint limits as bounds on the
// control points (the convex-hull property keeps the curve inside them). The
// twin of methods/mlp_trajectory.h (`trajectory: mlp`); methods/end_to_end.h
// is the plugin that chooses between them.
//
// Problem structure:
// - coordinates are grouped along the unbranched chains of the body tree
//   (root + arm, then one group per digit); a parameter block = one control
//   point of one group;
// - one residual block per (frame, keypoint) over the cameras that saw it,
//   whose parameter blocks are the 4 active control points of only the groups
//   that move the keypoint's marker, the scales block and that marker's offset
//   block; one residual block per marker for the offset L2 term;
// - the forward kinematics and its analytic Jacobian are computed once per
//   frame per evaluation (a ceres::EvaluationCallback) and shared across the
//   frame's keypoints and cameras; projections and their gradients come from
//   Camera::Project (mrcal); no numeric differentiation;
// - the per-camera Huber loss is inside the residual (|r_c|^2 / 2 equals the
//   camera's term of L_Pi), and a block's 2C rows are compressed to 4 rows by
//   a QR of its d residual / d marker (3 columns), which keeps the cost, the
//   gradient J^T r and the Gauss-Newton matrix J^T J exactly as they are (see
//   the doc), so Ceres's final cost equals EvaluateReprojectionObjective.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/data.h"
#include "core/kinematics.h"
#include "core/options.h"
#include "core/plugins.h"
#include "methods/bspline.h"
#include "methods/model_fit.h"
#include "methods/reprojection_objective.h"

namespace hb {

// Options of the B-spline Levenberg-Marquardt fit.
struct BSplineTrajectoryOptions {
  // Knot spacing in frames (of the trial's mean frame interval): h = this x
  // (t_{T-1} - t_0) / (T - 1) seconds. The spline is the fit's only temporal
  // smoothing: 5 frames (167 ms at 30 fps) keeps voluntary movement up to
  // ~3 Hz and averages the detector noise over more frames than 3 did (true
  // hand MPJPE 1.09 vs 1.18 mm on rtm_hand5; 8 frames gave 1.02 mm on the
  // slow letter A but flattens faster motion). Sweep: docs/methods/end_to_end.md.
  double knot_spacing_frames = 5;
  // Levenberg-Marquardt iteration limit, over all the solves of the active
  // set (max_bound_solves). On the 30 s benchmark trial the default fit
  // converges in 10 iterations (docs/methods/end_to_end.md "Convergence").
  int max_iterations = 20;
  // The joint limits on control points and the scale bounds are handled by
  // an active set: every bounded entry on its bound is held there (its
  // Jacobian column masked), and at a converged solve the held entries whose
  // gradient points into the box are released for a new solve from there.
  // The fit has converged when a solve converges and releases none, or when
  // a solve after the first changes the cost by less than
  // function_tolerance. Ceres alone clips each step to the box, which its
  // Levenberg-Marquardt model does not know: with entries pressed on their
  // limits it took short steps (gain ratios ~0.15) and stopped at its
  // iteration cap. At most this many solves; 0 = one Ceres solve with
  // clipped steps (the behaviour before 2026-12-22).
  int max_bound_solves = 8;
  // Ceres convergence tests: relative cost decrease, relative step size,
  // max-norm of the projected gradient. 1e-5 (Ceres's default 1e-6 took 15
  // instead of 10 iterations on the benchmark trial for a 0.0004 mm
  // difference in true error, measured with an earlier version of the
  // active set; 1e-4 stopped some solves with small Huber thresholds after
  // 1-2 iterations, 0.05 mm short of convergence).
  double function_tolerance = 1e-5;
  double parameter_tolerance = 1e-8;
  double gradient_tolerance = 1e-10;
  // "sparse_normal_cholesky" (SuiteSparse Cholesky of J^T J, fill-reducing
  // ordering; exploits the banded time structure) or "sparse_schur" (marker
  // offsets eliminated first).
  std::string linear_solver = "sparse_normal_cholesky";
  // Sparse Cholesky library: "eigen_sparse" (Eigen's simplicial LDL^T with
  // AMD ordering: single-threaded) or "suite_sparse" (CHOLMOD; Debian's is
  // built with OpenMP, whose spinning threads cost more than they gain on a
  // loaded 2-core machine; see the doc's measurements).
  std::string sparse_library = "eigen_sparse";
  // Compress each (frame, keypoint) block's 2C rows to 4 (exact for the
  // Gauss-Newton model; see the file comment). false = plain rows.
  bool compress_residuals = true;
  // Bounds on every scale.
  double min_scale = 0.5;
  double max_scale = 2;
  // Smoothing (second differences of control points) of the least-squares
  // fit of the initial trajectory; keeps control points over gaps defined.
  double init_smoothing = 1e-6;
  // Ceres threads (and kinematics threads). 1 = bit-identical results on any
  // machine load; > 1 is faster on one big trial but NOT bit-reproducible
  // (Ceres sums per thread in a scheduling-dependent order, docs/architecture.md s.11).
  int num_threads = 1;
  // Long trials in windows: 0 = the whole trial is one problem; > 0 = a trial
  // of more frames is fitted in consecutive windows of about this many frames
  // along the one spline, each starting window_overlap_frames (plus 3 control
  // points) before the previous one ends, whose first 3 control points it
  // holds at the previous solution (so the curve stays C2) and refits the
  // rest. The subject (scales, offsets) is fitted first, with the curve, on a
  // sample of the trial as large as one window: a range of control points in
  // the middle of each window; the windows hold it. Memory is then bounded by
  // the window, time stays linear. The fit has converged when the sample and
  // every window have. The costs in the summary are the whole trial's objective.
  double window_frames = 0;
  double window_overlap_frames = 50;
  // Largest problem the fit builds, in GB of memory, estimated from its
  // (frame, keypoint) blocks (EstimateBSplineProblemBytes; with windows, a
  // window's share). The fit's memory grows linearly with the problem (about
  // 0.2 MB per frame of 28 keypoints: 22 GB for an hour at 30 fps), so a
  // larger one is refused with an error before anything is computed. 8 GB:
  // about 20 minutes at 30 fps in one problem.
  double max_memory_gb = 8;

  // The field rules plus min_scale < max_scale; throws hb::Error naming the field.
  void Check() const;
  static const OptionFields<BSplineTrajectoryOptions>& Fields();
};

// The spline of a trial: knots over [t_0, t_{T-1}] with spacing
// knot_spacing_frames x the mean frame interval. Throws hb::Error for fewer
// than kMinFramesForSpline frames.
UniformCubicBSpline TrialSpline(const std::vector<double>& timestamps_s, double knot_spacing_frames);
// The shortest trial the B-spline fit accepts (4 frames: as many as a cubic
// segment's control points).
constexpr int kMinFramesForSpline = 4;

// Chains of coordinates (docs/architecture.md s.11): coordinates of joints on one
// unbranched chain of the body tree share a group (the shipped model: root +
// arm, thumb, index, middle, ring, little). Each group lists coordinate
// indices in increasing order; groups are ordered by their first coordinate.
std::vector<std::vector<int>> CoordinateGroups(const KinematicModel& model);

// The B-spline end-to-end fit, starting from `init` (usually FitTwoStage's
// result: its coordinates are fitted by the spline in the least-squares sense
// over the frames that are not kFailed, clamped to the limits; its scales,
// clamped to [min_scale, max_scale], and offsets are the starting values).
// Returns coordinates evaluated at every frame (status kValid where the frame
// had at least one usable detection of a keypoint with a marker,
// kInterpolated where it had none), scales, offsets and a summary
// (iterations, initial/final cost = the objective's total, converged =
// Ceres's CONVERGENCE, wall seconds, a message with Ceres's report and the
// frame counts). Throws hb::Error for: fewer than 2 cameras, a rig/observation
// camera count mismatch, observations that fail Observations2D::Validate
// (e.g. confidences outside [0, 1]), fewer than kMinFramesForSpline frames,
// no usable detection of a keypoint with a model marker, an init of the wrong
// size or without a single usable frame, and bad options.
// `progress` (optional) hears every Levenberg-Marquardt iteration of every
// solve ("bspline: LM", or "bspline: LM, window k of n"); it changes nothing.
ModelFit FitBSplineTrajectory(const Observations2D& observations, const Rig& rig,
                              const KinematicModel& model, const ModelFit& init,
                              const ReprojectionObjectiveOptions& objective,
                              const BSplineTrajectoryOptions& options,
                              ProgressSink* progress = nullptr);

// What the solver's cost function computes at given parameters, for tests and
// diagnostics: the Ceres problem of FitBSplineTrajectory evaluated once.
struct BSplineProblemEvaluation {
  double cost = 0;                 // = EvaluateReprojectionObjective(...).total
  Eigen::VectorXd gradient;        // d cost / d parameters (= J^T r)
  Eigen::MatrixXd jacobian;        // dense J [residuals x parameters] (small problems only)
  Eigen::VectorXd residuals;
  // Parameter layout: control points of group g, control point k, then the
  // scales, then the offsets (marker-major), for every block in the problem.
  int num_parameters = 0;
};
// Builds the problem for control points [n x Q] (n = spline's count), scales
// and offsets and evaluates it with Ceres. `parameters` (optional) receives
// the parameter vector in the layout above, and `set_parameters` (optional)
// replaces it before the evaluation (same layout) -- for finite differences.
BSplineProblemEvaluation EvaluateBSplineProblem(
    const Observations2D& observations, const Rig& rig, const KinematicModel& model,
    const UniformCubicBSpline& spline, const SplineControlPoints& control,
    const Eigen::VectorXd& scales, const MarkerPoints& offsets,
    const ReprojectionObjectiveOptions& objective, bool compress_residuals,
    Eigen::VectorXd* parameters, const Eigen::VectorXd* set_parameters);

// Memory of the B-spline problem of these observations, bytes: the
// (frame, keypoint) blocks with a usable detection of a keypoint with a marker
// (gated or not) x kBSplineBytesPerBlock, measured (docs/performance.md
// "End-to-end").
constexpr double kBSplineBytesPerBlock = 7300;
double EstimateBSplineProblemBytes(const Observations2D& observations, const KinematicModel& model,
                                   const ReprojectionObjectiveOptions& objective);
// Throws hb::Error ("end_to_end (bspline): ...") when that estimate exceeds
// options.max_memory_gb, naming the frames, the estimate and the option.
void CheckBSplineProblemSize(const Observations2D& observations, const KinematicModel& model,
                             const ReprojectionObjectiveOptions& objective,
                             const BSplineTrajectoryOptions& options);

// The input checks of the B-spline fit, which the end_to_end plugin makes
// before its two-stage initialisation: at least 2 cameras, as many in the rig
// as in the observations, observations that pass Observations2D::Validate.
// Throws hb::Error ("end_to_end: ...").
void CheckTrajectoryFitInput(const Observations2D& observations, const Rig& rig);

}  // namespace hb
