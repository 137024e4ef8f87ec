#include "methods/inverse_kinematics.h"

#include <ceres/ceres.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "core/error.h"
#include "methods/solver_progress.h"

namespace hb {

void HoldEntries(ceres::Problem* problem, double* block, int size, const std::vector<int>& held) {
  if (held.empty()) return;
  for (int i : held) HB_CHECK(i >= 0 && i < size, "held entry ", i, " of a block of ", size);
  if (static_cast<int>(held.size()) >= size) {
    problem->SetParameterBlockConstant(block);
    return;
  }
  problem->SetManifold(block, new ceres::SubsetManifold(size, held));
}

int MarkerTargets::NumActive() const {
  int n = 0;
  for (Eigen::Index m = 0; m < weights.size(); ++m) n += weights[m] > 0;
  return n;
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void CheckTargets(const KinematicModel& model, const MarkerTargets& targets) {
  HB_CHECK(targets.points.rows() == model.num_markers() &&
               targets.weights.size() == model.num_markers(),
           "MarkerTargets: ", targets.points.rows(), " points and ", targets.weights.size(),
           " weights for ", model.num_markers(), " markers");
}

// Residuals sqrt(w_m) / sigma * (x_m - y_m) of the markers with a target, for
// the parameter blocks [coordinates (Q)] or, with fit_shape,
// [coordinates (Q), scales (G), offsets (3M)]. Analytic Jacobians from
// KinematicModel::Evaluate. Holds working memory: not thread-safe (the
// solves are single-threaded).
class MarkerCost : public ceres::CostFunction {
 public:
  MarkerCost(const KinematicModel& model, const MarkerTargets& targets, double inverse_sigma,
             bool fit_shape, const Eigen::VectorXd& fixed_scales, const MarkerPoints& fixed_offsets)
      : model_(model), fit_shape_(fit_shape), scales_(fixed_scales), offsets_(fixed_offsets) {
    for (int m = 0; m < model.num_markers(); ++m) {
      if (!(targets.weights[m] > 0)) continue;
      active_.push_back(m);
      scale_.push_back(std::sqrt(targets.weights[m]) * inverse_sigma);
      target_.push_back(targets.points.row(m).transpose());
    }
    set_num_residuals(3 * static_cast<int>(active_.size()));
    mutable_parameter_block_sizes()->push_back(model.num_coordinates());
    if (fit_shape_) {
      mutable_parameter_block_sizes()->push_back(model.num_scales());
      mutable_parameter_block_sizes()->push_back(3 * model.num_markers());
    }
    q_.resize(model.num_coordinates());
    if (scales_.size() == 0) scales_ = model.UnitScales();
    if (offsets_.size() == 0) offsets_ = model.ZeroOffsets();
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int Q = model_.num_coordinates();
    const int G = model_.num_scales();
    const int M = model_.num_markers();
    q_ = Eigen::Map<const Eigen::VectorXd>(parameters[0], Q);
    if (fit_shape_) {
      scales_ = Eigen::Map<const Eigen::VectorXd>(parameters[1], G);
      offsets_ = Eigen::Map<const MarkerPoints>(parameters[2], M, 3);
    }
    if (!q_.allFinite() || !scales_.allFinite() || !offsets_.allFinite() ||
        !(scales_.size() == 0 || scales_.minCoeff() > 0))
      return false;
    const bool want_jacobian =
        jacobians && (jacobians[0] || (fit_shape_ && (jacobians[1] || jacobians[2])));
    model_.Evaluate(q_, scales_, offsets_, want_jacobian, &kin_);
    const int K = static_cast<int>(active_.size());
    for (int k = 0; k < K; ++k) {
      const int m = active_[k];
      for (int r = 0; r < 3; ++r)
        residuals[3 * k + r] = scale_[k] * (kin_.markers(m, r) - target_[k][r]);
    }
    if (!want_jacobian) return true;
    if (jacobians[0]) {
      double* J = jacobians[0];
      std::fill(J, J + static_cast<size_t>(3 * K) * Q, 0.0);
      for (int k = 0; k < K; ++k) {
        const int m = active_[k];
        for (int c : model_.markers()[m].coordinates)
          for (int r = 0; r < 3; ++r)
            J[(3 * k + r) * Q + c] = scale_[k] * kin_.dmarkers_dcoordinates(3 * m + r, c);
      }
    }
    if (fit_shape_ && jacobians[1]) {
      double* J = jacobians[1];
      for (int k = 0; k < K; ++k)
        for (int r = 0; r < 3; ++r)
          for (int g = 0; g < G; ++g)
            J[(3 * k + r) * G + g] = scale_[k] * kin_.dmarkers_dscales(3 * active_[k] + r, g);
    }
    if (fit_shape_ && jacobians[2]) {
      double* J = jacobians[2];
      const int cols = 3 * M;
      std::fill(J, J + static_cast<size_t>(3 * K) * cols, 0.0);
      for (int k = 0; k < K; ++k) {
        const int m = active_[k];
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c)
            J[(3 * k + r) * cols + 3 * m + c] = scale_[k] * kin_.dmarker_doffset[m](r, c);
      }
    }
    return true;
  }

 private:
  const KinematicModel& model_;
  const bool fit_shape_;
  std::vector<int> active_;
  std::vector<double> scale_;
  std::vector<Eigen::Vector3d> target_;
  mutable Eigen::VectorXd q_;
  mutable Eigen::VectorXd scales_;
  mutable MarkerPoints offsets_;
  mutable KinematicsResult kin_;
};

// The L2 prior on the offsets: residuals offset / sigma, one per component.
class OffsetPrior : public ceres::CostFunction {
 public:
  OffsetPrior(int size, double inverse_sigma) : inverse_sigma_(inverse_sigma) {
    set_num_residuals(size);
    mutable_parameter_block_sizes()->push_back(size);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int n = num_residuals();
    for (int i = 0; i < n; ++i) residuals[i] = inverse_sigma_ * parameters[0][i];
    if (jacobians && jacobians[0]) {
      std::fill(jacobians[0], jacobians[0] + static_cast<size_t>(n) * n, 0.0);
      for (int i = 0; i < n; ++i) jacobians[0][i * n + i] = inverse_sigma_;
    }
    return true;
  }

