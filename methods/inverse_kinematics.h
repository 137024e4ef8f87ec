#pragma once

// Marker-based inverse kinematics and scaling on a KinematicModel with Ceres,
// used by the `two_stage` method (docs/methods/two_stage.md):
// - SolveIk: one frame's coordinates from 3D marker targets by weighted least
//   squares  0.5 sum_m w_m |x_m(q) - y_m|^2,  joint limits as bounds;
// - FitScaling: scales, marker offsets and one pose per frame on a few
//   (static) frames, a MAP estimate with an L2 prior on the offsets;
// - AlignRoot: the root (free-joint) pose from the markers that only the root
//   moves, by a rigid alignment (Umeyama 1991, Eigen::umeyama), as the
//   initial guess of an IK solve.
// All Jacobians are analytic (KinematicModel::Evaluate with_jacobian); every
// solve is single-threaded and deterministic.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/kinematics.h"

namespace ceres {
class CostFunction;
class Problem;
}

namespace hb {

class ProgressSink;  // core/plugins.h

// The 3D targets of one frame, one per model marker.
struct MarkerTargets {
  MarkerPoints points;      // [M x 3] world, m; ignored where weight == 0
  Eigen::VectorXd weights;  // [M] >= 0 (e.g. 3D confidence); 0 = no target
  // Markers with a positive weight.
  int NumActive() const;
};

// How SolveIk solves the linear system of each Levenberg-Marquardt step
// (FitScaling always uses DENSE_SCHUR).
enum class IkLinearSolver {
  // Ceres DENSE_NORMAL_CHOLESKY: Cholesky of the Q x Q normal equations
  // J^T J + D. The IK problems are small and well scaled (metres and radians),
  // so the squared condition number costs nothing measurable
  // (docs/performance.md "Two-stage"), and it is several times cheaper than
  // a QR of the 3K x Q Jacobian.
  kDenseNormalCholesky,
  // Ceres DENSE_QR: Householder QR of the Jacobian (the default before
  // 2026-12-22; kept as the benchmark's reference).
  kDenseQr,
};

// Stopping rules of the Ceres Levenberg-Marquardt solves.
struct SolveLimits {
  int max_iterations = 50;
  double function_tolerance = 1e-10;   // relative cost decrease
  double parameter_tolerance = 1e-10;  // relative step
  double gradient_tolerance = 1e-14;   // max-norm of the projected gradient
  IkLinearSolver linear_solver = IkLinearSolver::kDenseNormalCholesky;  // SolveIk only
};

// Outcome of one solve.
struct SolveOutcome {
  double initial_cost = 0;  // Ceres cost (0.5 * sum of squared residuals)
  double final_cost = 0;
  int iterations = 0;       // successful + unsuccessful steps
  bool converged = false;   // Ceres termination CONVERGENCE
  bool usable = false;      // the result is finite and Ceres did not fail
  std::string message;      // Ceres' brief report
};

// The lower / upper bounds that Ceres gets for coordinate k: the joint range
// for limited coordinates, +-infinity otherwise.
Eigen::VectorXd CoordinateLowerBounds(const KinematicModel& model);
Eigen::VectorXd CoordinateUpperBounds(const KinematicModel& model);

// `coordinates` clamped into the joint limits.
Eigen::VectorXd ClampToLimits(const KinematicModel& model, const Eigen::VectorXd& coordinates);

// Coordinates of the model's root free joint (its 6 coordinate indices,
// tx ty tz rx ry rz), empty when the first joint is not a free joint of a
// child of the world.
std::vector<int> RootCoordinates(const KinematicModel& model);

// Markers moved only by the root coordinates (e.g. sternum, clavicle and the
// shoulder joint centre of the shipped model).
std::vector<int> RootMarkers(const KinematicModel& model);

// Sets the root coordinates of *coordinates so that the model's markers best
// match the targets in a rigid (rotation + translation) least-squares sense:
// the root markers with a target when there are at least three of them, else
// every marker with a target (a rough guess: the other joints are taken as
// they are). Returns false (and leaves *coordinates) when fewer than three
// targets can be used, the points are collinear, or the model has no root
// free joint.
bool AlignRoot(const KinematicModel& model, const Eigen::VectorXd& scales,
               const MarkerPoints& offsets, const MarkerTargets& targets,
               Eigen::VectorXd* coordinates);

// Weighted marker least squares for one frame, from *coordinates (the warm
// start, clamped into the limits first) with scales and offsets fixed; the
// coordinates listed in `held` keep their (clamped) starting values (the
// unobserved ones, methods/observability.h). Writes the solution into
// *coordinates when the outcome is usable.
SolveOutcome SolveIk(const KinematicModel& model, const Eigen::VectorXd& scales,
                     const MarkerPoints& offsets, const MarkerTargets& targets,
                     const SolveLimits& limits, Eigen::VectorXd* coordinates,
                     const std::vector<int>& held = {});

// The cost functions of the solves below, exposed for derivative tests.
// Marker residuals sqrt(w_m) * inverse_sigma * (x_m - y_m), 3 per marker with
// a positive weight (marker order), with analytic Jacobians from
// KinematicModel::Evaluate. Parameter blocks: [coordinates (Q)] with
// fixed_scales / fixed_offsets (empty: unit / zero), or, with fit_shape,
// [coordinates (Q), scales (G), offsets (3M, row-major M x 3)]. The model
// must outlive the cost function; not thread-safe (working memory).
ceres::CostFunction* NewMarkerCost(const KinematicModel& model, const MarkerTargets& targets,
                                   double inverse_sigma, bool fit_shape,
                                   const Eigen::VectorXd& fixed_scales = {},
                                   const MarkerPoints& fixed_offsets = {});
// The offsets' prior: residuals offset / sigma over one block of `size` values.
ceres::CostFunction* NewOffsetPrior(int size, double inverse_sigma);

// Holds the entries `held` (sorted or not, each in [0, size)) of a parameter
// block of `size` values at their current values: a ceres::SubsetManifold,
// or a constant block when every entry is held. No-op for an empty list.
void HoldEntries(ceres::Problem* problem, double* block, int size, const std::vector<int>& held);

// Settings of FitScaling.
struct ScalingSettings {
  double marker_sigma_m = 0.005;  // data term: w |x - y|^2 / marker_sigma_m^2
  double offset_sigma_m = 0.01;   // prior: |offset|^2 / offset_sigma_m^2
  double min_scale = 0.5;         // bounds of every scale
  double max_scale = 2;
  SolveLimits limits;
  // Coordinates (of every frame's pose) and scale groups that keep their
  // starting values (methods/observability.h).
  std::vector<int> held_coordinates;
  std::vector<int> held_scales;
  // Told every Levenberg-Marquardt iteration (stage "two_stage: scaling");
  // nullable; does not change the solve.
  ProgressSink* progress = nullptr;
};

// Fits scales [G], marker offsets [M x 3] (body frames) and one coordinate
// vector per frame together to the targets of those frames:
//   0.5 sum_f sum_m w_fm |x_m(q_f, s, o) - y_fm|^2 / marker_sigma_m^2
//   + 0.5 sum_m |o_m|^2 / offset_sigma_m^2,
// scales bounded to [min_scale, max_scale], coordinates to the joint limits.
// Markers without a target in any frame keep a zero offset. Starts from
// *scales, *offsets and *coordinates (one per frame) and writes the solution
// back when usable. Ceres DENSE_SCHUR with the per-frame poses eliminated.
SolveOutcome FitScaling(const KinematicModel& model, const std::vector<MarkerTargets>& targets,
                        const ScalingSettings& settings, Eigen::VectorXd* scales,
                        MarkerPoints* offsets, std::vector<Eigen::VectorXd>* coordinates);

}  // namespace hb
