#include "methods/bspline_trajectory.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <thread>

#include "core/error.h"
#include "methods/inverse_kinematics.h"
#include "methods/solver_progress.h"

namespace hb {

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

void CheckObjectiveOptions(const ReprojectionObjectiveOptions& o) {
  if (!(o.huber_px > 0))
    HB_THROW("ReprojectionObjectiveOptions::huber_px = ", o.huber_px,
             ". Violated constraint: huber_px > 0");
  if (!(o.offset_weight >= 0))
    HB_THROW("ReprojectionObjectiveOptions::offset_weight = ", o.offset_weight,
             ". Violated constraint: offset_weight >= 0");
  if (!(o.min_confidence >= 0 && o.min_confidence <= 1))
    HB_THROW("ReprojectionObjectiveOptions::min_confidence = ", o.min_confidence,
             ". Violated constraint: 0 <= min_confidence <= 1");
}

// One detection of a (frame, keypoint) residual block.
struct View {
  int camera;
  double u, v, confidence;
};

// Everything the cost functions share: the layout of the parameter vector
// (Ceres's user memory), the spline basis per frame and the per-frame
// kinematics cache filled by KinematicsCache::PrepareForEvaluation.
struct SharedData {
  const KinematicModel* model = nullptr;
  const Rig* rig = nullptr;
  std::vector<SplineBasis> basis;          // [T]
  std::vector<std::vector<int>> groups;    // coordinate groups
  std::vector<int> group_offset;           // start of group g's control points in params
  int num_control_points = 0;
  int scales_offset = 0;
  int offsets_offset = 0;
  std::vector<double> params;              // all parameters (Ceres user memory)
  std::vector<int> active_frames;          // frames with residual blocks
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

  void PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) override {
    if (!new_evaluation_point && (has_jacobians_ || !evaluate_jacobians)) return;
    has_jacobians_ = evaluate_jacobians;
    SharedData& d = *data_;
    const KinematicModel& model = *d.model;
    const int G = model.num_scales();
    const int M = model.num_markers();
    const Eigen::VectorXd scales = Eigen::Map<const Eigen::VectorXd>(d.Scales(), G);
    const MarkerPoints offsets = Eigen::Map<const MarkerPoints>(d.Offset(0), M, 3);
    const int num_frames = static_cast<int>(d.active_frames.size());
    const int num_threads = std::max(1, std::min(d.num_threads, num_frames));
    std::vector<char> ok(num_threads, 1);
    auto work = [&](int thread, int begin, int end) {
      Eigen::VectorXd q(model.num_coordinates());
      try {
        for (int i = begin; i < end; ++i) {
          const int t = d.active_frames[i];
          const SplineBasis& b = d.basis[t];
          for (size_t g = 0; g < d.groups.size(); ++g) {
            const std::vector<int>& group = d.groups[g];
            for (size_t p = 0; p < group.size(); ++p) {
              double value = 0;
              for (int k = 0; k < 4; ++k) value += b.weights[k] * d.ControlPoint(g, b.first + k)[p];
              q[group[p]] = value;
            }
          }
          model.Evaluate(q, scales, offsets, evaluate_jacobians, &d.kinematics[t]);
        }
      } catch (const std::exception&) {
        ok[thread] = 0;
      }
    };
    if (num_threads == 1) {
      work(0, 0, num_frames);
    } else {
      // Frames are independent: static blocks give the same values for any
      // thread count.
      std::vector<std::thread> threads;
      for (int i = 0; i < num_threads; ++i)
        threads.emplace_back(work, i, num_frames * i / num_threads,
                             num_frames * (i + 1) / num_threads);
      for (std::thread& th : threads) th.join();
    }
    d.kinematics_ok = std::all_of(ok.begin(), ok.end(), [](char c) { return c != 0; });
  }

 private:
  SharedData* data_;
  bool has_jacobians_ = false;
};

// The reprojection terms of one (frame, keypoint): for each camera c that saw
// it, a 2-vector r_c with |r_c|^2 / 2 = w_c g(e_c) / (T J C) (the camera's
// term of L_Pi; g = Huber), stacked; with compression, the stack r = [r_c]
// and its Jacobian A (2C x 3, w.r.t. the marker) are replaced by
// [Q1^T r, |r - Q1 Q1^T r|] and [R; 0] from A = Q1 R, which leaves |r|^2,
// A^T r and A^T A unchanged.
class ReprojectionBlock : public ceres::CostFunction {
 public:
  ReprojectionBlock(SharedData* data, int frame, int marker, std::vector<int> groups,
                    std::vector<View> views, double normaliser, double huber_px, bool compress)
      : data_(data),
        frame_(frame),
        marker_(marker),
        groups_(std::move(groups)),
        views_(std::move(views)),
        normaliser_(normaliser),
        huber_px_(huber_px) {
    const int rows = 2 * static_cast<int>(views_.size());
    compress_ = compress && rows > 4;
    set_num_residuals(compress_ ? 4 : rows);
    for (int g : groups_)
      for (int k = 0; k < 4; ++k)
        mutable_parameter_block_sizes()->push_back(static_cast<int>(data_->groups[g].size()));
    mutable_parameter_block_sizes()->push_back(data_->model->num_scales());
    mutable_parameter_block_sizes()->push_back(3);
  }

  int frame() const { return frame_; }
  int marker() const { return marker_; }
  const std::vector<int>& groups() const { return groups_; }
  // d (|r|^2 / 2) / d marker position at the last evaluation with Jacobians
  // (= A^T r): what the active set of the bounds needs of the gradient.
  const Eigen::Vector3d& marker_gradient() const { return marker_gradient_; }