 private:
  double inverse_sigma_;
};

void SetCoordinateBounds(const KinematicModel& model, ceres::Problem* problem, double* q) {
  for (int k = 0; k < model.num_coordinates(); ++k) {
    const Coordinate& c = model.coordinates()[k];
    if (!c.limited) continue;
    problem->SetParameterLowerBound(q, k, c.lower);
    problem->SetParameterUpperBound(q, k, c.upper);
  }
}

ceres::Solver::Options SolverOptions(const SolveLimits& limits) {
  ceres::Solver::Options o;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o.max_num_iterations = limits.max_iterations;
  o.function_tolerance = limits.function_tolerance;
  o.parameter_tolerance = limits.parameter_tolerance;
  o.gradient_tolerance = limits.gradient_tolerance;
  o.num_threads = 1;  // bit-identical results (docs/architecture.md s.11)
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  return o;
}

SolveOutcome Outcome(const ceres::Solver::Summary& s, bool finite) {
  SolveOutcome out;
  out.initial_cost = s.initial_cost;
  out.final_cost = s.final_cost;
  out.iterations = s.num_successful_steps + s.num_unsuccessful_steps;
  out.converged = s.termination_type == ceres::CONVERGENCE;
  out.usable = finite && s.termination_type != ceres::FAILURE && std::isfinite(s.final_cost);
  out.message = s.BriefReport();
  return out;
}

}  // namespace

ceres::CostFunction* NewMarkerCost(const KinematicModel& model, const MarkerTargets& targets,
                                   double inverse_sigma, bool fit_shape,
                                   const Eigen::VectorXd& fixed_scales,
                                   const MarkerPoints& fixed_offsets) {
  CheckTargets(model, targets);
  return new MarkerCost(model, targets, inverse_sigma, fit_shape, fixed_scales, fixed_offsets);
}

ceres::CostFunction* NewOffsetPrior(int size, double inverse_sigma) {
  return new OffsetPrior(size, inverse_sigma);
}

Eigen::VectorXd CoordinateLowerBounds(const KinematicModel& model) {
  Eigen::VectorXd b(model.num_coordinates());
  for (int k = 0; k < model.num_coordinates(); ++k) {
    const Coordinate& c = model.coordinates()[k];
    b[k] = c.limited ? c.lower : -kInf;
  }
  return b;
}

Eigen::VectorXd CoordinateUpperBounds(const KinematicModel& model) {
  Eigen::VectorXd b(model.num_coordinates());
  for (int k = 0; k < model.num_coordinates(); ++k) {
    const Coordinate& c = model.coordinates()[k];
    b[k] = c.limited ? c.upper : kInf;
  }
  return b;
}

Eigen::VectorXd ClampToLimits(const KinematicModel& model, const Eigen::VectorXd& coordinates) {
  return coordinates.cwiseMax(CoordinateLowerBounds(model)).cwiseMin(CoordinateUpperBounds(model));
}

