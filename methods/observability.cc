#include "methods/observability.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/angles.h"
#include "core/error.h"
#include "core/median.h"

namespace hb {

const OptionFields<ObservabilityOptions>& ObservabilityOptions::Fields() {
  using O = ObservabilityOptions;
  static const auto* f =
      &(*new OptionFields<O>("ObservabilityOptions"))
           .Add("rank_tolerance", &O::rank_tolerance, "",
                "relative residual below which a Jacobian column lies in the span of the earlier "
                "ones (unobserved)",
                Rule::Range(0, 1, false, false))
           .Add("weak_std_deg", &O::weak_std_deg, "deg",
                "posterior std above which an angular coordinate is weak", Rule::Positive())
           .Add("marker_sigma_m", &O::marker_sigma_m, "m",
                "expected 3D error of an observed marker (scales the reported std)",
                Rule::Positive())
           .Add("offset_sigma_m", &O::offset_sigma_m, "m",
                "prior standard deviation of each marker-offset component", Rule::Positive())
           .Add("smoothing_frames", &O::smoothing_frames, "frames",
                "window of the moving average of the poses the model is linearised at (0 = none)",
                Rule::NonNegative())
           .Add("max_frames", &O::max_frames, "", "frames whose coordinates' std is computed",
                Rule::AtLeast(1));
  return *f;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using CoordinateTrajectoryRows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

std::vector<int> Unobserved(const std::vector<Determinacy>& d) {
  std::vector<int> out;
  for (size_t i = 0; i < d.size(); ++i)
    if (d[i] == Determinacy::kUnobserved) out.push_back(static_cast<int>(i));
  return out;
}

// A few poses inside the limits, fixed (no random numbers: the gauge must be
// the same on every run), away from the limits and from zero so that no
// coincidence of the neutral pose (parallel axes at zero angle) remains.
std::vector<Eigen::VectorXd> GenericPoses(const KinematicModel& model) {
  std::vector<Eigen::VectorXd> poses;
  for (int k = 0; k < 3; ++k) {
    Eigen::VectorXd q = model.NeutralCoordinates();
    for (int i = 0; i < model.num_coordinates(); ++i) {
      const Coordinate& c = model.coordinates()[i];
      // Fractions in [0.1, 0.9), different per coordinate and pose.
      const double f = 0.1 + std::fmod(0.27 + 0.26 * k + 0.161 * i, 0.8);
      if (c.limited) {
        q[i] = c.lower + f * (c.upper - c.lower);
      } else if (c.unit == CoordinateUnit::kRadian) {
        q[i] = q[i] + 0.6 * (f - 0.5) + 0.05;  // a rotation-vector component of up to ~0.3 rad
      }
    }
    poses.push_back(q);
  }
  return poses;
}

// Rows 3m..3m+2 of `full` for the markers with mask[m].
Eigen::MatrixXd ObservedRows(const Eigen::MatrixXd& full, const std::vector<bool>& mask,
                             size_t mask_offset) {
  int rows = 0;
  const int M = static_cast<int>(full.rows() / 3);
  for (int m = 0; m < M; ++m) rows += mask[mask_offset + m] ? 3 : 0;
  Eigen::MatrixXd out(rows, full.cols());
  int r = 0;
  for (int m = 0; m < M; ++m)
    if (mask[mask_offset + m]) {
      out.middleRows(r, 3) = full.middleRows(3 * m, 3);
      r += 3;
    }
  return out;
}

// Greedy column selection (modified Gram-Schmidt, orthogonalised twice): the
// columns of J kept in order.
std::vector<bool> KeptColumns(const Eigen::MatrixXd& J, double tolerance) {
  std::vector<bool> kept(J.cols(), false);
  std::vector<Eigen::VectorXd> basis;
  for (int j = 0; j < J.cols(); ++j) {
    Eigen::VectorXd v = J.col(j);
    const double norm0 = v.norm();
    if (!(norm0 > 0)) continue;
    for (int pass = 0; pass < 2; ++pass)
      for (const Eigen::VectorXd& b : basis) v -= b.dot(v) * b;
    const double norm = v.norm();
    if (norm >= tolerance * norm0) {
      kept[j] = true;
      basis.push_back(v / norm);
    }
  }
  return kept;
}

// Indices with d[i] != kUnobserved.
std::vector<int> Kept(const std::vector<Determinacy>& d) {
  std::vector<int> out;
  for (size_t i = 0; i < d.size(); ++i)
    if (d[i] != Determinacy::kUnobserved) out.push_back(static_cast<int>(i));
  return out;
}

Eigen::MatrixXd Columns(const Eigen::MatrixXd& J, const std::vector<int>& cols) {
  Eigen::MatrixXd out(J.rows(), cols.size());
  for (size_t i = 0; i < cols.size(); ++i) out.col(i) = J.col(cols[i]);
  return out;
}

// The inverse of a symmetric positive definite matrix, or false when it is
// (numerically) singular.
bool InverseSpd(const Eigen::MatrixXd& A, Eigen::MatrixXd* inverse) {
  if (A.rows() == 0) {
    inverse->resize(0, 0);
    return true;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A);
  if (eig.info() != Eigen::Success) return false;
  const Eigen::VectorXd& ev = eig.eigenvalues();
  if (!(ev.minCoeff() > 1e-12 * ev.maxCoeff())) return false;
  *inverse = eig.eigenvectors() * ev.cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
  return true;
}

void Classify(const KinematicModel& model, const std::vector<std::vector<double>>& vifs,
              const std::vector<std::vector<double>>& stds, const std::vector<int>& kept,
              double weak_std_deg, std::vector<Determinacy>* d, std::vector<double>* std_out,
              std::vector<double>* vif_out) {
  for (size_t i = 0; i < kept.size(); ++i) {
    if (vifs[i].empty()) continue;
    std::vector<double> v = vifs[i], s = stds[i];
    (*vif_out)[kept[i]] = Median(v);
    (*std_out)[kept[i]] = Median(s);
    const bool angle = model.coordinates()[kept[i]].unit == CoordinateUnit::kRadian;
    if (angle && RadToDeg((*std_out)[kept[i]]) > weak_std_deg)
      (*d)[kept[i]] = Determinacy::kWeak;
  }
}

// Stages of AnalyzeObservability.

// The gauge with its strengths cleared: only the gauge's unobserved entries
// carry over; weakness is decided by the analysis.
Observability StartFromGauge(const Observability& gauge, const ObservabilityOptions& options) {
  Observability out = gauge;
  out.marker_sigma_m = options.marker_sigma_m;
  for (Determinacy& d : out.coordinates)
    if (d == Determinacy::kWeak) d = Determinacy::kDetermined;
  for (Determinacy& d : out.scales)
    if (d == Determinacy::kWeak) d = Determinacy::kDetermined;
  std::fill(out.coordinate_std.begin(), out.coordinate_std.end(), kNaN);
  std::fill(out.coordinate_vif.begin(), out.coordinate_vif.end(), kNaN);
  std::fill(out.scale_std.begin(), out.scale_std.end(), kNaN);
  std::fill(out.scale_vif.begin(), out.scale_vif.end(), kNaN);
  return out;
}

// The frames with a valid, finite fit, in order; marks in `marker_seen` [M]
// the markers observed in one of them.
std::vector<int> ValidFrames(const CoordinateTrajectoryRows& coordinates,
                             const std::vector<PointStatus>& frame_status,
                             const std::vector<bool>& observed_per_frame, int M,
                             std::vector<bool>* marker_seen) {
  std::vector<int> frames;
  for (int t = 0; t < static_cast<int>(coordinates.rows()); ++t) {
    if (frame_status[t] != PointStatus::kValid || !coordinates.row(t).allFinite()) continue;
    frames.push_back(t);
    for (int m = 0; m < M; ++m)
      if (observed_per_frame[static_cast<size_t>(t) * M + m]) (*marker_seen)[m] = true;
  }
  return frames;
}

// The poses the model is linearised at: the fitted ones averaged over
// +-smoothing_frames/2 valid frames, so that frame-to-frame jitter (detector
// noise, tremor) does not count as motion that tells a still joint from a
// constant offset of the markers distal to it.
CoordinateTrajectoryRows LinearisationPoses(const CoordinateTrajectoryRows& coordinates,
                                            const std::vector<int>& frames, int smoothing_frames) {
  CoordinateTrajectoryRows poses = coordinates;
  const int half = smoothing_frames / 2;
  if (half > 0) {
    for (size_t i = 0; i < frames.size(); ++i) {
      Eigen::VectorXd sum = Eigen::VectorXd::Zero(coordinates.cols());
      int n = 0;
      for (size_t k = i >= static_cast<size_t>(half) ? i - half : 0; k < frames.size() && k <= i + half; ++k) {
        if (std::abs(frames[k] - frames[i]) > half) continue;
        sum += coordinates.row(frames[k]).transpose();
        ++n;
      }
      poses.row(frames[i]) = (sum / n).transpose();
    }
  }
  return poses;
}

// One frame's Jacobian blocks: coordinates (kept ones) and shared
// parameters, rows of the markers seen in the frame, scaled by 1/sigma.
struct FrameJacobians {
  const KinematicModel& model;
  const CoordinateTrajectoryRows& poses;  // linearisation poses
  const Eigen::VectorXd& scales;
  const MarkerPoints& offsets;
  const std::vector<bool>& observed_per_frame;  // [T][M]
  const std::vector<int>& kq;                   // kept coordinates
  const std::vector<int>& ks;                   // kept scale groups
  const std::vector<int>& offset_markers;       // markers whose offsets are shared parameters
  int P;                                        // shared parameters: ks, then 3 per offset marker
  double w;                                     // 1 / marker_sigma_m^2
  KinematicsResult kin;                         // scratch

  void Blocks(int t, Eigen::MatrixXd* Jq, Eigen::MatrixXd* Jp) {
    const int M = model.num_markers();
    model.Evaluate(poses.row(t).transpose(), scales, offsets, JacobianForm::kDense, &kin);
    const size_t row0 = static_cast<size_t>(t) * M;
    *Jq = std::sqrt(w) *
          Columns(ObservedRows(kin.dmarkers_dcoordinates, observed_per_frame, row0), kq);
    const Eigen::MatrixXd Js =
        Columns(ObservedRows(kin.dmarkers_dscales, observed_per_frame, row0), ks);
    Jp->setZero(Jq->rows(), P);
    Jp->leftCols(ks.size()) = std::sqrt(w) * Js;
    int r = 0;
    for (int m = 0; m < M; ++m) {
      if (!observed_per_frame[row0 + m]) continue;
      const int k = static_cast<int>(std::find(offset_markers.begin(), offset_markers.end(), m) -
                                     offset_markers.begin());
      Jp->block(r, ks.size() + 3 * k, 3, 3) = std::sqrt(w) * kin.dmarker_doffset[m];
      r += 3;
    }
  }
};

// Pass 1: the shared parameters' information with every frame's
// coordinates eliminated (Schur complement), plus the offsets' prior; its
// inverse into *Sinv, the diagonal of the data information into
// *shared_alone, the frames whose coordinates are determined into *usable.
// False when no frame (or no usable information) remains.
bool SharedCovariance(FrameJacobians* f, const std::vector<int>& frames, double offset_sigma_m,
                      std::vector<int>* usable, Eigen::MatrixXd* Sinv,
                      Eigen::VectorXd* shared_alone) {
  const int P = f->P;
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(P, P);
  *shared_alone = Eigen::VectorXd::Zero(P);
  for (int p = static_cast<int>(f->ks.size()); p < P; ++p)
    S(p, p) = 1.0 / (offset_sigma_m * offset_sigma_m);
  Eigen::MatrixXd Jq, Jp, Ainv;
  for (int t : frames) {
    f->Blocks(t, &Jq, &Jp);
    if (!InverseSpd(Jq.transpose() * Jq, &Ainv)) continue;
    usable->push_back(t);
    const Eigen::MatrixXd C = Jq.transpose() * Jp;
    S += Jp.transpose() * Jp - C.transpose() * Ainv * C;
    *shared_alone += Jp.colwise().squaredNorm().transpose();
  }
  return !usable->empty() && InverseSpd(0.5 * (S + S.transpose()), Sinv);
}

// Pass 2, on up to max_frames of the usable frames: each frame's
// coordinates' marginal covariance A^-1 + A^-1 C S^-1 C^T A^-1, whose
// diagonal gives per kept coordinate one std and one VIF sample per frame.
void CoordinateCovariances(FrameJacobians* f, const std::vector<int>& usable, int max_frames,
                           const Eigen::MatrixXd& Sinv, std::vector<std::vector<double>>* qvif,
                           std::vector<std::vector<double>>* qstd) {
  std::vector<int> picked = usable;
  if (static_cast<int>(picked.size()) > max_frames) {
    picked.clear();
    for (int i = 0; i < max_frames; ++i)
      picked.push_back(usable[static_cast<size_t>(i) * usable.size() / max_frames]);
  }
  Eigen::MatrixXd Jq, Jp, Ainv;
  for (int t : picked) {
    f->Blocks(t, &Jq, &Jp);
    const Eigen::MatrixXd A = Jq.transpose() * Jq;
    InverseSpd(A, &Ainv);
    const Eigen::MatrixXd AC = Ainv * (Jq.transpose() * Jp);
    const Eigen::MatrixXd cov = Ainv + AC * Sinv * AC.transpose();
    for (size_t i = 0; i < f->kq.size(); ++i) {
      (*qstd)[i].push_back(std::sqrt(cov(i, i)));
      (*qvif)[i].push_back(cov(i, i) * A(i, i));
    }
  }
}

}  // namespace

std::vector<int> Observability::UnobservedCoordinates() const { return Unobserved(coordinates); }
std::vector<int> Observability::UnobservedScales() const { return Unobserved(scales); }

std::vector<bool> ObservedMarkersPerFrame(const Observations2D& observations,
                                          const std::vector<int>& marker_of, int num_markers,
                                          double min_confidence, int min_cameras) {
  const int T = observations.num_frames(), C = observations.num_cameras();
  const int J = observations.num_keypoints();
  HB_CHECK(static_cast<int>(marker_of.size()) == J, "ObservedMarkersPerFrame: ", marker_of.size(),
           " marker indices for ", J, " keypoints");
  std::vector<bool> out(static_cast<size_t>(T) * num_markers, false);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < J; ++j) {
      const int m = marker_of[j];
      if (m < 0) continue;
      int cameras = 0;
      for (int c = 0; c < C; ++c) {
        const Detection2D& d = observations.at(t, c, j);
        cameras += !d.IsMissing() && d.confidence > 0 && d.confidence >= min_confidence;
      }
      if (cameras >= min_cameras) out[static_cast<size_t>(t) * num_markers + m] = true;
    }
  return out;
}

