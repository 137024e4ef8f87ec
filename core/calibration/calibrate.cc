#include "core/calibration/calibrate.h"

#include <algorithm>
#include <cmath>

#include "core/angles.h"
#include "core/calibration/diagnostics.h"
#include "core/calibration/problem.h"
#include "core/calibration/seed.h"
#include "core/error.h"

namespace hb {

const OptionFields<CalibrationOptions>& CalibrationOptions::Fields() {
  using O = CalibrationOptions;
  static const auto* f =
      &(*new OptionFields<O>("CalibrationOptions"))
           .Add("lens_model", &O::lens_model, "",
                "mrcal lens model of every camera (OPENCV8, SPLINED_STEREOGRAPHIC_order=3_Nx=..., ...)",
                Rule::NonEmpty())
           .Add("min_corners", &O::min_corners, "", "views with fewer seen corners are left out",
                Rule::AtLeast(4))
           .Add("min_views", &O::min_views, "", "fewer usable views in a camera is an error",
                Rule::AtLeast(1))
           .Add("max_seed_views", &O::max_seed_views, "",
                "views per camera used by the OpenCV intrinsics seed", Rule::AtLeast(4))
           .Add("solve_board_warp", &O::solve_board_warp, "",
                "solve mrcal's calobject_warp (board flatness)")
           .Add("outlier_rejection", &O::outlier_rejection, "", "mrcal's outlier rejection")
           .Add("world", &O::world, "", "world frame: a camera's or the board's in one frame",
                Rule::OneOf({"camera", "board"}))
           .Add("world_camera", &O::world_camera, "",
                "camera defining the world (camera) or seeing the board (board); \"\" = the first")
           .Add("world_frame", &O::world_frame, "",
                "(board) frame name whose board pose is the world; \"\" = first seen by "
                "world_camera");
  return *f;
}

const OptionFields<DiagnosticsOptions>& DiagnosticsOptions::Fields() {
  using O = DiagnosticsOptions;
  static const auto* f =
      &(*new OptionFields<O>("DiagnosticsOptions"))
           .Add("uncertainty", &O::uncertainty, "",
                "compute mrcal's projection uncertainty at the working distance")
           .Add("uncertainty_distance_m", &O::uncertainty_distance_m, "m",
                "working distance of the uncertainty; 0 = median camera-to-board distance",
                Rule::NonNegative())
           .Add("uncertainty_grid", &O::uncertainty_grid, "",
                "grid points along the image width for the worst value and the heat map",
                Rule::Range(2, 200))
           .Add("uncertainty_warning_px", &O::uncertainty_warning_px, "px",
                "warn when a camera's worst 1-sigma projection uncertainty exceeds this",
                Rule::Positive());
  return *f;
}

void DiagnosticsOptions::Check() const { Fields().Check(*this); }

void CalibrationOptions::Check() const {
  Fields().Check(*this);
  LensModel::FromName(lens_model);
}

namespace calibration_internal {

mrcal_problem_constants_t ProblemConstants() {
  mrcal_problem_constants_t constants{};
  constants.point_min_range = 0.01;
  constants.point_max_range = 1000;
  return constants;
}

}  // namespace calibration_internal

namespace {

using calibration_internal::Seed;

// The seed's intrinsics in the layout of `lens`: the core, then OpenCV's
// distortions truncated or zero-padded (OPENCV4/5/8/12); other models get
// zero distortion parameters (mrcal's seeding of e.g. splined models).
std::vector<double> SeedIntrinsics(const std::vector<double>& opencv, const LensModel& lens) {
  std::vector<double> out(lens.NumParams(), 0.0);
  for (int k = 0; k < std::min(4, lens.NumParams()); ++k) out[k] = opencv[k];
  if (lens.IsOpenCv())
    for (int k = 4; k < std::min<int>(lens.NumParams(), static_cast<int>(opencv.size())); ++k)
      out[k] = opencv[k];
  return out;
}

using Problem = calibration_internal::MrcalProblem;

mrcal_pose_t ToPose(const RigidTransform& t) {
  mrcal_pose_t p;
  for (int k = 0; k < 3; ++k) p.r.xyz[k] = t.r()[k], p.t.xyz[k] = t.t()[k];
  return p;
}

RigidTransform FromPose(const mrcal_pose_t& p) {
  return RigidTransform(Eigen::Vector3d(p.r.x, p.r.y, p.r.z), Eigen::Vector3d(p.t.x, p.t.y, p.t.z));
}

Problem BuildProblem(const BoardObservations& obs, const std::vector<std::vector<bool>>& usable,
                     const Seed& seed, const LensModel& lens) {
  Problem p;
  p.lens = lens;
  const int C = obs.NumCameras();
  for (int c = 0; c < C; ++c) {
    const std::vector<double> in = SeedIntrinsics(seed.intrinsics[c], lens);
    p.intrinsics.insert(p.intrinsics.end(), in.begin(), in.end());
    p.imager.push_back(obs.image_sizes[c].x());
    p.imager.push_back(obs.image_sizes[c].y());
    if (c > 0) p.extrinsics.push_back(ToPose(seed.cam_from_ref[c]));
  }
  for (int f = 0; f < obs.NumFrames(); ++f) {
    if (!seed.ref_from_board[f]) continue;
    const int iframe = static_cast<int>(p.frames.size());
    p.frames.push_back(ToPose(*seed.ref_from_board[f]));
    p.frame_of.push_back(f);
    for (int c = 0; c < C; ++c) {
      if (!usable[c][f]) continue;
      mrcal_observation_board_t o;
      o.icam.intrinsics = c;
      o.icam.extrinsics = c - 1;
      o.iframe = iframe;
      p.observations.push_back(o);
      for (const Eigen::Vector3d& q : obs.views[c][f].grid) {
        mrcal_point3_t m;
        m.x = q.z() > 0 ? q.x() : 0;
        m.y = q.z() > 0 ? q.y() : 0;
        m.z = q.z() > 0 ? q.z() : -1;  // weight < 0: mrcal leaves it out
        p.pool.push_back(m);
        p.seen.push_back(q.z() > 0);
      }
    }
  }
  return p;
}

// One mrcal_optimize call; fills x (the measurement vector) when given.
mrcal_stats_t Optimize(Problem* p, const BoardOptions& board, mrcal_problem_selections_t sel,
                       std::vector<double>* x) {
  const int C = static_cast<int>(p->imager.size() / 2);
  const int Nobs = static_cast<int>(p->observations.size());
  const int Nframes = static_cast<int>(p->frames.size());
  const mrcal_problem_constants_t constants = calibration_internal::ProblemConstants();
  double* xbuf = nullptr;
  int xsize = 0;
  if (x) {
    xsize = mrcal_num_measurements(Nobs, 0, board.CornersX(), board.CornersY(), C, C - 1, Nframes,
                                   0, 0, sel, &p->lens.mrcal());
    x->assign(xsize, 0.0);
    xbuf = x->data();
  }
  const mrcal_stats_t stats = mrcal_optimize(
      nullptr, 0, xbuf, xsize * static_cast<int>(sizeof(double)), p->intrinsics.data(), p->extrinsics.data(), p->frames.data(),
      nullptr, &p->warp, C, C - 1, Nframes, 0, 0, p->observations.data(), nullptr, Nobs, 0,
      p->pool.data(), &p->lens.mrcal(), p->imager.data(), sel, &constants, board.square_m,
      board.CornersX(), board.CornersY(), false, false);
  p->selections = sel;
  if (!(stats.rms_reproj_error__pixels >= 0) || !std::isfinite(stats.rms_reproj_error__pixels))
    HB_THROW("mrcal_optimize failed (RMS ", stats.rms_reproj_error__pixels,
             "); check the board description and the recordings");
  return stats;
}

// Solves in mrcal's stages: core + geometry first, then everything with outlier rejection.
mrcal_stats_t Solve(Problem* p, const BoardOptions& board, const CalibrationOptions& options,
                    std::vector<double>* x) {
  mrcal_problem_selections_t sel{};
  sel.do_optimize_intrinsics_core = p->lens.HasCore();
  sel.do_optimize_intrinsics_distortions = false;
  sel.do_optimize_extrinsics = true;
  sel.do_optimize_frames = true;
  sel.do_optimize_calobject_warp = false;
  sel.do_apply_regularization = true;
  sel.do_apply_outlier_rejection = false;
  if (p->lens.HasCore() && !p->lens.IsOpenCv()) Optimize(p, board, sel, nullptr);
  sel.do_optimize_intrinsics_distortions = true;
  sel.do_apply_outlier_rejection = options.outlier_rejection;
  sel.do_optimize_calobject_warp = options.solve_board_warp;
  return Optimize(p, board, sel, x);
}

RigidTransform WorldFromRef(const BoardObservations& obs, const Problem& p,
                            const CalibrationOptions& o) {
  int wc = 0;
  if (!o.world_camera.empty()) {
    const auto it = std::find(obs.cameras.begin(), obs.cameras.end(), o.world_camera);
    if (it == obs.cameras.end())
      HB_THROW(UnknownNameMessage("world_camera", o.world_camera, obs.cameras));
    wc = static_cast<int>(it - obs.cameras.begin());
  }
  const RigidTransform wc_from_ref = wc == 0 ? RigidTransform() : FromPose(p.extrinsics[wc - 1]);
  if (o.world == "camera") return wc_from_ref;
  for (size_t i = 0; i < p.observations.size(); ++i) {
    const int f = p.frame_of[p.observations[i].iframe];
    if (p.observations[i].icam.intrinsics != wc) continue;
    if (!o.world_frame.empty() && obs.frame_names[f] != o.world_frame) continue;
    return FromPose(p.frames[p.observations[i].iframe]).Inverse();
  }
  HB_THROW("world: board: camera ", obs.cameras[wc], " has no usable view",
           o.world_frame.empty() ? std::string() : " of frame " + o.world_frame);
}

}  // namespace

CalibrationResult Calibrate(const BoardObservations& obs, const CalibrationOptions& options,
                            const DiagnosticsOptions& diagnostics) {
  options.Check();
  diagnostics.Check();
  obs.CheckConsistent();
  const LensModel lens = LensModel::FromName(options.lens_model);
  std::vector<std::vector<bool>> usable(obs.NumCameras());
  for (int c = 0; c < obs.NumCameras(); ++c)
    for (const BoardView& v : obs.views[c]) usable[c].push_back(v.Count() >= options.min_corners);
  const Seed seed =
      calibration_internal::ComputeSeed(obs, usable, options.min_views, options.max_seed_views);
  Problem p = BuildProblem(obs, usable, seed, lens);
  std::vector<double> x;
  const mrcal_stats_t stats = Solve(&p, obs.board, options, &x);

  CalibrationResult result;
  result.rms_px = stats.rms_reproj_error__pixels;
  result.frames_used = static_cast<int>(p.frames.size());
  result.tree = seed.tree;
  if (options.solve_board_warp) result.board_warp = {p.warp.x2, p.warp.y2};
  const RigidTransform ref_from_world = WorldFromRef(obs, p, options).Inverse();
  std::vector<Camera> cameras;
  const int N = lens.NumParams();
  for (int c = 0; c < obs.NumCameras(); ++c) {
    const RigidTransform cam_from_ref = c == 0 ? RigidTransform() : FromPose(p.extrinsics[c - 1]);
    cameras.emplace_back(obs.cameras[c], obs.image_sizes[c].x(), obs.image_sizes[c].y(), lens,
                         std::vector<double>(p.intrinsics.begin() + c * N,
                                             p.intrinsics.begin() + (c + 1) * N),
                         cam_from_ref * ref_from_world);
  }
  result.rig = Rig(std::move(cameras));
  result.world_from_board.assign(obs.NumFrames(), std::nullopt);
  for (size_t i = 0; i < p.frames.size(); ++i)
    result.world_from_board[p.frame_of[i]] = ref_from_world.Inverse() * FromPose(p.frames[i]);
  // Residuals per corner from mrcal's measurement vector (weighted q - q_observed).
  const int per_obs = obs.board.NumCorners();
  for (size_t i = 0; i < p.observations.size(); ++i) {
    const int base = mrcal_measurement_index_boards(static_cast<int>(i),
                                                    static_cast<int>(p.observations.size()), 0,
                                                    obs.board.CornersX(), obs.board.CornersY());
    for (int k = 0; k < per_obs; ++k) {
      const size_t j = i * per_obs + k;
      if (!p.seen[j]) continue;
      const double w = std::abs(p.pool[j].z);
      CornerResidual r;
      r.camera = p.observations[i].icam.intrinsics;
      r.pixel = Eigen::Vector2d(p.pool[j].x, p.pool[j].y);
      r.error_px = -Eigen::Vector2d(x[base + 2 * k], x[base + 2 * k + 1]) / w;
      r.outlier = p.pool[j].z < 0;
      result.outliers += r.outlier;
      result.residuals.push_back(r);
    }
  }
  // Tilt of the board to each camera's optical axis, per view.
  std::vector<std::vector<double>> tilts_deg(obs.NumCameras());
  for (const mrcal_observation_board_t& o : p.observations) {
    const int c = o.icam.intrinsics;
    const RigidTransform cam_from_ref = c == 0 ? RigidTransform() : FromPose(p.extrinsics[c - 1]);
    const Eigen::Matrix3d R = (cam_from_ref * FromPose(p.frames[o.iframe])).R();
    tilts_deg[c].push_back(RadToDeg(std::acos(std::min(1.0, std::abs(R(2, 2))))));
  }
  if (diagnostics.uncertainty)
    result.uncertainty = calibration_internal::ComputeProjectionUncertainty(
        p, obs.board, diagnostics.uncertainty_distance_m, diagnostics.uncertainty_grid);
  else
    result.uncertainty.skipped = "not requested (diagnostics: {uncertainty: false})";
  calibration_internal::FillDiagnostics(obs, usable, tilts_deg, diagnostics, &result);
  return result;
}

}  // namespace hb