std::vector<int> RootCoordinates(const KinematicModel& model) {
  if (model.num_joints() == 0) return {};
  const KinematicJoint& j = model.joints()[0];
  if (j.kind != JointKind::kFree || model.bodies()[j.body].parent != 0 || j.coordinate < 0)
    return {};
  std::vector<int> out(6);
  for (int k = 0; k < 6; ++k) out[k] = j.coordinate + k;
  return out;
}

std::vector<int> RootMarkers(const KinematicModel& model) {
  const std::vector<int> root = RootCoordinates(model);
  if (root.empty()) return {};
  // Structurally a marker at a joint centre "depends" on that joint; its
  // Jacobian column is zero though. Decide from the Jacobian at the neutral
  // pose with unit scales and zero offsets.
  KinematicsResult kin;
  model.Evaluate(model.NeutralCoordinates(), model.UnitScales(), model.ZeroOffsets(), true, &kin);
  std::vector<int> out;
  for (int m = 0; m < model.num_markers(); ++m) {
    bool only_root = true;
    for (int c : model.markers()[m].coordinates) {
      if (std::find(root.begin(), root.end(), c) != root.end()) continue;
      if (kin.dmarkers_dcoordinates.block(3 * m, c, 3, 1).cwiseAbs().maxCoeff() > 1e-12)
        only_root = false;
    }
    if (only_root) out.push_back(m);
  }
  return out;
}

bool AlignRoot(const KinematicModel& model, const Eigen::VectorXd& scales,
               const MarkerPoints& offsets, const MarkerTargets& targets,
               Eigen::VectorXd* coordinates) {
  CheckTargets(model, targets);
  const std::vector<int> root = RootCoordinates(model);
  if (root.empty()) return false;
  std::vector<int> use;
  for (int m : RootMarkers(model))
    if (targets.weights[m] > 0) use.push_back(m);
  if (use.size() < 3) {
    use.clear();
    for (int m = 0; m < model.num_markers(); ++m)
      if (targets.weights[m] > 0) use.push_back(m);
  }
  if (use.size() < 3) return false;
  KinematicsResult kin;
  model.Evaluate(*coordinates, scales, offsets, false, &kin);
  const int root_body = model.joints()[0].body;
  const BodyPose<double>& pose = kin.frames.bodies[root_body];
  const int n = static_cast<int>(use.size());
  Eigen::Matrix3Xd in_body(3, n), in_world(3, n);
  for (int i = 0; i < n; ++i) {
    in_body.col(i) = pose.rotation.transpose() *
                     (kin.markers.row(use[i]).transpose() - pose.position);
    in_world.col(i) = targets.points.row(use[i]).transpose();
  }
  // Collinear (or coincident) points leave a rotation about their line free.
  const Eigen::Matrix3Xd centred = in_body.colwise() - in_body.rowwise().mean();
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues();
  if (!(sv[1] > 1e-6 * std::max(sv[0], 1e-3))) return false;
  const Eigen::Matrix4d world_from_body = Eigen::umeyama(in_body, in_world, false);
  if (!world_from_body.allFinite()) return false;
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(world_from_body.topLeftCorner<3, 3>()));
  const Eigen::Vector3d r = aa.angle() * aa.axis();
  for (int k = 0; k < 3; ++k) {
    (*coordinates)[root[k]] = world_from_body(k, 3);
    (*coordinates)[root[3 + k]] = r[k];
  }
  return true;
}

SolveOutcome SolveIk(const KinematicModel& model, const Eigen::VectorXd& scales,
                     const MarkerPoints& offsets, const MarkerTargets& targets,
                     const SolveLimits& limits, Eigen::VectorXd* coordinates,
                     const std::vector<int>& held) {
  CheckTargets(model, targets);
  HB_CHECK(coordinates->size() == model.num_coordinates(), "SolveIk: ", coordinates->size(),
           " coordinates for ", model.num_coordinates());
  SolveOutcome out;
  if (targets.NumActive() == 0) {
    out.message = "no marker has a target";
    return out;
  }
  Eigen::VectorXd q = ClampToLimits(model, *coordinates);
  ceres::Problem problem;
  problem.AddResidualBlock(new MarkerCost(model, targets, 1.0, false, scales, offsets), nullptr,
                           q.data());
  SetCoordinateBounds(model, &problem, q.data());
  HoldEntries(&problem, q.data(), model.num_coordinates(), held);
  ceres::Solver::Options options = SolverOptions(limits);
  options.linear_solver_type = limits.linear_solver == IkLinearSolver::kDenseQr
                                   ? ceres::DENSE_QR
                                   : ceres::DENSE_NORMAL_CHOLESKY;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  out = Outcome(summary, q.allFinite());
  if (out.usable) *coordinates = q;
  return out;
}