  bool Evaluate(double const* const* /*parameters: read from the cache*/, double* residuals,
                double** jacobians) const override {
    const SharedData& d = *data_;
    if (!d.kinematics_ok) return false;
    const KinematicsResult& kin = d.kinematics[frame_];
    const Eigen::Vector3d x = kin.markers.row(marker_).transpose();
    const int rows = 2 * static_cast<int>(views_.size());
    Eigen::VectorXd r(rows);
    Eigen::Matrix<double, Eigen::Dynamic, 3> A(rows, 3);
    Eigen::Matrix<double, 2, 3> dpixel_dpoint = Eigen::Matrix<double, 2, 3>::Zero();
    for (size_t i = 0; i < views_.size(); ++i) {
      const View& view = views_[i];
      const Camera& camera = (*d.rig)[view.camera];
      const Eigen::Vector3d x_in_cam = camera.cam_from_world() * x;
      r.segment<2>(2 * i).setZero();
      A.middleRows<2>(2 * i).setZero();
      // Behind the camera: the term is 0 (as in EvaluateReprojectionObjective).
      if (!(x_in_cam.z() > 0)) continue;
      const Eigen::Vector2d pixel =
          camera.ProjectFromCamera(x_in_cam, jacobians ? &dpixel_dpoint : nullptr);
      if (!pixel.allFinite()) continue;
      const Eigen::Vector2d error(pixel.x() - view.u, pixel.y() - view.v);
      const double e = error.norm();
      const double w = view.confidence * normaliser_;
      Eigen::Matrix2d dr_dpixel;
      if (e <= huber_px_) {
        // Quadratic zone: r = sqrt(w) error.
        const double s = std::sqrt(w);
        r.segment<2>(2 * i) = s * error;
        dr_dpixel = s * Eigen::Matrix2d::Identity();
      } else {
        // Linear zone: r = rho(e) u, rho = sqrt(2 w delta (e - delta/2)), u = error / e.
        const double rho = std::sqrt(2 * w * huber_px_ * (e - 0.5 * huber_px_));
        const Eigen::Vector2d u = error / e;
        r.segment<2>(2 * i) = rho * u;
        const Eigen::Matrix2d uu = u * u.transpose();
        dr_dpixel = (w * huber_px_ / rho) * uu + (rho / e) * (Eigen::Matrix2d::Identity() - uu);
      }
      if (jacobians)
        A.middleRows<2>(2 * i) = dr_dpixel * dpixel_dpoint * camera.cam_from_world().R();
    }

    // S: the rows that multiply d marker / d parameters.
    Eigen::Matrix<double, Eigen::Dynamic, 3> S;
    if (compress_) {
      const Eigen::HouseholderQR<Eigen::Matrix<double, Eigen::Dynamic, 3>> qr(A);
      const Eigen::VectorXd qtr = qr.householderQ().adjoint() * r;
      for (int k = 0; k < 3; ++k) residuals[k] = qtr[k];
      residuals[3] = qtr.tail(rows - 3).norm();
      if (jacobians) {
        S = Eigen::Matrix<double, Eigen::Dynamic, 3>::Zero(4, 3);
        S.topRows<3>() = qr.matrixQR().topRows<3>().triangularView<Eigen::Upper>();
      }
    } else {
      for (int k = 0; k < rows; ++k) residuals[k] = r[k];
      S = A;
    }
    if (!jacobians) return true;

    const int out_rows = num_residuals();
    marker_gradient_ = S.transpose() * Eigen::Map<const Eigen::VectorXd>(residuals, out_rows);
    int block = 0;
    for (int g : groups_) {
      const std::vector<int>& group = d.groups[g];
      const int width = static_cast<int>(group.size());
      // S * d marker / d (group's coordinates), then times each basis weight.
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic> dmarker_dgroup(3, width);
      for (int p = 0; p < width; ++p)
        dmarker_dgroup.col(p) = kin.dmarkers_dcoordinates.block<3, 1>(3 * marker_, group[p]);
      const Eigen::MatrixXd sd = S * dmarker_dgroup;
      const SplineBasis& b = d.basis[frame_];
      for (int k = 0; k < 4; ++k, ++block) {
        if (!jacobians[block]) continue;
        Eigen::Map<RowMatrix>(jacobians[block], out_rows, width) = b.weights[k] * sd;
      }
    }
    const int G = d.model->num_scales();
    if (jacobians[block])
      Eigen::Map<RowMatrix>(jacobians[block], out_rows, G) =
          S * kin.dmarkers_dscales.middleRows(3 * marker_, 3);
    ++block;
    if (jacobians[block])
      Eigen::Map<RowMatrix>(jacobians[block], out_rows, 3) = S * kin.dmarker_doffset[marker_];
    return true;
  }

 private:
  SharedData* data_;
  int frame_;
  int marker_;
  std::vector<int> groups_;
  std::vector<View> views_;
  double normaliser_;
  double huber_px_;
  bool compress_ = false;
  // Written by Evaluate (each block is evaluated by one thread at a time).
  mutable Eigen::Vector3d marker_gradient_ = Eigen::Vector3d::Zero();
};

// offset_weight * L_beta for one marker: r = sqrt(2 lambda / (3 M)) offset.
class OffsetPrior : public ceres::SizedCostFunction<3, 3> {
 public:
  explicit OffsetPrior(double factor) : factor_(factor) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    for (int k = 0; k < 3; ++k) residuals[k] = factor_ * parameters[0][k];
    if (jacobians && jacobians[0]) {
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> J(jacobians[0]);
      J = factor_ * Eigen::Matrix3d::Identity();
    }
    return true;
  }

 private:
  double factor_;
};

// Which entries of a parameter block are held, as a function of the point:
// those held for good (Hold) and, with the active set on, those on a bound
// that the cost's gradient pushes against (SolveWithBounds).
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

// A parameter block whose held entries (BlockMask, evaluated at the point)
// do not move: Plus adds the step to the free entries only and the Plus
// Jacobian is the diagonal of the free ones, so a held entry's Jacobian
// column is zero and Levenberg-Marquardt (whose damping keeps the system
// definite) gives it a zero step. Because the mask is a function of the
// point, Ceres computes the Jacobian of every accepted point with the set of
// that point: the active set changes with the iterate, and the tangent space
// keeps its size (unlike ceres::SubsetManifold), so the problem is never
// rebuilt.
class MaskedManifold : public ceres::Manifold {
 public:
  explicit MaskedManifold(const BlockMask* mask) : mask_(mask) {}
  int AmbientSize() const override { return Size(); }
  int TangentSize() const override { return Size(); }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    for (int i = 0; i < Size(); ++i) x_plus_delta[i] = mask_->Holds(i, x[i]) ? x[i] : x[i] + delta[i];
    return true;
  }
  bool PlusJacobian(const double* x, double* jacobian) const override {
    Diagonal(x, jacobian);
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    for (int i = 0; i < Size(); ++i) y_minus_x[i] = mask_->Holds(i, x[i]) ? 0.0 : y[i] - x[i];
    return true;
  }
  bool MinusJacobian(const double* x, double* jacobian) const override {
    Diagonal(x, jacobian);
    return true;
  }

 private:
  int Size() const { return static_cast<int>(mask_->held.size()); }
  void Diagonal(const double* x, double* jacobian) const {
    const int n = Size();
    std::fill(jacobian, jacobian + n * n, 0.0);
    for (int i = 0; i < n; ++i) jacobian[i * n + i] = mask_->Holds(i, x[i]) ? 0.0 : 1.0;
  }
  const BlockMask* mask_;
};

// The part of the trial a problem covers (FitBSplineTrajectory's windows):
// the frames whose 4 control points are in [begin, end), with the first 3 of
// them held (they continue the previous window's curve) and the subject
// (scales, offsets) held when asked.
struct SplineWindow {
  int begin = 0;
  int end = std::numeric_limits<int>::max();
  bool hold_start = false;
  bool hold_subject = false;
  bool Covers(const SplineBasis& b) const { return b.first >= begin && b.first + 4 <= end; }
};

