#pragma once

// The numerical core of the triangulation methods (docs/methods/triangulation.md):
// - a normalised, weighted DLT of one point from N views (its smallest right
//   singular vector, from the 4x4 normal equations), with a status (Hartley &
//   Zisserman 2004, 12.2);
// - the weighted geometric median of 3D points (Weiszfeld 1937, with the
//   Vardi & Zhang 2000 fix for iterates that land on a data point);
// - the robust pairwise scheme of Roy et al. (paper section E.1): DLT for
//   every camera pair, geometric median of the pairwise points, per-pair
//   weights exp(-d^2 / sigma^2), per-camera weight = median over its pairs,
//   final confidence- and camera-weighted DLT;
// - the shared plumbing of the `dlt` and `robust_triangulation` plugins:
//   input checks, gathering the undistorted views of one keypoint-frame and a
//   deterministic parallel loop over frames.
//
// Normalisation. Each detection is undistorted through its camera's lens model
// (Camera::Unproject: unit ray direction in the camera frame), so the DLT rows
// are written in normalised camera coordinates and do not depend on the pixel
// origin or the focal length. For a unit ray d the two rows are u1^T P and
// u2^T P with {u1, u2} an orthonormal basis of the plane orthogonal to d: the
// same constraint as H&Z's cross-product form [d]x P X = 0 with its two
// independent rows orthonormalised, valid for rays at any angle (also wider
// than 90 degrees off the optical axis). The world is conditioned too: points
// are solved for in Y = (X - c) / s, with c the mean of the camera centres
// and s their RMS distance from c, and mapped back, which removes the
// dependence on where the world origin is (docs/architecture.md s.10).

#include <Eigen/Core>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/data.h"
#include "core/plugins.h"

namespace hb {

// The cameras of a rig with their poses expressed in a conditioned world
// frame Y = (X_in_world - centre_in_world) / scale_m. Immutable; shared by
// every point and thread.
class ConditionedRig {
 public:
  ConditionedRig() = default;
  // centre = mean of the camera centres, scale = their RMS distance from the
  // centre (1 when the rig has a single position, e.g. one camera).
  explicit ConditionedRig(const Rig& rig);

  int size() const { return static_cast<int>(cameras_.size()); }
  const Eigen::Vector3d& centre_in_world() const { return centre_in_world_; }
  double scale_m() const { return scale_m_; }
  // Rotation of cam_from_world (unchanged by the conditioning).
  const Eigen::Matrix3d& R(int camera) const { return cameras_[camera].R; }
  // Translation such that p_in_cam / scale = R Y + t_conditioned.
  const Eigen::Vector3d& t_conditioned(int camera) const { return cameras_[camera].t; }

  Eigen::Vector3d ToConditioned(const Eigen::Vector3d& p_in_world) const {
    return (p_in_world - centre_in_world_) / scale_m_;
  }
  Eigen::Vector3d ToWorld(const Eigen::Vector3d& p_conditioned) const {
    return p_conditioned * scale_m_ + centre_in_world_;
  }

