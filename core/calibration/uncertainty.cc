#include "core/calibration/uncertainty.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>

#include "core/calibration/problem.h"
#include "core/error.h"
#include "core/median.h"

extern "C" {
#include <mrcal/poseutils.h>
// The Jacobian's number of non-zeros (exported by libmrcal for its Python
// wrapper, declared in mrcal-internal.h, which is not C++-clean).
int _mrcal_num_j_nonzero(int Nobservations_board, int Nobservations_point,
                         int calibration_object_width_n, int calibration_object_height_n,
                         int Ncameras_intrinsics, int Ncameras_extrinsics, int Nframes,
                         int Npoints, int Npoints_fixed,
                         const mrcal_observation_board_t* observations_board,
                         const mrcal_observation_point_t* observations_point,
                         mrcal_problem_selections_t problem_selections,
                         const mrcal_lensmodel_t* lensmodel);
}
// Only for the cholmod_sparse struct mrcal_optimizer_callback fills; the
// arrays are ours, nothing of CHOLMOD is called.
#include <suitesparse/cholmod.h>

namespace hb {

double WorstDirectionStdev(const Eigen::Matrix2d& c) {
  const double a = c(0, 0), b = c(1, 0), d = c(1, 1);
  return std::sqrt((a + d) / 2 + std::sqrt((a - d) * (a - d) / 4 + b * b));
}

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Matrix36 = Eigen::Matrix<double, 3, 6, Eigen::RowMajor>;

// h (2 x K) with dq/db* = h P (uncertainty.h): dq/dintrinsics, dq/drt_cam_ref
// (cameras other than the reference), u = dq/dp_ref and p_ref[a] * u.
Eigen::Matrix<double, 2, Eigen::Dynamic> PointCoefficients(const CameraUncertaintyModel& m,
                                                           const Eigen::Vector3d& p_cam) {
  const int N = m.lens.NumParams();
  const int K = N + (m.has_extrinsics ? 6 : 0) + 12;
  mrcal_point3_t pc;
  for (int k = 0; k < 3; ++k) pc.xyz[k] = p_cam[k];
  mrcal_point2_t q;
  mrcal_point3_t dq_dp[2];
  std::vector<double> dq_di(2 * N);
  if (!mrcal_project(&q, dq_dp, dq_di.data(), &pc, 1, &m.lens.mrcal(), m.intrinsics.data()))
    HB_THROW("projection uncertainty: mrcal_project failed for the point (", p_cam.transpose(),
             ")");
  Eigen::Matrix<double, 2, 3> dq_dpcam;
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 3; ++k) dq_dpcam(r, k) = dq_dp[r].xyz[k];
  Eigen::Matrix<double, 2, Eigen::Dynamic> h = Eigen::MatrixXd::Zero(2, K);
  h.leftCols(N) = Eigen::Map<const RowMatrix>(dq_di.data(), 2, N);
  Eigen::Vector3d p_ref = p_cam;
  Eigen::Matrix<double, 2, 3> u = dq_dpcam;
  int col = N;
  if (m.has_extrinsics) {
    double pref[3], pcam[3], J_rt[18], J_x[9];
    mrcal_transform_point_rt_inverted(pref, nullptr, nullptr, m.rt_cam_ref, p_cam.data());
    mrcal_transform_point_rt(pcam, J_rt, J_x, m.rt_cam_ref, pref);
    h.block(0, N, 2, 6) = dq_dpcam * Eigen::Map<const Matrix36>(J_rt);
    u = dq_dpcam * Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(J_x);
    p_ref = Eigen::Vector3d(pref[0], pref[1], pref[2]);
    col += 6;
  }
  h.block(0, col, 2, 3) = u;
  for (int a = 0; a < 3; ++a) h.block(0, col + 3 + 3 * a, 2, 3) = p_ref[a] * u;
  return h;
}

}  // namespace

Eigen::Matrix2d ProjectionUncertainty::Covariance(int camera, const Eigen::Vector2d& q,
                                                  double distance_m) const {
  if (!computed()) HB_THROW("the projection uncertainty was not computed: ", skipped);
  if (camera < 0 || camera >= static_cast<int>(models.size()))
    HB_THROW("projection uncertainty: camera ", camera, " of ", models.size());
  const CameraUncertaintyModel& m = models[camera];
  mrcal_point2_t qq;
  qq.x = q.x();
  qq.y = q.y();
  mrcal_point3_t v;
  if (!mrcal_unproject(&v, &qq, 1, &m.lens.mrcal(), m.intrinsics.data()) ||
      !std::isfinite(v.x + v.y + v.z))
    HB_THROW("projection uncertainty: pixel (", q.transpose(), ") cannot be unprojected");
  const Eigen::Vector3d p_cam = Eigen::Vector3d(v.x, v.y, v.z).normalized() * distance_m;
  const Eigen::Matrix<double, 2, Eigen::Dynamic> h = PointCoefficients(m, p_cam);
  return h * m.S * h.transpose();
}