// The Ceres problem of the B-spline fit, with its shared data.
class BSplineProblem {
 public:
  BSplineProblem(const Observations2D& observations, const Rig& rig, const KinematicModel& model,
                 const UniformCubicBSpline& spline, const ReprojectionObjectiveOptions& objective,
                 bool compress, int num_threads, const SplineWindow& window = {})
      : cache_(&data_) {
    const int T = observations.num_frames();
    const int C = observations.num_cameras();
    const int M = model.num_markers();
    const int G = model.num_scales();
    data_.model = &model;
    data_.rig = &rig;
    data_.num_threads = num_threads;
    data_.groups = CoordinateGroups(model);
    data_.num_control_points = spline.num_control_points();
    int offset = 0;
    for (const std::vector<int>& group : data_.groups) {
      data_.group_offset.push_back(offset);
      offset += data_.num_control_points * static_cast<int>(group.size());
    }
    data_.scales_offset = offset;
    data_.offsets_offset = offset + G;
    data_.params.assign(data_.offsets_offset + 3 * M, 0.0);
    data_.kinematics.resize(T);
    for (int t = 0; t < T; ++t) data_.basis.push_back(spline.Basis(observations.timestamps_s()[t]));

    // Groups that move each marker.
    std::vector<int> group_of(model.num_coordinates(), -1);
    for (size_t g = 0; g < data_.groups.size(); ++g)
      for (int i : data_.groups[g]) group_of[i] = static_cast<int>(g);
    std::vector<std::vector<int>> marker_groups(M);
    for (int m = 0; m < M; ++m) {
      for (int i : model.markers()[m].coordinates) marker_groups[m].push_back(group_of[i]);
      std::sort(marker_groups[m].begin(), marker_groups[m].end());
      marker_groups[m].erase(std::unique(marker_groups[m].begin(), marker_groups[m].end()),
                             marker_groups[m].end());
    }

    const std::vector<int> marker = MarkerIndexForKeypoints(model, observations.keypoints());
    int J = 0;
    for (int m : marker) J += m >= 0;
    const double normaliser = 1.0 / (static_cast<double>(T) * J * C);

    ceres::Problem::Options problem_options;
    problem_options.evaluation_callback = &cache_;
    problem_ = std::make_unique<ceres::Problem>(problem_options);
    frame_has_data_.assign(T, false);
    std::vector<View> views;
    for (int t = 0; t < T; ++t) {
      if (!window.Covers(data_.basis[t])) continue;
      for (int j = 0; j < observations.num_keypoints(); ++j) {
        const int m = marker[j];
        if (m < 0) continue;
        views.clear();
        for (int c = 0; c < C; ++c) {
          const Detection2D& det = observations.at(t, c, j);
          if (UsesDetection(det, objective)) views.push_back({c, det.u, det.v, det.confidence});
        }
        if (views.empty()) continue;
        frame_has_data_[t] = true;
        std::vector<double*> blocks;
        const SplineBasis& b = data_.basis[t];
        for (int g : marker_groups[m])
          for (int k = 0; k < 4; ++k) blocks.push_back(data_.ControlPoint(g, b.first + k));
        blocks.push_back(data_.Scales());
        blocks.push_back(data_.Offset(m));
        auto* block = new ReprojectionBlock(&data_, t, m, marker_groups[m], views, normaliser,
                                            objective.huber_px, compress);
        reprojection_blocks_.push_back(block);
        problem_->AddResidualBlock(block, nullptr, blocks);
        ++num_detections_;
      }
      if (frame_has_data_[t]) data_.active_frames.push_back(t);
    }
    const double prior = std::sqrt(2 * objective.offset_weight / (3.0 * M));
    if (!window.hold_subject)
      for (int m = 0; m < M; ++m)
        problem_->AddResidualBlock(new OffsetPrior(prior), nullptr, data_.Offset(m));

    // Parameter blocks in layout order (those in the problem).
    for (size_t g = 0; g < data_.groups.size(); ++g)
      for (int k = 0; k < data_.num_control_points; ++k) {
        double* block = data_.ControlPoint(static_cast<int>(g), k);
        if (problem_->HasParameterBlock(block)) blocks_.push_back(block);
      }
    if (problem_->HasParameterBlock(data_.Scales())) blocks_.push_back(data_.Scales());
    for (int m = 0; m < M; ++m)
      if (problem_->HasParameterBlock(data_.Offset(m))) blocks_.push_back(data_.Offset(m));
    window_ = window;
  }

  // The window's held parameters (SplineWindow): call after SetBounds and Hold.
  void HoldWindow() {
    if (window_.hold_start)
      for (size_t g = 0; g < data_.groups.size(); ++g)
        for (int k = window_.begin; k < window_.begin + 3 && k < data_.num_control_points; ++k) {
          double* block = data_.ControlPoint(static_cast<int>(g), k);
          if (problem_->HasParameterBlock(block)) problem_->SetParameterBlockConstant(block);
        }
    if (window_.hold_subject)
      for (double* block : blocks_)
        if (block >= data_.Scales()) problem_->SetParameterBlockConstant(block);
  }

  // Joint limits on control points, scale bounds (recorded for the active
  // set of SolveWithBounds).
  void SetBounds(double min_scale, double max_scale) {
    const std::vector<Coordinate>& coordinates = data_.model->coordinates();
    for (size_t g = 0; g < data_.groups.size(); ++g)
      for (int k = 0; k < data_.num_control_points; ++k) {
        double* block = data_.ControlPoint(static_cast<int>(g), k);
        if (!problem_->HasParameterBlock(block)) continue;
        for (size_t p = 0; p < data_.groups[g].size(); ++p) {
          const Coordinate& c = coordinates[data_.groups[g][p]];
          if (c.limited) Bound(block, static_cast<int>(p), c.lower, c.upper);
        }
      }
    if (problem_->HasParameterBlock(data_.Scales()))
      for (int s = 0; s < data_.model->num_scales(); ++s) Bound(data_.Scales(), s, min_scale, max_scale);
  }

  // Coordinates and scale groups that keep their starting values
  // (methods/observability.h): the entries of every control point of their
  // group, the entries of the scales block. Call after SetBounds.
  void Hold(const std::vector<int>& coordinates, const std::vector<int>& scales) {
    for (size_t g = 0; g < data_.groups.size(); ++g) {
      std::vector<int> entries;
      for (size_t p = 0; p < data_.groups[g].size(); ++p)
        if (std::find(coordinates.begin(), coordinates.end(), data_.groups[g][p]) !=
            coordinates.end())
          entries.push_back(static_cast<int>(p));
      for (int k = 0; k < data_.num_control_points; ++k) {
        double* block = data_.ControlPoint(static_cast<int>(g), k);
        if (problem_->HasParameterBlock(block)) HoldEntries(block, entries);
      }
    }
    if (problem_->HasParameterBlock(data_.Scales())) HoldEntries(data_.Scales(), scales);
  }

  // The active set of SolveWithBounds on (the bounded entries on a bound
  // that the gradient pushes against are held) or off (only Hold's entries).
  void SetActiveSet(bool on) {
    for (auto& [block, mask] : masks_) mask.active_set = on;
  }

  // Marks the bounded entries on a bound whose gradient (`gradient(block, i)`)
  // points out of the box: moving into it would raise the cost to first
  // order, so they are held. Returns how many marks changed.
  template <typename Gradient>
  int UpdatePushed(const Gradient& gradient) {
    int changed = 0;
    for (auto& [block, mask] : masks_)
      for (size_t i = 0; i < mask.held.size(); ++i) {
        if (mask.held[i]) continue;
        const double x = block[i];
        const double g = gradient(block, static_cast<int>(i));
        const char pushed = (x <= mask.lower[i] && g > 0) || (x >= mask.upper[i] && g < 0);
        changed += pushed != mask.pushed[i];
        mask.pushed[i] = pushed;
      }
    return changed;
  }