std::vector<bool> ObservedMarkers(const Observations2D& observations,
                                  const std::vector<int>& marker_of, int num_markers,
                                  double min_confidence, int min_cameras) {
  const std::vector<bool> per_frame =
      ObservedMarkersPerFrame(observations, marker_of, num_markers, min_confidence, min_cameras);
  std::vector<bool> out(num_markers, false);
  for (size_t i = 0; i < per_frame.size(); ++i)
    if (per_frame[i]) out[i % num_markers] = true;
  return out;
}

Observability UnobservedParameters(const KinematicModel& model, const std::vector<bool>& observed,
                                   const ObservabilityOptions& options) {
  options.Check();
  const int Q = model.num_coordinates(), G = model.num_scales(), M = model.num_markers();
  if (static_cast<int>(observed.size()) != M)
    HB_THROW("UnobservedParameters: ", observed.size(), " observed flags for ", M, " markers");
  std::vector<bool> kept(Q + G, false);
  KinematicsResult kin;
  for (const Eigen::VectorXd& q : GenericPoses(model)) {
    model.Evaluate(q, model.UnitScales(), model.ZeroOffsets(), JacobianForm::kDense, &kin);
    Eigen::MatrixXd full(3 * M, Q + G);
    full << kin.dmarkers_dcoordinates, kin.dmarkers_dscales;
    const std::vector<bool> here =
        KeptColumns(ObservedRows(full, observed, 0), options.rank_tolerance);
    for (int i = 0; i < Q + G; ++i) kept[i] = kept[i] || here[i];
  }
  Observability out;
  for (int i = 0; i < Q; ++i)
    out.coordinates.push_back(kept[i] ? Determinacy::kDetermined : Determinacy::kUnobserved);
  for (int g = 0; g < G; ++g)
    out.scales.push_back(kept[Q + g] ? Determinacy::kDetermined : Determinacy::kUnobserved);
  out.coordinate_std.assign(Q, kNaN);
  out.coordinate_vif.assign(Q, kNaN);
  out.scale_std.assign(G, kNaN);
  out.scale_vif.assign(G, kNaN);
  return out;
}