double ProjectionUncertainty::WorstDirectionStdevPx(int camera, const Eigen::Vector2d& q,
                                                    double distance_m) const {
  return WorstDirectionStdev(Covariance(camera, q, distance_m));
}

namespace calibration_internal {

namespace {

// Working distance: the median camera-to-board-centre distance of all observations.
double MedianBoardDistance(const MrcalProblem& p, const BoardOptions& board) {
  const int W = board.CornersX(), H = board.CornersY();
  std::vector<double> d;
  const double centre[3] = {(W - 1) * board.square_m / 2, (H - 1) * board.square_m / 2, 0};
  for (const mrcal_observation_board_t& o : p.observations) {
    double p_ref[3], p_cam[3];
    mrcal_transform_point_rt(p_ref, nullptr, nullptr, &p.frames[o.iframe].r.xyz[0], centre);
    if (o.icam.extrinsics >= 0)
      mrcal_transform_point_rt(p_cam, nullptr, nullptr, &p.extrinsics[o.icam.extrinsics].r.xyz[0],
                               p_ref);
    else
      std::copy(p_ref, p_ref + 3, p_cam);
    d.push_back(std::sqrt(p_cam[0] * p_cam[0] + p_cam[1] * p_cam[1] + p_cam[2] * p_cam[2]));
  }
  return MedianInPlace(&d);
}

// The Jacobian of the packed state at the optimum, J*' in compressed columns
// (column m: the state indices Ji[Jp[m]..Jp[m+1]) and values Jx of
// measurement m), and the residuals x.
struct StateJacobian {
  std::vector<int> Jp, Ji;
  std::vector<double> Jx, x;
};

StateJacobian ComputeStateJacobian(const MrcalProblem& p, const BoardOptions& board, int Nstate,
                                   int Nmeas) {
  const int C = p.NumCameras(), Nobs = p.NumObservations(), Nframes = p.NumFrames();
  const int W = board.CornersX(), H = board.CornersY();
  const mrcal_problem_selections_t sel = p.selections;
  const mrcal_lensmodel_t* lens = &p.lens.mrcal();
  const int nnz = _mrcal_num_j_nonzero(Nobs, 0, W, H, C, C - 1, Nframes, 0, 0,
                                       p.observations.data(), nullptr, sel, lens);
  StateJacobian j;
  j.Jp.resize(Nmeas + 1);
  j.Ji.resize(nnz);
  j.Jx.resize(nnz);
  j.x.resize(Nmeas);
  std::vector<double> b(Nstate);
  cholmod_sparse Jt{};
  Jt.nrow = Nstate;
  Jt.ncol = Nmeas;
  Jt.nzmax = nnz;
  Jt.p = j.Jp.data();
  Jt.i = j.Ji.data();
  Jt.x = j.Jx.data();
  Jt.stype = 0;
  Jt.itype = CHOLMOD_INT;
  Jt.xtype = CHOLMOD_REAL;
  Jt.dtype = CHOLMOD_DOUBLE;
  Jt.sorted = 1;
  Jt.packed = 1;
  const mrcal_problem_constants_t constants = ProblemConstants();
  if (!mrcal_optimizer_callback(b.data(), Nstate * static_cast<int>(sizeof(double)), j.x.data(),
                                Nmeas * static_cast<int>(sizeof(double)), &Jt,
                                p.intrinsics.data(), p.extrinsics.data(), p.frames.data(), nullptr,
                                &p.warp, C, C - 1, Nframes, 0, 0, p.observations.data(), nullptr,
                                Nobs, 0, p.pool.data(), lens, p.imager.data(), sel, &constants,
                                board.square_m, W, H, false))
    HB_THROW("projection uncertainty: mrcal_optimizer_callback failed");
  return j;
}

// s: the standard deviation of the inlier corner residuals (mrcal.residuals_chessboard).
double InlierResidualSigma(const MrcalProblem& p, const BoardOptions& board,
                           const std::vector<double>& x) {
  const int Nobs = p.NumObservations();
  const int W = board.CornersX(), H = board.CornersY();
  double sum = 0, sum2 = 0;
  long count = 0;
  for (int i = 0; i < Nobs; ++i)
    for (int k = 0; k < W * H; ++k) {
      if (!(p.pool[static_cast<size_t>(i) * W * H + k].z > 0)) continue;
      const int at = mrcal_measurement_index_boards(i, Nobs, 0, W, H) + 2 * k;
      for (int e = 0; e < 2; ++e) sum += x[at + e], sum2 += x[at + e] * x[at + e], ++count;
    }
  if (count == 0) HB_THROW("projection uncertainty: no inlier corners");
  const double mean = sum / count;
  return std::sqrt(std::max(0.0, sum2 / count - mean * mean));
}

// J*'J*, dense, lower triangle.
Eigen::MatrixXd LowerJtJ(const StateJacobian& j, int Nstate, int Nmeas) {
  Eigen::MatrixXd JtJ = Eigen::MatrixXd::Zero(Nstate, Nstate);
  for (int m = 0; m < Nmeas; ++m)
    for (int a = j.Jp[m]; a < j.Jp[m + 1]; ++a)
      for (int c = a; c < j.Jp[m + 1]; ++c)
        JtJ(std::max(j.Ji[a], j.Ji[c]), std::min(j.Ji[a], j.Ji[c])) += j.Jx[a] * j.Jx[c];
  return JtJ;
}

// Per frame, mrcal's gradient M_i(p) of T_ref_frame_i * (T_frame_i_ref p) by
// rt_i at p = 0 and at the unit vectors: M_i is affine in p.
std::vector<std::array<Matrix36, 4>> FrameGradients(const MrcalProblem& p) {
  std::vector<std::array<Matrix36, 4>> M(p.NumFrames());
  for (int i = 0; i < p.NumFrames(); ++i) {
    const double* rt = &p.frames[i].r.xyz[0];
    for (int s = 0; s < 4; ++s) {
      double pt[3] = {0, 0, 0}, pf[3], out3[3], J[18];
      if (s > 0) pt[s - 1] = 1;
      mrcal_transform_point_rt_inverted(pf, nullptr, nullptr, rt, pt);
      mrcal_transform_point_rt(out3, J, nullptr, rt, pf);
      M[i][s] = Eigen::Map<const Matrix36>(J);
    }
  }
  return M;
}

// Camera cam's model: its lens, intrinsics and extrinsics and S =
// sigma^2 (J*obs inv(J*'J*) P)' (J*obs inv(J*'J*) P), P the state's
// sensitivity to the camera's intrinsics, extrinsics and the mean board pose.
CameraUncertaintyModel CameraModel(const MrcalProblem& p, int cam, const StateJacobian& j,
                                   const Eigen::LLT<Eigen::MatrixXd>& llt,
                                   const std::vector<std::array<Matrix36, 4>>& M, int Nstate,
                                   int Nmeas_obs, double sigma_px) {
  const int C = p.NumCameras(), Nobs = p.NumObservations(), Nframes = p.NumFrames();
  const mrcal_problem_selections_t sel = p.selections;
  const mrcal_lensmodel_t* lens = &p.lens.mrcal();
  const int N = p.lens.NumParams();
  CameraUncertaintyModel model;
  model.lens = p.lens;
  model.intrinsics.assign(p.intrinsics.begin() + cam * N, p.intrinsics.begin() + (cam + 1) * N);
  model.has_extrinsics = cam > 0;
  if (cam > 0) std::copy_n(&p.extrinsics[cam - 1].r.xyz[0], 6, model.rt_cam_ref);
  const int K = N + (cam > 0 ? 6 : 0) + 12;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(Nstate, K);
  const int si = mrcal_state_index_intrinsics(cam, C, C - 1, Nframes, 0, 0, Nobs, sel, lens);
  for (int k = 0; k < N; ++k) P(si + k, k) = 1;
  int col = N;
  if (cam > 0) {
    const int se = mrcal_state_index_extrinsics(cam - 1, C, C - 1, Nframes, 0, 0, Nobs, sel, lens);
    for (int k = 0; k < 6; ++k) P(se + k, N + k) = 1;
    col += 6;
  }
  for (int i = 0; i < Nframes; ++i) {
    const int sf = mrcal_state_index_frames(i, C, C - 1, Nframes, 0, 0, Nobs, sel, lens);
    for (int bb = 0; bb < 3; ++bb) {
      P.block(sf, col + bb, 6, 1) = M[i][0].row(bb).transpose() / Nframes;
      for (int a = 0; a < 3; ++a)
        P.block(sf, col + 3 + 3 * a + bb, 6, 1) =
            (M[i][a + 1] - M[i][0]).row(bb).transpose() / Nframes;
    }
  }
  // dq/db* = dq/db D: mrcal's unpacking scales each column (the state is
  // in the denominator, as in mrcal's _projection_uncertainty).
  for (int k = 0; k < K; ++k)
    mrcal_unpack_solver_state_vector(P.col(k).data(), C, C - 1, Nframes, 0, 0, sel, lens);
  const Eigen::MatrixXd X = llt.solve(P);  // inv(J*'J*) P
  Eigen::MatrixXd Y = Eigen::MatrixXd::Zero(Nmeas_obs, K);  // J*obs inv(J*'J*) P
  for (int m = 0; m < Nmeas_obs; ++m)
    for (int a = j.Jp[m]; a < j.Jp[m + 1]; ++a) Y.row(m) += j.Jx[a] * X.row(j.Ji[a]);
  model.S = sigma_px * sigma_px * (Y.transpose() * Y);
  return model;
}

// The grid over camera cam's image and its centre.
CameraUncertainty CameraGrid(const ProjectionUncertainty& out, const MrcalProblem& p, int cam,
                             int grid) {
  CameraUncertainty u;
  const double w = p.imager[2 * cam] - 1.0, h = p.imager[2 * cam + 1] - 1.0;
  u.grid_x = std::max(2, grid);
  u.grid_y = std::max(2, static_cast<int>(std::lround(h / w * (u.grid_x - 1))) + 1);
  u.worst_px = 0;
  for (int j = 0; j < u.grid_y; ++j)
    for (int i = 0; i < u.grid_x; ++i) {
      const Eigen::Vector2d q(w * i / (u.grid_x - 1), h * j / (u.grid_y - 1));
      const double s = out.WorstDirectionStdevPx(cam, q, out.distance_m);
      u.grid_px.push_back(s);
      if (s > u.worst_px) u.worst_px = s, u.worst_pixel = q;
    }
  u.centre_px = out.WorstDirectionStdevPx(cam, Eigen::Vector2d(w / 2, h / 2), out.distance_m);
  return u;
}

}  // namespace

ProjectionUncertainty ComputeProjectionUncertainty(const MrcalProblem& p, const BoardOptions& board,
                                                   double distance_m, int grid) {
  ProjectionUncertainty out;
  const int C = p.NumCameras(), Nobs = p.NumObservations(), Nframes = p.NumFrames();
  const int W = board.CornersX(), H = board.CornersY();
  const mrcal_problem_selections_t sel = p.selections;
  const mrcal_lensmodel_t* lens = &p.lens.mrcal();
  const int N = p.lens.NumParams();
  out.distance_m = distance_m > 0 ? distance_m : MedianBoardDistance(p, board);

  const int Nstate = mrcal_num_states(C, C - 1, Nframes, 0, 0, Nobs, sel, lens);
  out.num_states = Nstate;
  if (Nstate > kMaxUncertaintyStates) {
    out.skipped = StrCat("the solve has ", Nstate, " state variables; the dense computation is "
                         "limited to ", kMaxUncertaintyStates);
    return out;
  }
  if (!sel.do_optimize_extrinsics || !sel.do_optimize_frames ||
      mrcal_num_intrinsics_optimization_params(sel, lens) != N) {
    out.skipped = "only solves of every intrinsic, extrinsic and board pose are supported";
    return out;
  }

  const int Nmeas = mrcal_num_measurements(Nobs, 0, W, H, C, C - 1, Nframes, 0, 0, sel, lens);
  const int Nmeas_obs = mrcal_num_measurements_boards(Nobs, W, H);
  const StateJacobian jacobian = ComputeStateJacobian(p, board, Nstate, Nmeas);
  out.observed_sigma_px = InlierResidualSigma(p, board, jacobian.x);
  const Eigen::LLT<Eigen::MatrixXd> llt(LowerJtJ(jacobian, Nstate, Nmeas));
  if (llt.info() != Eigen::Success) {
    out.skipped = "J'J is not positive definite (the solve is degenerate)";
    return out;
  }
  const std::vector<std::array<Matrix36, 4>> M = FrameGradients(p);
  for (int cam = 0; cam < C; ++cam)
    out.models.push_back(
        CameraModel(p, cam, jacobian, llt, M, Nstate, Nmeas_obs, out.observed_sigma_px));
  for (int cam = 0; cam < C; ++cam) out.cameras.push_back(CameraGrid(out, p, cam, grid));
  return out;
}

}  // namespace calibration_internal

}  // namespace hb