  // UpdatePushed with the exact gradient at the current values (a Ceres
  // evaluation: not during a solve).
  int UpdatePushedFromEvaluation() {
    const Eigen::VectorXd gradient = Gradient();
    const std::map<const double*, int> start = BlockStarts();
    return UpdatePushed([&](const double* block, int i) { return gradient[start.at(block) + i]; });
  }

  // UpdatePushed with the gradient at the last Jacobian evaluation, from the
  // marker gradients the residual blocks kept (during a solve, after a step:
  // Ceres has evaluated the Jacobian at the new point).
  int UpdatePushedFromLastJacobian() {
    std::map<const double*, std::vector<double>> gradient;
    for (const auto& [block, mask] : masks_) gradient[block].assign(mask.held.size(), 0.0);
    const int G = data_.model->num_scales();
    for (const ReprojectionBlock* r : reprojection_blocks_) {
      const KinematicsResult& kin = data_.kinematics[r->frame()];
      const Eigen::Vector3d& dm = r->marker_gradient();
      const int m = r->marker();
      const SplineBasis& b = data_.basis[r->frame()];
      for (int g : r->groups())
        for (int k = 0; k < 4; ++k) {
          const auto it = gradient.find(data_.ControlPoint(g, b.first + k));
          if (it == gradient.end()) continue;
          const std::vector<int>& group = data_.groups[g];
          for (size_t p = 0; p < group.size(); ++p)
            it->second[p] += b.weights[k] * kin.dmarkers_dcoordinates.block<3, 1>(3 * m, group[p]).dot(dm);
        }
      const auto it = gradient.find(data_.Scales());
      if (it != gradient.end())
        for (int s = 0; s < G; ++s)
          it->second[s] += kin.dmarkers_dscales.block<3, 1>(3 * m, s).dot(dm);
    }
    return UpdatePushed([&](const double* block, int i) { return gradient.at(block)[i]; });
  }

  // Entries held on a bound at the current values (not Hold's).
  int NumHeldOnBounds() const {
    int n = 0;
    for (const auto& [block, mask] : masks_)
      for (size_t i = 0; i < mask.held.size(); ++i)
        n += !mask.held[i] && mask.Holds(static_cast<int>(i), block[i]);
    return n;
  }

  void SetValues(const SplineControlPoints& control, const Eigen::VectorXd& scales,
                 const MarkerPoints& offsets) {
    for (size_t g = 0; g < data_.groups.size(); ++g)
      for (int k = 0; k < data_.num_control_points; ++k)
        for (size_t p = 0; p < data_.groups[g].size(); ++p)
          data_.ControlPoint(static_cast<int>(g), k)[p] = control(k, data_.groups[g][p]);
    for (int s = 0; s < scales.size(); ++s) data_.Scales()[s] = scales[s];
    for (int m = 0; m < offsets.rows(); ++m)
      for (int k = 0; k < 3; ++k) data_.Offset(m)[k] = offsets(m, k);
  }

  SplineControlPoints Control() const {
    SplineControlPoints control(data_.num_control_points, data_.model->num_coordinates());
    for (size_t g = 0; g < data_.groups.size(); ++g)
      for (int k = 0; k < data_.num_control_points; ++k)
        for (size_t p = 0; p < data_.groups[g].size(); ++p)
          control(k, data_.groups[g][p]) =
              data_.params[data_.group_offset[g] + k * data_.groups[g].size() + p];
    return control;
  }
  Eigen::VectorXd Scales() const {
    return Eigen::Map<const Eigen::VectorXd>(data_.params.data() + data_.scales_offset,
                                             data_.model->num_scales());
  }
  MarkerPoints Offsets() const {
    return Eigen::Map<const MarkerPoints>(data_.params.data() + data_.offsets_offset,
                                          data_.model->num_markers(), 3);
  }

  // Parameters of the blocks in the problem, in layout order.
  Eigen::VectorXd Parameters() const {
    std::vector<double> v;
    for (size_t b = 0; b < blocks_.size(); ++b)
      for (int i = 0; i < problem_->ParameterBlockSize(blocks_[b]); ++i) v.push_back(blocks_[b][i]);
    return Eigen::Map<const Eigen::VectorXd>(v.data(), v.size());
  }
  void SetParameters(const Eigen::VectorXd& values) {
    int i = 0;
    for (double* block : blocks_)
      for (int k = 0; k < problem_->ParameterBlockSize(block); ++k) {
        HB_CHECK(i < values.size(), "parameter vector too short");
        block[k] = values[i++];
      }
    HB_CHECK(i == values.size(), "parameter vector too long");
  }

  ceres::Problem& problem() { return *problem_; }
  const std::vector<double*>& blocks() const { return blocks_; }
  SharedData& data() { return data_; }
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

  // The block's mask, created with its MaskedManifold on first use.
  BlockMask& Mask(double* block) {
    auto it = masks_.find(block);
    if (it != masks_.end()) return it->second;
    const int size = problem_->ParameterBlockSize(block);
    BlockMask& mask = masks_[block];
    const double inf = std::numeric_limits<double>::infinity();
    mask.lower.assign(size, -inf);
    mask.upper.assign(size, inf);
    mask.held.assign(size, 0);
    mask.pushed.assign(size, 0);
    problem_->SetManifold(block, new MaskedManifold(&mask));
    return mask;
  }

  void Bound(double* block, int index, double lower, double upper) {
    problem_->SetParameterLowerBound(block, index, lower);
    problem_->SetParameterUpperBound(block, index, upper);
    BlockMask& mask = Mask(block);
    mask.lower[index] = lower;
    mask.upper[index] = upper;
  }

  // Held for good: the block constant when every entry is.
  void HoldEntries(double* block, const std::vector<int>& entries) {
    if (entries.empty()) return;
    const int size = problem_->ParameterBlockSize(block);
    if (static_cast<int>(entries.size()) >= size) {
      problem_->SetParameterBlockConstant(block);
      return;
    }
    BlockMask& mask = Mask(block);
    for (int i : entries) mask.held.at(i) = 1;
  }

  // Start of each block in the layout of Parameters().
  std::map<const double*, int> BlockStarts() const {
    std::map<const double*, int> start;
    int i = 0;
    for (double* block : blocks_) {
      start[block] = i;
      i += problem_->ParameterBlockSize(block);
    }
    return start;
  }

  // d cost / d parameters at the current values, every entry of the blocks
  // that are not constant (nothing held for the evaluation).
  Eigen::VectorXd Gradient() {
    for (auto& [block, mask] : masks_) mask.lifted = true;
    ceres::Problem::EvaluateOptions eval;
    eval.parameter_blocks = blocks_;
    eval.num_threads = 1;
    std::vector<double> gradient;
    double cost = 0;
    const bool ok = problem_->Evaluate(eval, &cost, nullptr, &gradient, nullptr);
    for (auto& [block, mask] : masks_) mask.lifted = false;
    if (!ok) HB_THROW("end_to_end (bspline): the gradient at the bounds could not be evaluated");
    return Eigen::Map<const Eigen::VectorXd>(gradient.data(), gradient.size());
  }
};

}  // namespace