SolveOutcome FitScaling(const KinematicModel& model, const std::vector<MarkerTargets>& targets,
                        const ScalingSettings& settings, Eigen::VectorXd* scales,
                        MarkerPoints* offsets, std::vector<Eigen::VectorXd>* coordinates) {
  HB_CHECK(coordinates->size() == targets.size(), "FitScaling: ", coordinates->size(),
           " poses for ", targets.size(), " frames");
  HB_CHECK(scales->size() == model.num_scales() && offsets->rows() == model.num_markers(),
           "FitScaling: scales or offsets of the wrong size");
  for (const MarkerTargets& t : targets) CheckTargets(model, t);
  SolveOutcome out;
  if (targets.empty()) {
    out.message = "no frame to scale on";
    return out;
  }
  const int M = model.num_markers();
  const int G = model.num_scales();
  // All parameters in one buffer, in the order [q_0 .. q_{F-1}, scales,
  // offsets]: Ceres keeps the blocks of an elimination group in a set ordered
  // by address, so the Schur elimination order (and with it the last bits of
  // every sum) would otherwise depend on where the allocator put each block.
  const int Q = model.num_coordinates();
  const int F = static_cast<int>(targets.size());
  std::vector<double> buffer(static_cast<size_t>(F) * Q + G + 3 * M);
  auto q = [&](int f) { return buffer.data() + static_cast<size_t>(f) * Q; };
  double* s = buffer.data() + static_cast<size_t>(F) * Q;
  double* o = s + G;
  Eigen::Map<Eigen::VectorXd>(s, G) = scales->cwiseMax(settings.min_scale).cwiseMin(settings.max_scale);
  Eigen::Map<Eigen::VectorXd>(o, 3 * M) = Eigen::Map<const Eigen::VectorXd>(offsets->data(), 3 * M);
  std::vector<bool> seen(M, false);
  for (const MarkerTargets& t : targets)
    for (int m = 0; m < M; ++m) seen[m] = seen[m] || t.weights[m] > 0;
  for (int m = 0; m < M; ++m)
    if (!seen[m]) std::fill(o + 3 * m, o + 3 * m + 3, 0.0);

  ceres::Problem problem;
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (int f = 0; f < F; ++f) {
    Eigen::Map<Eigen::VectorXd>(q(f), Q) = ClampToLimits(model, (*coordinates)[f]);
    if (targets[f].NumActive() == 0) continue;
    problem.AddResidualBlock(
        new MarkerCost(model, targets[f], 1.0 / settings.marker_sigma_m, true, {}, {}), nullptr,
        q(f), s, o);
    SetCoordinateBounds(model, &problem, q(f));
    HoldEntries(&problem, q(f), Q, settings.held_coordinates);
    ordering->AddElementToGroup(q(f), 0);
  }
  if (problem.NumResidualBlocks() == 0) {
    delete ordering;
    out.message = "no static frame has a marker target";
    return out;
  }
  problem.AddResidualBlock(new OffsetPrior(3 * M, 1.0 / settings.offset_sigma_m), nullptr, o);
  for (int g = 0; g < G; ++g) {
    problem.SetParameterLowerBound(s, g, settings.min_scale);
    problem.SetParameterUpperBound(s, g, settings.max_scale);
  }
  HoldEntries(&problem, s, G, settings.held_scales);
  ordering->AddElementToGroup(s, 1);
  ordering->AddElementToGroup(o, 1);

  ceres::Solver::Options options = SolverOptions(settings.limits);
  options.linear_solver_type = ceres::DENSE_SCHUR;
  options.linear_solver_ordering.reset(ordering);
  SolverProgress progress(settings.progress, "two_stage: scaling", settings.limits.max_iterations);
  progress.AddTo(&options);
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  bool finite = true;
  for (double v : buffer) finite = finite && std::isfinite(v);
  out = Outcome(summary, finite);
  if (out.usable) {
    *scales = Eigen::Map<const Eigen::VectorXd>(s, G);
    *offsets = Eigen::Map<const MarkerPoints>(o, M, 3);
    for (int f = 0; f < F; ++f)
      if (targets[f].NumActive() > 0) (*coordinates)[f] = Eigen::Map<const Eigen::VectorXd>(q(f), Q);
  }
  return out;
}

}  // namespace hb