 private:
  struct Pose {
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
  };
  std::vector<Pose> cameras_;
  Eigen::Vector3d centre_in_world_ = Eigen::Vector3d::Zero();
  double scale_m_ = 1;
};

// One view of one point: which camera, the undistorted ray and a weight.
struct TriangulationView {
  int camera = 0;              // index into the ConditionedRig
  Eigen::Vector3d ray_in_cam;  // unit direction in the camera frame (Camera::Unproject)
  double weight = 1;           // >= 0; both DLT rows of the view are multiplied by it
};

// Thresholds of the status checks of TriangulatePoint.
struct DltThresholds {
  // Views whose weight is below relative_weight_floor * (largest weight) do
  // not count as views for the status checks (they still enter the system
  // with their tiny weight): a camera the robust scheme has down-weighted to
  // exp(-25) must neither make a point "seen by two cameras" nor put it
  // "behind" that camera.
  double relative_weight_floor = 1e-3;
  // Fewer counted views than this -> kTooFewViews.
  int min_views = 2;
  // The largest angle between the lines of two counted rays (in world,
  // folded to [0, pi/2], so anti-parallel rays of cameras facing each other
  // count as parallel) must reach this, else kDegenerate (nearly parallel
  // rays: the depth is unconstrained). Radians; 1 degree by default.
  double min_ray_angle_rad = 0.017453292519943295;
  // sigma_3 / sigma_1 of the weighted, conditioned 2N x 4 system below this
  // -> kDegenerate (rank < 3: the solution is not a single point).
  double min_singular_value_ratio = 1e-10;
  // |w| of the unit homogeneous solution below this -> kDegenerate (the
  // solution lies at more than about 1e6 rig scales: a point at infinity).
  double min_homogeneous_w = 1e-6;
};

// The outcome of triangulating one point.
struct TriangulationResult {
  PointStatus status = PointStatus::kTooFewViews;
  // Metres, in world. NaN unless status == kValid.
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Constant(
      std::numeric_limits<double>::quiet_NaN());
  // Singular values of the weighted, conditioned system, descending; zero
  // when it was not solved (too few views).
  Eigen::Vector4d singular_values = Eigen::Vector4d::Zero();
  int num_views = 0;  // views that counted (see DltThresholds::relative_weight_floor)
};

// Weighted DLT of one point from `views` (Hartley & Zisserman 2004, 12.2),
// solved in normalised camera coordinates and the conditioned world of `rig`
// by the eigenvector of the smallest eigenvalue of A^T A (A the stacked 2N x 4
// rows; within 1e-9 m of A's SVD, see the test). Statuses, checked in this order:
// kTooFewViews (fewer than min_views counted views), kDegenerate (rays within
// min_ray_angle_rad of parallel, rank < 3, or a point at infinity),
// kBehindCamera (the point lies behind a counted view: ray . p_in_cam <= 0),
// kValid. Never throws for numerical reasons; views with weight <= 0 are
// skipped; camera indices must be valid (HB_CHECK).
TriangulationResult TriangulatePoint(const ConditionedRig& rig,
                                     const std::vector<TriangulationView>& views,
                                     const DltThresholds& thresholds = {});

// Two-view DLT by the inhomogeneous method (H&Z 2004, 12.2): the same
// normalised rows with the point's homogeneous w fixed to 1, solved by linear
// least squares (a 3x3 system). With unit rows the residuals are distances to
// the lines of sight, so the result is the point with the least weighted
// squared distance to both rays (the midpoint of their common perpendicular
// for equal weights). Same statuses and thresholds as TriangulatePoint
// (except min_views: both views must count); singular_values are not
// computed (zero).
// The pairwise step of RobustTriangulatePoint, where a 4x4 SVD per pair
// would cost ~40x more.
TriangulationResult TriangulatePair(const ConditionedRig& rig, const TriangulationView& a,
                                    const TriangulationView& b,
                                    const DltThresholds& thresholds = {});

// Result of GeometricMedian.
struct GeometricMedianResult {
  Eigen::Vector3d median = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  int iterations = 0;
  bool converged = false;  // the last step was below tolerance
};

// Weighted geometric median argmin_y sum_i w_i |x_i - y| by Weiszfeld's
// iteration (Weiszfeld 1937) with the Vardi & Zhang (2000) modification, so an
// iterate on a data point neither divides by zero nor gets stuck there.
// Starts from the weighted mean; stops when a step is shorter than
// tolerance (same unit as the points) or after max_iterations. Weights must
// be >= 0 with a positive sum (HB_CHECK); empty weights = all 1. An empty
// input returns NaN with converged = false.
GeometricMedianResult GeometricMedian(const std::vector<Eigen::Vector3d>& points,
                                      const std::vector<double>& weights = {},
                                      double tolerance = 1e-10, int max_iterations = 200);

// Parameters of the robust pairwise scheme.
struct RobustParams {
  double sigma_m = 0.02;  // spread of the pairwise weights exp(-d^2 / sigma^2), metres
  // Adaptive spread: sigma = max(sigma_m, spread_factor * median_k d_k), with
  // d_k the distances of the pairwise points to their geometric median. The
  // median distance is a robust scale of how far the inlier pairs scatter, so
  // large detector noise widens sigma instead of rejecting good cameras;
  // outlier pairs (a minority) do not move it. 0 = fixed sigma_m (the paper).
  double spread_factor = 0;
  DltThresholds thresholds;  // for the pairwise and the final DLT
};

// Result of RobustTriangulatePoint.
struct RobustTriangulationResult {
  TriangulationResult final;  // the camera- and confidence-weighted DLT
  // Per input view, the camera weight (median of its pair weights; 0 for a
  // view in no valid pair). Same order as the input views.
  std::vector<double> camera_weights;
  // 3D confidence in [0, 1]: sum over views of camera_weight * view weight,
  // divided by the number of input views; 0 unless final.status == kValid.
  double confidence = 0;
  int num_pairs = 0;        // pairs tried
  int num_valid_pairs = 0;  // pairs whose DLT was valid (they enter the median)
  double sigma_m = 0;       // the spread used (sigma_m, or wider when adaptive), metres
  int median_iterations = 0;
  bool median_converged = true;  // also true when no median was needed
};

// Robust triangulation after Roy et al. (paper section E.1) of one point from
// `views`, whose weights are detection confidences in [0, 1]:
// 1. a DLT for every pair of views (TriangulatePair, weighted by the confidences);
// 2. the geometric median m of the valid pairwise points (Weiszfeld);
// 3. pair weight w_ab = exp(-|X_ab - m|^2 / sigma^2);
// 4. camera weight w_c = median of w_ab over the valid pairs that contain c;
// 5. the final DLT with view weights confidence_c * w_c.
// With no valid pair the status is kBehindCamera when some pair was behind a
// camera, kDegenerate otherwise (and kTooFewViews below min_views views).
// Cost: O(N^2) 3x3 solves and one 4x4 eigensolve for N views; nothing
// combinatorial beyond pairs. No allocation beyond the result's
// camera_weights (per-thread scratch buffers).
RobustTriangulationResult RobustTriangulatePoint(const ConditionedRig& rig,
                                                 const std::vector<TriangulationView>& views,
                                                 const RobustParams& params);

// ---------------------------------------------------------------------------
// Plumbing shared by the triangulation plugins.
// ---------------------------------------------------------------------------

// Throws hb::Error (prefixed with `method`) when the input cannot be used at
// all: no observations or rig, fewer than two cameras in the rig, a camera
// count that differs between rig and observations, or observations that fail
// Observations2D::Validate (confidence outside [0, 1], ...).
void CheckTriangulationInput(const MethodInput& input, const std::string& method);

// The views of keypoint j in frame t: every camera whose detection is not
// missing and has confidence >= min_confidence, undistorted through the
// camera's lens model, with weight = confidence. Throws hb::Error when a
// lens model cannot unproject.
void GatherViews(const Observations2D& observations, const Rig& rig, int t, int j,
                 double min_confidence, std::vector<TriangulationView>* views);

// Runs body(begin, end) over [0, num_frames) split into at most num_threads
// contiguous blocks (static partitioning; 0 = std::thread::hardware_concurrency).
// Each frame's result must depend on that frame only, so outputs are
// bit-identical for any thread count. An exception thrown by a block is
// rethrown here (the one of the lowest block) after all threads joined.
void ParallelForFrames(int num_frames, int num_threads,
                       const std::function<void(int begin, int end)>& body);

// The thread count a num_threads option means (0 = hardware concurrency, at
// least 1).
int ResolveNumThreads(int num_threads);

// What a per-point triangulator returns to TriangulateAllPoints.
struct PointEstimate {
  PointStatus status = PointStatus::kTooFewViews;
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Constant(
      std::numeric_limits<double>::quiet_NaN());  // NaN unless kValid
  double confidence = 0;  // in [0, 1]; 0 unless kValid
  int iterations = 0;     // inner iterations (e.g. Weiszfeld), summed in the summary
  bool converged = true;
};
// Called once per keypoint-frame with its views (see GatherViews), from
// several threads at once: must be thread-safe and depend on its argument only.
using PointTriangulator = std::function<PointEstimate(const std::vector<TriangulationView>&)>;

// The frame loop of the triangulation plugins: checks the input
// (CheckTriangulationInput), gathers the views of every keypoint-frame,
// calls `triangulate` on frames in parallel (ParallelForFrames) and fills a
// Reconstruction: keypoints_in_world, point_status, point_confidence and a
// summary (seconds = wall time, iterations = sum of the points' iterations,
// converged = every point converged, message = StatusCounts). Points that are
// not kValid are NaN.
Reconstruction TriangulateAllPoints(const MethodInput& input, const std::string& method,
                                    double min_confidence, int num_threads,
                                    const PointTriangulator& triangulate);

// One-line counts of the point statuses of a reconstruction, e.g.
// "valid 250, too_few_views 2, degenerate 0, behind_camera 0 of 252 points".
std::string StatusCounts(const std::vector<PointStatus>& status);

}  // namespace hb