double EstimateBSplineProblemBytes(const Observations2D& observations, const KinematicModel& model,
                                   const ReprojectionObjectiveOptions& objective) {
  const std::vector<int> marker = MarkerIndexForKeypoints(model, observations.keypoints());
  int64_t blocks = 0;
  for (int t = 0; t < observations.num_frames(); ++t)
    for (int j = 0; j < observations.num_keypoints(); ++j) {
      if (marker[j] < 0) continue;
      for (int c = 0; c < observations.num_cameras(); ++c)
        if (UsesDetection(observations.at(t, c, j), objective)) {
          ++blocks;
          break;
        }
    }
  return static_cast<double>(blocks) * kBSplineBytesPerBlock;
}

void CheckBSplineProblemSize(const Observations2D& observations, const KinematicModel& model,
                             const ReprojectionObjectiveOptions& objective,
                             const BSplineTrajectoryOptions& options) {
  const int T = observations.num_frames();
  double gb = EstimateBSplineProblemBytes(observations, model, objective) / 1e9;
  // Windows: a window's share of the trial's blocks at the trial's mean
  // density (a window spans window_frames / knot spacing + 3 control points:
  // about window_frames + 3 knot spacings of frames).
  const bool windowed = options.window_frames > 0 && T > options.window_frames;
  if (windowed) gb *= std::min(1.0, (options.window_frames + 3 * options.knot_spacing_frames) / T);
  if (gb > options.max_memory_gb)
    HB_THROW("end_to_end (bspline): ", windowed ? "a window of the trial's " : "the trial's ", T,
             " frames would make a problem of about ", gb, " GB (", kBSplineBytesPerBlock / 1e3,
             " kB per (frame, keypoint) block), more than max_memory_gb = ", options.max_memory_gb,
             ". Fit it in windows (end_to_end's window_frames, e.g. 9000 = 5 min at 30 fps), fit "
             "shorter trials, or raise max_memory_gb if the machine has the memory");
}

void CheckTrajectoryFitInput(const Observations2D& observations, const Rig& rig) {
  if (rig.size() < 2)
    HB_THROW("end_to_end: needs at least 2 cameras, the rig has ", rig.size());
  if (observations.num_cameras() != static_cast<int>(rig.size()))
    HB_THROW("end_to_end: the observations have ", observations.num_cameras(),
             " cameras, the rig has ", rig.size());
  observations.Validate("end_to_end observations");
}

const OptionFields<BSplineTrajectoryOptions>& BSplineTrajectoryOptions::Fields() {
  using O = BSplineTrajectoryOptions;
  static const auto* f =
      &(*new OptionFields<O>("BSplineTrajectoryOptions"))
           .Add("knot_spacing_frames", &O::knot_spacing_frames, "frames",
                "knot spacing in mean frame intervals", Rule::Positive())
           .Add("max_iterations", &O::max_iterations, "", "Levenberg-Marquardt iteration limit",
                Rule::AtLeast(1))
           .Add("max_bound_solves", &O::max_bound_solves, "",
                "most Levenberg-Marquardt solves of the active set of the joint limits and scale "
                "bounds (0 = one solve with Ceres's clipped steps)",
                Rule::NonNegative())
           .Add("function_tolerance", &O::function_tolerance, "",
                "stop when the relative cost decrease is below this", Rule::Positive())
           .Add("parameter_tolerance", &O::parameter_tolerance, "",
                "stop when the relative step size is below this", Rule::Positive())
           .Add("gradient_tolerance", &O::gradient_tolerance, "",
                "stop when the max-norm of the projected gradient is below this",
                Rule::Positive())
           .Add("compress_residuals", &O::compress_residuals, "",
                "compress each (frame, keypoint) block's rows to 4 (exact for the "
                "Gauss-Newton model)")
           .Add("init_smoothing", &O::init_smoothing, "",
                "second-difference smoothing of the initial control-point fit",
                Rule::NonNegative())
           .Add("linear_solver", &O::linear_solver, "", "linear solver of the LM steps",
                Rule::OneOf({"sparse_normal_cholesky", "sparse_schur"}))
           .Add("sparse_library", &O::sparse_library, "",
                "sparse Cholesky library, eigen_sparse (single-threaded) or suite_sparse",
                Rule::OneOf({"eigen_sparse", "suite_sparse"}))
           .Add("min_scale", &O::min_scale, "", "lower bound of every scale", Rule::Positive())
           .Add("max_scale", &O::max_scale, "", "upper bound of every scale", Rule::Positive())
           .Add("window_frames", &O::window_frames, "frames",
                "0: fit the whole trial in one problem; > 0: a longer trial is fitted in "
                "consecutive windows of this many frames (the subject fitted in the first)",
                Rule::NonNegative())
           .Add("window_overlap_frames", &O::window_overlap_frames, "frames",
                "frames a window refits of the previous one (with window_frames)",
                Rule::NonNegative())
           .Add("max_memory_gb", &O::max_memory_gb, "GB",
                "largest problem the fit builds (estimated from its blocks); a longer trial is "
                "an error",
                Rule::Positive())
           .Add("num_threads", &O::num_threads, "",
                "solver threads; 1 = bit-reproducible, > 1 is faster but not",
                Rule::AtLeast(1));
  return *f;
}

void BSplineTrajectoryOptions::Check() const {
  Fields().Check(*this);
  if (window_frames > 0 && !(window_frames >= window_overlap_frames + 2 * knot_spacing_frames))
    HB_THROW("BSplineTrajectoryOptions::window_frames = ", window_frames, ", window_overlap_frames = ",
             window_overlap_frames, ", knot_spacing_frames = ", knot_spacing_frames,
             ". Violated constraint: window_frames >= window_overlap_frames + 2 x knot_spacing_frames");
  if (!(min_scale < max_scale))
    HB_THROW("BSplineTrajectoryOptions::min_scale = ", min_scale, ", max_scale = ", max_scale,
             ". Violated constraint: min_scale < max_scale");
}

UniformCubicBSpline TrialSpline(const std::vector<double>& timestamps_s, double knot_spacing_frames) {
  const int T = static_cast<int>(timestamps_s.size());
  if (T < kMinFramesForSpline)
    HB_THROW("end_to_end (bspline): the trial has ", T, " frames; the cubic B-spline needs at least ",
             kMinFramesForSpline);
  const double dt = (timestamps_s.back() - timestamps_s.front()) / (T - 1);
  if (!(dt > 0)) HB_THROW("end_to_end (bspline): timestamps must increase");
  return UniformCubicBSpline(timestamps_s.front(), timestamps_s.back(), knot_spacing_frames * dt);
}