Observability AnalyzeObservability(
    const KinematicModel& model, const Observability& gauge,
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& coordinates,
    const std::vector<PointStatus>& frame_status, const Eigen::VectorXd& scales,
    const MarkerPoints& offsets, const std::vector<bool>& observed_per_frame,
    const ObservabilityOptions& options) {
  options.Check();
  const int Q = model.num_coordinates(), G = model.num_scales(), M = model.num_markers();
  const int T = static_cast<int>(coordinates.rows());
  if (static_cast<int>(gauge.coordinates.size()) != Q || static_cast<int>(gauge.scales.size()) != G)
    HB_THROW("AnalyzeObservability: the gauge is for ", gauge.coordinates.size(),
             " coordinates and ", gauge.scales.size(), " scales; the model has ", Q, " and ", G);
  if (coordinates.cols() != Q || static_cast<int>(frame_status.size()) != T ||
      observed_per_frame.size() != static_cast<size_t>(T) * M)
    HB_THROW("AnalyzeObservability: sizes do not match (", T, " x ", coordinates.cols(),
             " coordinates, ", frame_status.size(), " statuses, ", observed_per_frame.size(),
             " observed flags for ", M, " markers)");
  Observability out = StartFromGauge(gauge, options);

  const std::vector<int> kq = Kept(gauge.coordinates), ks = Kept(gauge.scales);
  std::vector<bool> marker_seen(M, false);
  const std::vector<int> frames =
      ValidFrames(coordinates, frame_status, observed_per_frame, M, &marker_seen);
  const CoordinateTrajectoryRows poses =
      LinearisationPoses(coordinates, frames, options.smoothing_frames);
  // The parameters shared by every frame: the kept scale groups, then the
  // offsets (3 each) of the markers seen in some frame.
  std::vector<int> offset_markers;
  for (int m = 0; m < M; ++m)
    if (marker_seen[m]) offset_markers.push_back(m);
  FrameJacobians jacobians{model,
                           poses,
                           scales,
                           offsets,
                           observed_per_frame,
                           kq,
                           ks,
                           offset_markers,
                           static_cast<int>(ks.size() + 3 * offset_markers.size()),
                           1.0 / (options.marker_sigma_m * options.marker_sigma_m),
                           {}};

  std::vector<int> usable;
  Eigen::MatrixXd Sinv;
  Eigen::VectorXd shared_alone;
  if (!SharedCovariance(&jacobians, frames, options.offset_sigma_m, &usable, &Sinv, &shared_alone))
    return out;  // no frame (or no usable information): strengths unknown
  for (size_t i = 0; i < ks.size(); ++i) {
    out.scale_std[ks[i]] = std::sqrt(Sinv(i, i));
    out.scale_vif[ks[i]] = Sinv(i, i) * shared_alone[i];
  }

  std::vector<std::vector<double>> qvif(kq.size()), qstd(kq.size());
  CoordinateCovariances(&jacobians, usable, options.max_frames, Sinv, &qvif, &qstd);
  Classify(model, qvif, qstd, kq, options.weak_std_deg, &out.coordinates, &out.coordinate_std,
           &out.coordinate_vif);
  return out;
}

}  // namespace hb
