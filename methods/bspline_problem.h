#pragma once

// The Ceres problem of the B-spline fit (methods/bspline_trajectory.h, whose
// file comment describes its structure): the parameter layout, the per-frame
// kinematics cache, the (frame, keypoint) reprojection blocks, the offset
// prior, and the masks of the active set that handles the joint limits and
// scale bounds (methods/bspline_trajectory.cc's SolveWithBounds drives it).
// Internal to methods/: bspline_trajectory.cc builds and solves it.

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <vector>

#include "core/camera.h"
#include "core/data.h"
#include "core/kinematics.h"
#include "methods/bspline.h"
#include "methods/reprojection_objective.h"

namespace hb {
namespace bspline_internal {

// Everything the cost functions share: the layout of the parameter vector
// (Ceres's user memory), the spline basis per frame and the per-frame
// kinematics cache filled by KinematicsCache::PrepareForEvaluation.
struct SharedData {
  const KinematicModel* model = nullptr;
  const Rig* rig = nullptr;
  std::vector<SplineBasis> basis;        // [T]
  std::vector<std::vector<int>> groups;  // coordinate groups
  std::vector<int> group_offset;         // start of group g's control points in params
  int num_control_points = 0;
  int scales_offset = 0;
  int offsets_offset = 0;
  std::vector<double> params;                // all parameters (Ceres user memory)
  std::vector<int> active_frames;            // frames with residual blocks
  std::vector<KinematicsResult> kinematics;  // [T], filled for active frames
  bool kinematics_ok = true;
  int num_threads = 1;

  double* ControlPoint(int g, int k) {
    return params.data() + group_offset[g] + k * static_cast<int>(groups[g].size());
  }
  double* Scales() { return params.data() + scales_offset; }
  double* Offset(int m) { return params.data() + offsets_offset + 3 * m; }
};

// Forward kinematics (and its Jacobian when asked) once per active frame at
// the parameters Ceres is about to evaluate (it copies them to user memory
// first), shared by every residual block of the frame.
class KinematicsCache : public ceres::EvaluationCallback {
 public:
  explicit KinematicsCache(SharedData* data) : data_(data) {}
  void PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) override;

 private:
  SharedData* data_;
  bool has_jacobians_ = false;
};

class ReprojectionBlock;  // one (frame, keypoint)'s reprojection terms (bspline_problem.cc)

// Which entries of a parameter block are held, as a function of the point:
// those held for good (BSplineProblem::Hold) and, with the active set on,
// those on a bound that the cost's gradient pushes against (UpdatePushed).
struct BlockMask {
  std::vector<double> lower, upper;  // bounds (+-inf: none)
  std::vector<char> held;            // held for good
  std::vector<char> pushed;          // on a bound, gradient pointing out of the box (last update)
  bool active_set = true;            // false: only `held` (max_bound_solves 0)
  bool lifted = false;               // true: nothing held (for the gradient)
  bool OnBound(int i, double x) const { return x <= lower[i] || x >= upper[i]; }
  bool Holds(int i, double x) const {
    if (lifted) return false;
    if (held[i]) return true;
    return active_set && pushed[i] && OnBound(i, x);
  }
};

// A range [begin, end) of control-point indices.
struct ControlRange {
  int begin = 0;
  int end = std::numeric_limits<int>::max();
};

// The part of the trial a problem covers (FitBSplineTrajectory's windows and
// its subject sample): the frames all of whose 4 control points are in one of
// the ranges, with the first 3 control points of each range held when asked
// (they continue the previous window's curve) and the subject (scales,
// offsets) held when asked. By default the whole trial.
struct SplineWindow {
  std::vector<ControlRange> ranges = {ControlRange()};
  bool hold_start = false;
  bool hold_subject = false;
  bool Covers(const SplineBasis& b) const {
    for (const ControlRange& r : ranges)
      if (b.first >= r.begin && b.first + 4 <= r.end) return true;
    return false;
  }
};

// The (frame, keypoint) residual blocks the problem of these observations
// has: those of a keypoint with a model marker and at least one detection the
// objective uses (UsesDetection). What the memory estimate counts.
int64_t CountBSplineBlocks(const Observations2D& observations, const KinematicModel& model,
                           const ReprojectionObjectiveOptions& objective);

// The Ceres problem of the B-spline fit, with its shared data. The
// observations, rig and model must outlive it.
class BSplineProblem {
 public:
  BSplineProblem(const Observations2D& observations, const Rig& rig, const KinematicModel& model,
                 const UniformCubicBSpline& spline, const ReprojectionObjectiveOptions& objective,
                 bool compress, int num_threads, const SplineWindow& window = {});
  BSplineProblem(const BSplineProblem&) = delete;
  BSplineProblem& operator=(const BSplineProblem&) = delete;