std::vector<std::vector<int>> CoordinateGroups(const KinematicModel& model) {
  const std::vector<KinematicBody>& bodies = model.bodies();
  std::vector<int> children(bodies.size(), 0);
  for (const KinematicBody& b : bodies)
    if (b.parent >= 0) ++children[b.parent];
  // Chain id per body: a body continues its parent's chain when it is the
  // parent's only child (and the parent is not the world).
  std::vector<int> chain(bodies.size(), -1);
  int num_chains = 0;
  for (size_t b = 1; b < bodies.size(); ++b) {
    const int parent = bodies[b].parent;
    chain[b] = (parent > 0 && children[parent] == 1) ? chain[parent] : num_chains++;
  }
  std::vector<std::vector<int>> by_chain(num_chains);
  for (int i = 0; i < model.num_coordinates(); ++i) {
    const int body = model.joints()[model.coordinates()[i].joint].body;
    by_chain[chain[body]].push_back(i);
  }
  std::vector<std::vector<int>> groups;
  for (std::vector<int>& g : by_chain)
    if (!g.empty()) groups.push_back(std::move(g));
  std::sort(groups.begin(), groups.end(),
            [](const std::vector<int>& a, const std::vector<int>& b) { return a[0] < b[0]; });
  return groups;
}

namespace {

// The initial fit's sizes match the model and the observations, and its
// scales and offsets are finite.
void CheckInitialFit(const ModelFit& init, const KinematicModel& model, int T) {
  const int Q = model.num_coordinates();
  if (init.coordinates.rows() != T || init.coordinates.cols() != Q ||
      static_cast<int>(init.frame_status.size()) != T || init.scales.size() != model.num_scales() ||
      init.offsets.rows() != model.num_markers())
    HB_THROW("end_to_end (bspline): the initial fit has ", init.coordinates.rows(), " x ",
             init.coordinates.cols(), " coordinates, ", init.frame_status.size(), " statuses, ",
             init.scales.size(), " scales and ", init.offsets.rows(), " offsets; expected ", T,
             " x ", Q, ", ", T, ", ", model.num_scales(), " and ", model.num_markers());
  if (!init.scales.allFinite() || !init.offsets.allFinite())
    HB_THROW("end_to_end (bspline): the initial fit's scales or offsets are not finite");
}

// The initial coordinates with their unusable rows (kFailed or not finite)
// filled linearly between usable neighbours, held constant before the first
// and after the last, so that the spline does not extrapolate the initial
// trajectory over them. Throws hb::Error when no row is usable.
CoordinateTrajectory FillUnusableRows(const ModelFit& init) {
  const int T = static_cast<int>(init.frame_status.size());
  std::vector<bool> use(T);
  int usable = 0;
  for (int t = 0; t < T; ++t) {
    use[t] = init.frame_status[t] != PointStatus::kFailed && init.coordinates.row(t).allFinite();
    usable += use[t];
  }
  if (usable == 0) HB_THROW("end_to_end (bspline): the initial fit has no usable frame");
  CoordinateTrajectory filled = init.coordinates;
  int previous = -1;
  for (int t = 0; t <= T; ++t) {
    if (t < T && !use[t]) continue;
    for (int g = previous + 1; g < t; ++g) {
      if (previous < 0) {
        filled.row(g) = init.coordinates.row(t);
      } else if (t == T) {
        filled.row(g) = init.coordinates.row(previous);
      } else {
        const double a = static_cast<double>(g - previous) / (t - previous);
        filled.row(g) = (1 - a) * init.coordinates.row(previous) + a * init.coordinates.row(t);
      }
    }
    previous = t;
  }
  return filled;
}

// Initial control points: least squares on the usable initial frames,
// clamped to the limits (then the whole curve is inside them).
SplineControlPoints InitialControlPoints(const Observations2D& observations,
                                         const KinematicModel& model, const ModelFit& init,
                                         const UniformCubicBSpline& spline,
                                         const BSplineTrajectoryOptions& options) {
  const int T = observations.num_frames();
  SplineControlPoints control = spline.Fit(observations.timestamps_s(), FillUnusableRows(init),
                                           std::vector<bool>(T, true), options.init_smoothing);
  for (int i = 0; i < model.num_coordinates(); ++i) {
    const Coordinate& c = model.coordinates()[i];
    if (c.limited) control.col(i) = control.col(i).cwiseMax(c.lower).cwiseMin(c.upper);
  }
  return control;
}

// Levenberg-Marquardt as the options say; sparse_schur eliminates the marker
// offsets first.
ceres::Solver::Options SolverOptions(const BSplineTrajectoryOptions& options,
                                     BSplineProblem* problem) {
  ceres::Solver::Options solver;
  solver.minimizer_type = ceres::TRUST_REGION;
  solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver.linear_solver_type = options.linear_solver == "sparse_schur" ? ceres::SPARSE_SCHUR
                                                                      : ceres::SPARSE_NORMAL_CHOLESKY;
  solver.sparse_linear_algebra_library_type =
      options.sparse_library == "suite_sparse" ? ceres::SUITE_SPARSE : ceres::EIGEN_SPARSE;
  if (options.linear_solver == "sparse_schur") {
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (double* block : problem->blocks())
      ordering->AddElementToGroup(block, block >= problem->data().Offset(0) ? 0 : 1);
    solver.linear_solver_ordering = ordering;
  }
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = options.function_tolerance;
  solver.parameter_tolerance = options.parameter_tolerance;
  solver.gradient_tolerance = options.gradient_tolerance;
  solver.num_threads = options.num_threads;
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
  solver.minimizer_progress_to_stdout = false;
  return solver;
}

// What SolveWithBounds did.
struct BoundedSolve {
  ceres::Solver::Summary last;  // the last solve's summary
  int iterations = 0;           // over all solves
  double initial_cost = 0;      // before the first solve
  int solves = 0;
  int bounds_held = 0;          // entries held on their bound at the end
  bool active_set_stable = false;
  bool converged() const { return active_set_stable && last.termination_type == ceres::CONVERGENCE; }
};

// The solution of one problem, or of the windows together.
struct SolvedParameters {
  SplineControlPoints control;
  Eigen::VectorXd scales;
  MarkerPoints offsets;
  std::vector<bool> frame_has_data;
  int64_t num_detections = 0;
  int iterations = 0;
  int solves = 0;
  int bounds_held = 0;
  int windows = 1;
  int windows_not_converged = 0;
  bool usable = true;
  double initial_cost = 0, final_cost = 0;
  std::string ceres_report;  // the last solve's
};

// After every accepted step: the active set at the new point
// (BSplineProblem::UpdatePushedFromLastJacobian). Ceres computed that point's
// Jacobian before this callback, so an entry that changes sides is held or
// freed from the next step on.
class ActiveSetUpdate : public ceres::IterationCallback {
 public:
  explicit ActiveSetUpdate(BSplineProblem* problem) : problem_(problem) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (summary.step_is_successful) problem_->UpdatePushedFromLastJacobian();
    return ceres::SOLVER_CONTINUE;
  }

 private:
  BSplineProblem* problem_;
};

