#include "methods/bspline_problem.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <thread>

#include "core/error.h"
#include "methods/bspline_trajectory.h"
#include "methods/model_fit.h"

namespace hb {
namespace bspline_internal {

// One detection of a (frame, keypoint) residual block.
struct View {
  int camera;
  double u, v, confidence;
};

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The detections of keypoint j at frame t that the objective uses, one per
// camera that has one (UsesDetection): a residual block's views.
void UsedViews(const Observations2D& observations, int t, int j,
               const ReprojectionObjectiveOptions& objective, std::vector<View>* views) {
  views->clear();
  for (int c = 0; c < observations.num_cameras(); ++c) {
    const Detection2D& det = observations.at(t, c, j);
    if (UsesDetection(det, objective)) views->push_back({c, det.u, det.v, det.confidence});
  }
}

}  // namespace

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

namespace {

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
    for (int i = 0; i < Size(); ++i)
      x_plus_delta[i] = mask_->Holds(i, x[i]) ? x[i] : x[i] + delta[i];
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

}  // namespace

// Forward kinematics (and its Jacobian when asked) once per active frame at
// the parameters Ceres is about to evaluate (it copies them to user memory
// first), shared by every residual block of the frame.
void KinematicsCache::PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) {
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

int64_t CountBSplineBlocks(const Observations2D& observations, const KinematicModel& model,
                           const ReprojectionObjectiveOptions& objective) {
  const std::vector<int> marker = MarkerIndexForKeypoints(model, observations.keypoints());
  int64_t blocks = 0;
  std::vector<View> views;
  for (int t = 0; t < observations.num_frames(); ++t)
    for (int j = 0; j < observations.num_keypoints(); ++j) {
      if (marker[j] < 0) continue;
      UsedViews(observations, t, j, objective, &views);
      blocks += !views.empty();
    }
  return blocks;
}

BSplineProblem::BSplineProblem(const Observations2D& observations, const Rig& rig,
                               const KinematicModel& model, const UniformCubicBSpline& spline,
                               const ReprojectionObjectiveOptions& objective, bool compress,
                               int num_threads, const SplineWindow& window)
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
      UsedViews(observations, t, j, objective, &views);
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

void BSplineProblem::HoldWindow() {
  if (window_.hold_start)
    for (size_t g = 0; g < data_.groups.size(); ++g)
      for (const ControlRange& r : window_.ranges)
        for (int k = r.begin; k < r.begin + 3 && k < data_.num_control_points; ++k) {
          double* block = data_.ControlPoint(static_cast<int>(g), k);
          if (problem_->HasParameterBlock(block)) problem_->SetParameterBlockConstant(block);
        }
  if (window_.hold_subject)
    for (double* block : blocks_)
      if (block >= data_.Scales()) problem_->SetParameterBlockConstant(block);
}

void BSplineProblem::SetBounds(double min_scale, double max_scale) {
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
    for (int s = 0; s < data_.model->num_scales(); ++s)
      Bound(data_.Scales(), s, min_scale, max_scale);
}

void BSplineProblem::Hold(const std::vector<int>& coordinates, const std::vector<int>& scales) {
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

void BSplineProblem::SetActiveSet(bool on) {
  for (auto& [block, mask] : masks_) mask.active_set = on;
}

template <typename GradientOf>
int BSplineProblem::UpdatePushed(const GradientOf& gradient) {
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

int BSplineProblem::UpdatePushedFromEvaluation() {
  const Eigen::VectorXd gradient = Gradient();
  const std::map<const double*, int> start = BlockStarts();
  return UpdatePushed([&](const double* block, int i) { return gradient[start.at(block) + i]; });
}

int BSplineProblem::UpdatePushedFromLastJacobian() {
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
          it->second[p] +=
              b.weights[k] * kin.dmarkers_dcoordinates.block<3, 1>(3 * m, group[p]).dot(dm);
      }
    const auto it = gradient.find(data_.Scales());
    if (it != gradient.end())
      for (int s = 0; s < G; ++s)
        it->second[s] += kin.dmarkers_dscales.block<3, 1>(3 * m, s).dot(dm);
  }
  return UpdatePushed([&](const double* block, int i) { return gradient.at(block)[i]; });
}

int BSplineProblem::NumHeldOnBounds() const {
  int n = 0;
  for (const auto& [block, mask] : masks_)
    for (size_t i = 0; i < mask.held.size(); ++i)
      n += !mask.held[i] && mask.Holds(static_cast<int>(i), block[i]);
  return n;
}

void BSplineProblem::SetValues(const SplineControlPoints& control, const Eigen::VectorXd& scales,
                               const MarkerPoints& offsets) {
  for (size_t g = 0; g < data_.groups.size(); ++g)
    for (int k = 0; k < data_.num_control_points; ++k)
      for (size_t p = 0; p < data_.groups[g].size(); ++p)
        data_.ControlPoint(static_cast<int>(g), k)[p] = control(k, data_.groups[g][p]);
  for (int s = 0; s < scales.size(); ++s) data_.Scales()[s] = scales[s];
  for (int m = 0; m < offsets.rows(); ++m)
    for (int k = 0; k < 3; ++k) data_.Offset(m)[k] = offsets(m, k);
}

SplineControlPoints BSplineProblem::Control() const {
  SplineControlPoints control(data_.num_control_points, data_.model->num_coordinates());
  for (size_t g = 0; g < data_.groups.size(); ++g)
    for (int k = 0; k < data_.num_control_points; ++k)
      for (size_t p = 0; p < data_.groups[g].size(); ++p)
        control(k, data_.groups[g][p]) =
            data_.params[data_.group_offset[g] + k * data_.groups[g].size() + p];
  return control;
}

Eigen::VectorXd BSplineProblem::Scales() const {
  return Eigen::Map<const Eigen::VectorXd>(data_.params.data() + data_.scales_offset,
                                           data_.model->num_scales());
}

MarkerPoints BSplineProblem::Offsets() const {
  return Eigen::Map<const MarkerPoints>(data_.params.data() + data_.offsets_offset,
                                        data_.model->num_markers(), 3);
}

Eigen::VectorXd BSplineProblem::Parameters() const {
  std::vector<double> v;
  for (size_t b = 0; b < blocks_.size(); ++b)
    for (int i = 0; i < problem_->ParameterBlockSize(blocks_[b]); ++i) v.push_back(blocks_[b][i]);
  return Eigen::Map<const Eigen::VectorXd>(v.data(), v.size());
}

void BSplineProblem::SetParameters(const Eigen::VectorXd& values) {
  int i = 0;
  for (double* block : blocks_)
    for (int k = 0; k < problem_->ParameterBlockSize(block); ++k) {
      HB_CHECK(i < values.size(), "parameter vector too short");
      block[k] = values[i++];
    }
  HB_CHECK(i == values.size(), "parameter vector too long");
}

BlockMask& BSplineProblem::Mask(double* block) {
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

void BSplineProblem::Bound(double* block, int index, double lower, double upper) {
  problem_->SetParameterLowerBound(block, index, lower);
  problem_->SetParameterUpperBound(block, index, upper);
  BlockMask& mask = Mask(block);
  mask.lower[index] = lower;
  mask.upper[index] = upper;
}

void BSplineProblem::HoldEntries(double* block, const std::vector<int>& entries) {
  if (entries.empty()) return;
  const int size = problem_->ParameterBlockSize(block);
  if (static_cast<int>(entries.size()) >= size) {
    problem_->SetParameterBlockConstant(block);
    return;
  }
  BlockMask& mask = Mask(block);
  for (int i : entries) mask.held.at(i) = 1;
}

std::map<const double*, int> BSplineProblem::BlockStarts() const {
  std::map<const double*, int> start;
  int i = 0;
  for (double* block : blocks_) {
    start[block] = i;
    i += problem_->ParameterBlockSize(block);
  }
  return start;
}

Eigen::VectorXd BSplineProblem::Gradient() {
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

}  // namespace bspline_internal
}  // namespace hb