  // The window's held parameters (SplineWindow): call after SetBounds and Hold.
  void HoldWindow();
  // Joint limits on control points, scale bounds (recorded for the active set).
  void SetBounds(double min_scale, double max_scale);
  // Coordinates and scale groups that keep their starting values
  // (methods/observability.h): the entries of every control point of their
  // group, the entries of the scales block. Call after SetBounds.
  void Hold(const std::vector<int>& coordinates, const std::vector<int>& scales);
  // The active set on (the bounded entries on a bound that the gradient
  // pushes against are held) or off (only Hold's entries).
  void SetActiveSet(bool on);
  // The active set from the exact gradient at the current values (a Ceres
  // evaluation: not during a solve). Returns how many entries changed sides.
  int UpdatePushedFromEvaluation();
  // The active set from the gradient at the last Jacobian evaluation, from
  // the marker gradients the residual blocks kept (during a solve, after a
  // step: Ceres has evaluated the Jacobian at the new point). Returns how
  // many entries changed sides.
  int UpdatePushedFromLastJacobian();
  // Entries held on a bound at the current values (not Hold's).
  int NumHeldOnBounds() const;

  void SetValues(const SplineControlPoints& control, const Eigen::VectorXd& scales,
                 const MarkerPoints& offsets);
  SplineControlPoints Control() const;
  Eigen::VectorXd Scales() const;
  MarkerPoints Offsets() const;
  // Parameters of the blocks in the problem, in layout order
  // (BSplineProblemEvaluation's layout), and their replacement.
  Eigen::VectorXd Parameters() const;
  void SetParameters(const Eigen::VectorXd& values);

  ceres::Problem& problem() { return *problem_; }
  // The parameter blocks in the problem, in layout order.
  const std::vector<double*>& blocks() const { return blocks_; }
  // Whether `block` is a marker offset block (sparse_schur eliminates them first).
  bool IsOffsetBlock(const double* block) { return block >= data_.Offset(0); }
  const std::vector<bool>& frame_has_data() const { return frame_has_data_; }
  int64_t num_detections() const { return num_detections_; }

 private:
  SharedData data_;
  KinematicsCache cache_;
  std::unique_ptr<ceres::Problem> problem_;  // destroyed before the cache and data
  std::vector<double*> blocks_;
  std::vector<bool> frame_has_data_;
  int64_t num_detections_ = 0;

  std::vector<const ReprojectionBlock*> reprojection_blocks_;  // owned by problem_
  SplineWindow window_;
  // The held entries of each block with bounds or held entries, read by its
  // MaskedManifold (std::map: the addresses stay valid).
  std::map<const double*, BlockMask> masks_;

  // Marks the bounded entries on a bound whose gradient (`gradient(block, i)`)
  // points out of the box: moving into it would raise the cost to first
  // order, so they are held. Returns how many marks changed.
  template <typename GradientOf>
  int UpdatePushed(const GradientOf& gradient);
  // The block's mask, created with its MaskedManifold on first use.
  BlockMask& Mask(double* block);
  void Bound(double* block, int index, double lower, double upper);
  // Held for good: the block constant when every entry is.
  void HoldEntries(double* block, const std::vector<int>& entries);
  // Start of each block in the layout of Parameters().
  std::map<const double*, int> BlockStarts() const;
  // d cost / d parameters at the current values, every entry of the blocks
  // that are not constant (nothing held for the evaluation).
  Eigen::VectorXd Gradient();
};

}  // namespace bspline_internal
}  // namespace hb