// Levenberg-Marquardt with the joint limits and scale bounds handled by an
// active set (a projected Newton method): the entries on a bound that the
// gradient pushes against are held there (MaskedManifold), updated after
// every accepted step. At a converged solve the set is checked with the exact
// gradient; when it changes, a new solve goes on from there. Done
// (converged) when a solve converges and the set holds -- a first-order
// optimum of the bounded problem -- or when a solve after the first lowers
// the cost by less than the function tolerance; not converged when the
// solves (options.max_bound_solves) or the iterations (options.max_iterations,
// over all solves) run out first.
BoundedSolve SolveWithBounds(const BSplineTrajectoryOptions& options, BSplineProblem* problem,
                             ProgressSink* progress_sink, const std::string& stage) {
  BoundedSolve out;
  if (options.max_bound_solves == 0) {
    // One solve with Ceres's clipped steps.
    problem->SetActiveSet(false);
    ceres::Solver::Options solver = SolverOptions(options, problem);
    SolverProgress progress(progress_sink, stage, options.max_iterations);
    progress.AddTo(&solver);
    ceres::Solve(solver, &problem->problem(), &out.last);
    out.initial_cost = out.last.initial_cost;
    out.iterations = static_cast<int>(out.last.iterations.size()) - 1;
    out.active_set_stable = true;
    out.solves = 1;
    return out;
  }
  problem->SetActiveSet(true);
  problem->UpdatePushedFromEvaluation();
  ActiveSetUpdate update(problem);
  for (out.solves = 1; out.solves <= options.max_bound_solves; ++out.solves) {
    ceres::Solver::Options solver = SolverOptions(options, problem);
    solver.max_num_iterations = std::max(1, options.max_iterations - out.iterations);
    solver.callbacks.push_back(&update);
    // The callback reads the parameters: Ceres keeps them current.
    solver.update_state_every_iteration = true;
    SolverProgress progress(progress_sink, stage, solver.max_num_iterations);
    progress.AddTo(&solver);
    ceres::Solve(solver, &problem->problem(), &out.last);
    if (out.solves == 1) out.initial_cost = out.last.initial_cost;
    out.iterations += static_cast<int>(out.last.iterations.size()) - 1;
    if (!out.last.IsSolutionUsable() || out.last.termination_type != ceres::CONVERGENCE) break;
    // The set at the solution, from the exact gradient.
    const int changed = problem->UpdatePushedFromEvaluation();
    // Converged: a solve from the previous solution (a fresh trust region,
    // the set updated) that changed the cost by less than Ceres's function
    // tolerance. Ceres's own test can stop a solve early after a step the
    // bounds clipped (a small decrease), so one solve is not enough.
    const bool negligible = out.solves > 1 && out.last.initial_cost - out.last.final_cost <=
                                                  options.function_tolerance * out.last.initial_cost;
    out.active_set_stable = negligible && changed == 0;
    if (out.active_set_stable || out.iterations >= options.max_iterations) break;
  }
  out.solves = std::min(out.solves, options.max_bound_solves);
  out.bounds_held = problem->NumHeldOnBounds();
  return out;
}

// The solved problem as a fit: the spline evaluated at every frame (kValid
// where the frame had data, kInterpolated where it had none; every frame
// kFailed and NaN when the solution is unusable) and the summary (seconds
// not set).
ModelFit SolvedFit(const Observations2D& observations, const ModelFit& init,
                   const UniformCubicBSpline& spline, const KinematicModel& model,
                   const SolvedParameters& solved) {
  const int T = observations.num_frames();
  ModelFit fit;
  fit.scales = solved.scales;
  fit.offsets = solved.offsets;
  fit.coordinates = spline.EvaluateAll(solved.control, observations.timestamps_s());
  // Inside the limits, as the control points are (convex hull property); the
  // clamp removes the rounding of the weights' sum.
  for (int i = 0; i < fit.coordinates.cols(); ++i) {
    const Coordinate& c = model.coordinates()[i];
    if (c.limited) fit.coordinates.col(i) = fit.coordinates.col(i).cwiseMax(c.lower).cwiseMin(c.upper);
  }
  fit.frame_status.resize(T);
  int valid = 0;
  const bool usable_solution = solved.usable && fit.coordinates.allFinite() &&
                               fit.scales.allFinite() && fit.offsets.allFinite();
  for (int t = 0; t < T; ++t) {
    if (!usable_solution) {
      fit.frame_status[t] = PointStatus::kFailed;
      fit.coordinates.row(t).setConstant(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    fit.frame_status[t] = solved.frame_has_data[t] ? PointStatus::kValid : PointStatus::kInterpolated;
    valid += solved.frame_has_data[t];
  }
  fit.summary.iterations = solved.iterations;
  fit.summary.initial_cost = solved.initial_cost;
  fit.summary.final_cost = solved.final_cost;
  fit.summary.converged = solved.windows_not_converged == 0;
  fit.summary.solves = 1;
  fit.summary.solves_not_converged = fit.summary.converged ? 0 : 1;
  fit.frame_converged.assign(T, usable_solution && fit.summary.converged ? 1 : 0);
  fit.observability = init.observability;
  const std::string windows =
      solved.windows == 1 ? std::string()
                          : StrCat("; ", solved.windows, " windows (", solved.windows_not_converged,
                                   " not converged), the subject fitted in the first");
  fit.summary.message =
      StrCat("bspline: ", spline.num_control_points(), " control points x ", fit.coordinates.cols(),
             " coordinates, ", solved.num_detections, " (frame, keypoint) blocks; ", valid,
             " valid and ", T - valid, " interpolated frames",
             usable_solution ? "" : " (solution unusable: every frame failed)", windows, "; ",
             solved.solves, " solve(s), ", solved.bounds_held, " bounded entries held on their bound",
             solved.windows_not_converged == 0 ? "" : " (not converged)", "; ceres (last solve): ",
             solved.ceres_report);
  return fit;
}

// Builds and solves the problem of one window (the whole trial by default)
// from the current values, and writes its solution back into `solved`.
void SolveWindow(const Observations2D& observations, const Rig& rig, const KinematicModel& model,
                 const UniformCubicBSpline& spline, const ReprojectionObjectiveOptions& objective,
                 const BSplineTrajectoryOptions& options, const std::vector<int>& held,
                 const std::vector<int>& held_scales, const SplineWindow& window,
                 ProgressSink* progress, const std::string& stage, SolvedParameters* solved) {
  BSplineProblem problem(observations, rig, model, spline, objective, options.compress_residuals,
                         options.num_threads, window);
  if (problem.num_detections() == 0) return;
  problem.SetValues(solved->control, solved->scales, solved->offsets);
  problem.SetBounds(options.min_scale, options.max_scale);
  problem.Hold(held, held_scales);
  problem.HoldWindow();
  const BoundedSolve solve = SolveWithBounds(options, &problem, progress, stage);
  const SplineControlPoints control = problem.Control();
  const int first = window.hold_start ? window.begin + 3 : window.begin;
  const int end = std::min(window.end, spline.num_control_points());
  if (end > first) solved->control.middleRows(first, end - first) = control.middleRows(first, end - first);
  if (!window.hold_subject) {
    solved->scales = problem.Scales();
    solved->offsets = problem.Offsets();
  }
  for (size_t t = 0; t < problem.frame_has_data().size(); ++t)
    if (problem.frame_has_data()[t]) solved->frame_has_data[t] = true;
  solved->num_detections += problem.num_detections();
  solved->iterations += solve.iterations;
  solved->solves += solve.solves;
  solved->bounds_held += solve.bounds_held;
  solved->windows_not_converged += solve.converged() ? 0 : 1;
  solved->usable = solved->usable && solve.last.IsSolutionUsable();
  solved->initial_cost += solve.initial_cost;
  solved->final_cost += solve.last.final_cost;
  solved->ceres_report = solve.last.BriefReport();
}

// The windows of FitBSplineTrajectory (options.window_frames > 0 and a longer
// trial): consecutive control-point ranges of window_frames / knot spacing
// (+ 3) control points, each starting 3 + window_overlap_frames / knot
// spacing control points before the previous one ends.
std::vector<SplineWindow> Windows(const UniformCubicBSpline& spline, const BSplineTrajectoryOptions& o) {
  const int n = spline.num_control_points();
  const int size = static_cast<int>(std::ceil(o.window_frames / o.knot_spacing_frames)) + 3;
  const int overlap = 3 + static_cast<int>(std::ceil(o.window_overlap_frames / o.knot_spacing_frames));
  std::vector<SplineWindow> windows;
  for (int begin = 0;;) {
    SplineWindow w;
    w.begin = begin;
    w.end = std::min(begin + size, n);
    w.hold_start = !windows.empty();
    w.hold_subject = !windows.empty();
    windows.push_back(w);
    if (w.end >= n) break;
    begin = w.end - overlap;
  }
  return windows;
}

}  // namespace

ModelFit FitBSplineTrajectory(const Observations2D& observations, const Rig& rig,
                              const KinematicModel& model, const ModelFit& init,
                              const ReprojectionObjectiveOptions& objective,
                              const BSplineTrajectoryOptions& options, ProgressSink* progress) {
  const auto start = std::chrono::steady_clock::now();
  CheckObjectiveOptions(objective);
  options.Check();
  CheckTrajectoryFitInput(observations, rig);
  const UniformCubicBSpline spline = TrialSpline(observations.timestamps_s(), options.knot_spacing_frames);
  CheckInitialFit(init, model, observations.num_frames());

  SplineControlPoints control = InitialControlPoints(observations, model, init, spline, options);
  Eigen::VectorXd scales = init.scales.cwiseMax(options.min_scale).cwiseMin(options.max_scale);
  // The parameters the data do not determine stay at their neutral values
  // (the init's gauge, methods/observability.h): a spline whose control
  // points are all v is v everywhere.
  const std::vector<int> held = init.observability.UnobservedCoordinates();
  const std::vector<int> held_scales = init.observability.UnobservedScales();
  const Eigen::VectorXd neutral = model.NeutralCoordinates();
  for (int c : held) control.col(c).setConstant(neutral[c]);
  for (int g : held_scales) scales[g] = 1;

  CheckBSplineProblemSize(observations, model, objective, options);
  SolvedParameters solved;
  solved.control = control;
  solved.scales = scales;
  solved.offsets = init.offsets;
  solved.frame_has_data.assign(observations.num_frames(), false);
  const bool windowed = options.window_frames > 0 && observations.num_frames() > options.window_frames;
  const std::vector<SplineWindow> windows =
      windowed ? Windows(spline, options) : std::vector<SplineWindow>{SplineWindow()};
  solved.windows = static_cast<int>(windows.size());
  for (size_t w = 0; w < windows.size(); ++w) {
    const std::string stage =
        windowed ? StrCat("bspline: LM, window ", w + 1, " of ", windows.size()) : "bspline: LM";
    SolveWindow(observations, rig, model, spline, objective, options, held, held_scales, windows[w],
                progress, stage, &solved);
  }
  if (solved.num_detections == 0)
    HB_THROW("end_to_end (bspline): no usable detection of a keypoint with a model marker (",
             observations.num_frames(), " frames, ", observations.num_cameras(), " cameras)");
  ModelFit fit = SolvedFit(observations, init, spline, model, solved);
  if (windowed) {
    // The costs of the whole trial's objective (the windows' costs overlap).
    ModelFit initial = fit;
    initial.coordinates = spline.EvaluateAll(control, observations.timestamps_s());
    initial.scales = scales;
    initial.offsets = init.offsets;
    initial.frame_status.assign(observations.num_frames(), PointStatus::kValid);
    fit.summary.initial_cost =
        EvaluateReprojectionObjective(observations, rig, model, initial, objective).total;
    if (fit.coordinates.allFinite())
      fit.summary.final_cost = EvaluateReprojectionObjective(observations, rig, model, fit, objective).total;
  }
  fit.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return fit;
}

BSplineProblemEvaluation EvaluateBSplineProblem(
    const Observations2D& observations, const Rig& rig, const KinematicModel& model,
    const UniformCubicBSpline& spline, const SplineControlPoints& control,
    const Eigen::VectorXd& scales, const MarkerPoints& offsets,
    const ReprojectionObjectiveOptions& objective, bool compress_residuals,
    Eigen::VectorXd* parameters, const Eigen::VectorXd* set_parameters) {
  CheckObjectiveOptions(objective);
  CheckTrajectoryFitInput(observations, rig);
  if (control.rows() != spline.num_control_points() || control.cols() != model.num_coordinates() ||
      scales.size() != model.num_scales() || offsets.rows() != model.num_markers())
    HB_THROW("EvaluateBSplineProblem: parameter sizes do not match the spline and the model");
  BSplineProblem problem(observations, rig, model, spline, objective, compress_residuals, 1);
  problem.SetValues(control, scales, offsets);
  if (set_parameters) problem.SetParameters(*set_parameters);
  if (parameters) *parameters = problem.Parameters();

  ceres::Problem::EvaluateOptions eval;
  eval.parameter_blocks = problem.blocks();
  eval.apply_loss_function = true;
  eval.num_threads = 1;
  double cost = 0;
  std::vector<double> residuals, gradient;
  ceres::CRSMatrix jacobian;
  if (!problem.problem().Evaluate(eval, &cost, &residuals, &gradient, &jacobian))
    HB_THROW("EvaluateBSplineProblem: evaluation failed");
  BSplineProblemEvaluation out;
  out.cost = cost;
  out.residuals = Eigen::Map<const Eigen::VectorXd>(residuals.data(), residuals.size());
  out.gradient = Eigen::Map<const Eigen::VectorXd>(gradient.data(), gradient.size());
  out.num_parameters = static_cast<int>(gradient.size());
  out.jacobian = Eigen::MatrixXd::Zero(jacobian.num_rows, jacobian.num_cols);
  for (int r = 0; r < jacobian.num_rows; ++r)
    for (int i = jacobian.rows[r]; i < jacobian.rows[r + 1]; ++i)
      out.jacobian(r, jacobian.cols[i]) = jacobian.values[i];
  return out;
}

}  // namespace hb
