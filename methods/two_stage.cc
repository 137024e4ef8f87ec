#include "methods/two_stage.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/error.h"
#include "methods/inverse_kinematics.h"
#include "methods/robust_triangulation.h"
#include "methods/temporal_filter.h"
#include "methods/triangulation.h"

namespace hb {

const OptionFields<TwoStageOptions>& TwoStageOptions::Fields() {
  using O = TwoStageOptions;
  static const auto* f =
      &(*new OptionFields<O>("TwoStageOptions"))
           .Add("sigma_m", &O::sigma_m, "m",
                "triangulation: spread of the pairwise weights exp(-d^2/sigma^2)", Rule::Positive())
           .AddGroup("", &O::views, ViewSelectionOptions::Fields(), "triangulation: ")
           .Add("median_window", &O::median_window, "frames",
                "running-median window over valid points (odd; 1 = no filter)", Rule::AtLeast(1))
           .Add("min_point_confidence", &O::min_point_confidence, "",
                "triangulated points below this 3D confidence are gaps", Rule::UnitInterval())
           .Add("max_gap_frames", &O::max_gap_frames, "frames",
                "longest gap filled by linear interpolation (0 = none)", Rule::NonNegative())
           .Add("num_static_frames", &O::num_static_frames, "",
                "frames with least marker motion used for scaling", Rule::AtLeast(1))
           .Add("static_frame_spacing", &O::static_frame_spacing, "frames",
                "minimum distance between two static frames", Rule::AtLeast(1))
           .Add("marker_sigma_m", &O::marker_sigma_m, "m",
                "scaling: expected error of a triangulated marker (weight of the data term)",
                Rule::Positive())
           .Add("offset_sigma_m", &O::offset_sigma_m, "m",
                "prior standard deviation of marker offsets (L2 penalty |o|^2/sigma^2)",
                Rule::Positive())
           .Add("min_scale", &O::min_scale, "", "lower bound of every scale", Rule::Positive())
           .Add("max_scale", &O::max_scale, "", "upper bound of every scale", Rule::Positive())
           .Add("scaling_max_iterations", &O::scaling_max_iterations, "",
                "iteration limit of the scaling solve", Rule::AtLeast(1))
           .Add("min_markers", &O::min_markers, "",
                "frames with fewer valid markers are interpolated, not fitted", Rule::AtLeast(1))
           .Add("ik_max_iterations", &O::ik_max_iterations, "",
                "iteration limit of each frame's IK solve", Rule::AtLeast(1))
           .Add("function_tolerance", &O::function_tolerance, "",
                "Ceres relative cost-decrease tolerance of every solve", Rule::Positive())
           .Add("parameter_tolerance", &O::parameter_tolerance, "",
                "Ceres relative step tolerance of every solve", Rule::Positive())
           .Add("ik_linear_solver", &O::ik_linear_solver, "",
                "linear solver of each IK step (dense_qr: the previous default, slower)",
                Rule::OneOf({"dense_normal_cholesky", "dense_qr"}))
           .Add("first_frame_restarts", &O::first_frame_restarts, "",
                "extra initial guesses for the first fitted frame (best cost wins)",
                Rule::Range(0, 16))
           .Add("num_threads", &O::num_threads, "",
                "threads of the triangulation stage, 0 = hardware concurrency (results do not "
                "depend on it)",
                Rule::NonNegative());
  return *f;
}

namespace {

// Cross-field rules the field list cannot express.
void CheckCombined(const TwoStageOptions& o) {
  o.Check();
  if (o.median_window % 2 != 1)
    HB_THROW("TwoStageOptions::median_window = ", o.median_window,
             ". Violated constraint: median_window must be odd");
  if (!(o.min_scale < o.max_scale))
    HB_THROW("TwoStageOptions::min_scale = ", o.min_scale, ", max_scale = ", o.max_scale,
             ". Violated constraint: min_scale < max_scale");
  if (!(o.min_scale <= 1 && o.max_scale >= 1))
    HB_THROW("TwoStageOptions::min_scale = ", o.min_scale, ", max_scale = ", o.max_scale,
             ". Violated constraint: min_scale <= 1 <= max_scale (the fit starts at unit scales)");
}

// The fraction of each joint range used by restart k >= 1: 1/2, 1/4, 3/4,
// 1/8, 3/8, 5/8, 7/8, ... (binary subdivision).
double RestartFraction(int k) {
  int level = 1;
  while ((1 << level) - 1 < k) ++level;
  const int first = (1 << (level - 1));  // index of the first restart of this level
  const int i = k - first;               // 0 .. 2^(level-1) - 1
  return (2.0 * i + 1) / (1 << level);
}

// Initial guesses for a frame without a usable previous pose: the neutral
// pose, then `restarts` poses with every limited non-root coordinate at a
// fraction of its range; each with the root aligned to the targets.
std::vector<Eigen::VectorXd> InitialGuesses(const KinematicModel& model,
                                            const Eigen::VectorXd& scales,
                                            const MarkerPoints& offsets,
                                            const MarkerTargets& targets, int restarts,
                                            const std::vector<int>& held) {
  const Eigen::VectorXd neutral = model.NeutralCoordinates();
  const std::vector<int> root = RootCoordinates(model);
  std::vector<Eigen::VectorXd> out;
  for (int k = 0; k <= restarts; ++k) {
    Eigen::VectorXd q = model.NeutralCoordinates();
    if (k > 0) {
      const double f = RestartFraction(k);
      for (int c = 0; c < model.num_coordinates(); ++c) {
        const Coordinate& co = model.coordinates()[c];
        if (co.limited && std::find(root.begin(), root.end(), c) == root.end())
          q[c] = co.lower + f * (co.upper - co.lower);
      }
      for (int c : held) q[c] = neutral[c];
    }
    q = ClampToLimits(model, q);
    AlignRoot(model, scales, offsets, targets, &q);
    out.push_back(q);
  }
  return out;
}

// IK from several guesses; the lowest final cost wins (ties: the first).
// Adds every solve's iterations to *iterations. `held` as SolveIk.
SolveOutcome SolveFromGuesses(const KinematicModel& model, const Eigen::VectorXd& scales,
                              const MarkerPoints& offsets, const MarkerTargets& targets,
                              const SolveLimits& limits,
                              const std::vector<Eigen::VectorXd>& guesses,
                              const std::vector<int>& held, Eigen::VectorXd* best,
                              int* iterations) {
  SolveOutcome best_outcome;
  for (const Eigen::VectorXd& guess : guesses) {
    Eigen::VectorXd q = guess;
    const SolveOutcome o = SolveIk(model, scales, offsets, targets, limits, &q, held);
    *iterations += o.iterations;
    if (o.usable && (!best_outcome.usable || o.final_cost < best_outcome.final_cost)) {
      best_outcome = o;
      *best = q;
    }
  }
  return best_outcome;
}

// Stage 2's output: the marker tracks after the median filter and the gap
// filling, and what each frame can be fitted to.
struct MarkerTracks {
  Points3D tracks;             // [T][M]
  std::vector<bool> usable;    // [T * M]
  std::vector<double> confidence;  // [T * M]
  std::vector<bool> was_filled;    // [T * M] filled over a gap
  int filled = 0;                  // points filled over gaps
  std::vector<MarkerTargets> targets;  // [T]
  std::vector<bool> enough;    // [T] enough targets to fit the frame
  std::vector<bool> measured;  // [T] ... without the points filled over gaps
};

// 2. Marker tracks from the triangulated keypoints: median filter over the
// usable points, then short gaps; the IK targets of every frame.
MarkerTracks BuildMarkerTracks(const Observations2D& observations, const Reconstruction& tri,
                               const std::vector<int>& marker_of, int M,
                               const TwoStageOptions& options) {
  const int T = observations.num_frames();
  MarkerTracks out;
  out.tracks = Points3D(T, M);
  out.usable.assign(static_cast<size_t>(T) * M, false);
  out.confidence.assign(static_cast<size_t>(T) * M, 0.0);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < observations.num_keypoints(); ++j) {
      const int m = marker_of[j];
      if (m < 0 || tri.status(t, j) != PointStatus::kValid) continue;
      const double c = tri.point_confidence[static_cast<size_t>(t) * observations.num_keypoints() + j];
      if (!(c >= options.min_point_confidence) || !(c > 0)) continue;
      const size_t i = static_cast<size_t>(t) * M + m;
      out.tracks.at(t, m) = tri.keypoints_in_world.at(t, j);
      out.usable[i] = true;
      out.confidence[i] = c;
    }
  out.filled = FilterTracks(&out.tracks, &out.usable, options.median_window, options.max_gap_frames,
                            &out.confidence, &out.was_filled);
  out.targets.resize(T);
  out.enough.assign(T, false);
  out.measured.assign(T, false);
  for (int t = 0; t < T; ++t) {
    MarkerTargets& g = out.targets[t];
    g.points = MarkerPoints::Zero(M, 3);
    g.weights = Eigen::VectorXd::Zero(M);
    for (int m = 0; m < M; ++m) {
      const size_t i = static_cast<size_t>(t) * M + m;
      if (!out.usable[i]) continue;
      g.points.row(m) = out.tracks.at(t, m).transpose();
      g.weights[m] = out.confidence[i];
    }
    out.enough[t] = g.NumActive() >= options.min_markers;
    int direct = 0;
    for (int m = 0; m < M; ++m)
      direct += g.weights[m] > 0 && !out.was_filled[static_cast<size_t>(t) * M + m];
    out.measured[t] = direct >= options.min_markers;
  }
  return out;
}

// Stage 3's output.
struct StaticScaling {
  std::vector<int> statics;                 // the static frames, in order
  std::vector<Eigen::VectorXd> static_poses;  // their fitted poses
  SolveOutcome scaled;
};

// 3. Scaling on the frames with least marker motion: IK on each from the
// restarts, then the joint scaling solve; sets fit->scales and offsets and
// adds the iterations to *iterations. Throws hb::Error when no frame has
// enough markers or the scaling solve fails.
StaticScaling ScaleOnStaticFrames(const KinematicModel& model, const MarkerTracks& tracks,
                                  const Observability& gauge, const std::vector<int>& held,
                                  const SolveLimits& ik_limits, const TwoStageOptions& options,
                                  ProgressSink* progress, ModelFit* fit, int* iterations) {
  StaticScaling out;
  out.statics = SelectStaticFrames(tracks.tracks, tracks.usable, options.min_markers,
                                   options.num_static_frames, options.static_frame_spacing);
  if (out.statics.empty())
    HB_THROW("two_stage: no frame has at least min_markers = ", options.min_markers,
             " triangulated markers (of ", tracks.tracks.num_frames(),
             " frames); nothing to scale the model on");
  std::vector<MarkerTargets> static_targets;
  for (int t : out.statics) {
    Eigen::VectorXd q;
    const SolveOutcome o =
        SolveFromGuesses(model, fit->scales, fit->offsets, tracks.targets[t], ik_limits,
                         InitialGuesses(model, fit->scales, fit->offsets, tracks.targets[t],
                                        options.first_frame_restarts, held),
                         held, &q, iterations);
    ReportProgress(progress, "two_stage: static frames", static_cast<int>(out.static_poses.size()) + 1,
                   static_cast<int>(out.statics.size()),
                   o.usable ? o.final_cost : std::numeric_limits<double>::quiet_NaN());
    if (q.size() == 0) q = model.NeutralCoordinates();
    static_targets.push_back(tracks.targets[t]);
    out.static_poses.push_back(q);
  }
  ScalingSettings scaling;
  scaling.marker_sigma_m = options.marker_sigma_m;
  scaling.offset_sigma_m = options.offset_sigma_m;
  scaling.min_scale = options.min_scale;
  scaling.max_scale = options.max_scale;
  scaling.limits = ik_limits;
  scaling.limits.max_iterations = options.scaling_max_iterations;
  scaling.held_coordinates = held;
  scaling.held_scales = gauge.UnobservedScales();
  scaling.progress = progress;
  out.scaled = FitScaling(model, static_targets, scaling, &fit->scales, &fit->offsets, &out.static_poses);
  *iterations += out.scaled.iterations;
  if (!out.scaled.usable)
    HB_THROW("two_stage: the scaling solve on frames [", Join([&] {
               std::vector<std::string> v;
               for (int t : out.statics) v.push_back(std::to_string(t));
               return v;
             }(), ", "), "] failed: ", out.scaled.message);
  return out;
}

// Stage 4's totals over the per-frame IK solves.
struct IkTotals {
  double initial_cost = 0, final_cost = 0;
  int not_converged = 0, solves = 0;
};

// 4. Per-frame IK, outward from the first static frame, warm-started from
// the last fitted frame; after a skipped stretch the restarts are tried too.
// Fills fit->coordinates, frame_status and frame_converged of the fitted
// frames and adds the iterations to *iterations.
IkTotals SweepIk(const KinematicModel& model, const MarkerTracks& tracks,
                 const StaticScaling& scaling, const std::vector<int>& held,
                 const SolveLimits& ik_limits, const TwoStageOptions& options,
                 ProgressSink* progress, ModelFit* fit, int* iterations) {
  const int T = tracks.tracks.num_frames();
  IkTotals totals;
  int visited = 0;  // frames of both sweeps so far (for the progress sink)
  auto sweep = [&](int from, int to, int step, Eigen::VectorXd warm) {
    bool previous_fitted = true;
    for (int t = from; t != to; t += step) {
      ++visited;
      if (!tracks.enough[t]) {
        previous_fitted = false;
        continue;
      }
      std::vector<Eigen::VectorXd> guesses{warm};
      if (!previous_fitted) {
        const std::vector<Eigen::VectorXd> more = InitialGuesses(
            model, fit->scales, fit->offsets, tracks.targets[t], options.first_frame_restarts, held);
        guesses.insert(guesses.end(), more.begin(), more.end());
      }
      Eigen::VectorXd q;
      const SolveOutcome o = SolveFromGuesses(model, fit->scales, fit->offsets, tracks.targets[t],
                                              ik_limits, guesses, held, &q, iterations);
      ReportProgress(progress, "two_stage: IK", visited, T,
                     o.usable ? o.final_cost : std::numeric_limits<double>::quiet_NaN());
      if (!o.usable) {
        previous_fitted = false;
        continue;
      }
      fit->coordinates.row(t) = q.transpose();
      // A frame that has enough targets only thanks to filled points is
      // fitted, but to interpolated data.
      fit->frame_status[t] = tracks.measured[t] ? PointStatus::kValid : PointStatus::kInterpolated;
      totals.initial_cost += o.initial_cost;
      totals.final_cost += o.final_cost;
      totals.not_converged += !o.converged;
      ++totals.solves;
      fit->frame_converged[t] = o.converged ? 1 : 0;
      warm = q;
      previous_fitted = true;
    }
  };
  const int first_static = scaling.statics.front();
  sweep(first_static, T, 1, scaling.static_poses.front());
  const Eigen::VectorXd backward_warm =
      fit->frame_status[first_static] == PointStatus::kValid
          ? Eigen::VectorXd(fit->coordinates.row(first_static).transpose())
          : scaling.static_poses.front();
  sweep(first_static - 1, -1, -1, backward_warm);
  return totals;
}

// Unfitted frames: linear interpolation of the coordinates between fitted
// neighbours over at most max_gap_frames frames, else failed (NaN). Returns
// the number of interpolated frames (those IK fitted to filled points
// included).
int InterpolateUnfittedFrames(int max_gap_frames, ModelFit* fit) {
  const int T = static_cast<int>(fit->frame_status.size());
  std::vector<bool> fitted(T);
  for (int t = 0; t < T; ++t) fitted[t] = fit->frame_status[t] != PointStatus::kFailed;
  int interpolated = 0;
  for (int t = 0; t < T; ++t) interpolated += fit->frame_status[t] == PointStatus::kInterpolated;
  for (int t = 0; t < T;) {
    if (fitted[t]) {
      ++t;
      continue;
    }
    const int begin = t;
    while (t < T && !fitted[t]) ++t;
    if (begin == 0 || t == T || t - begin > max_gap_frames) continue;
    for (int u = begin; u < t; ++u) {
      const double a = static_cast<double>(u - (begin - 1)) / (t - (begin - 1));
      fit->coordinates.row(u) = (1 - a) * fit->coordinates.row(begin - 1) + a * fit->coordinates.row(t);
      fit->frame_status[u] = PointStatus::kInterpolated;
      ++interpolated;
    }
  }
  return interpolated;
}

// The marker noise the fit actually has: the RMS residual per component of
// the fitted frames' targets (floor 0.1 mm); 0 when no frame is valid.
double MarkerResidualSigma(const KinematicModel& model, const ModelFit& fit,
                           const std::vector<MarkerTargets>& targets) {
  double sum_sq = 0;
  int64_t residuals = 0;
  for (size_t t = 0; t < fit.frame_status.size(); ++t) {
    if (fit.frame_status[t] != PointStatus::kValid) continue;
    const MarkerPoints x =
        model.Markers(fit.coordinates.row(t).transpose(), fit.scales, fit.offsets);
    for (int m = 0; m < model.num_markers(); ++m)
      if (targets[t].weights[m] > 0) {
        sum_sq += (x.row(m) - targets[t].points.row(m)).squaredNorm();
        residuals += 3;
      }
  }
  return residuals > 0 ? std::max(1e-4, std::sqrt(sum_sq / residuals)) : 0;
}

}  // namespace

ModelFit FitTwoStage(const Observations2D& observations, const Rig& rig, const KinematicModel& model,
                     const TwoStageOptions& options, ProgressSink* progress) {
  CheckCombined(options);
  const auto start = std::chrono::steady_clock::now();
  MethodInput input;
  input.observations = &observations;
  input.rig = &rig;
  CheckTriangulationInput(input, "two_stage");
  const int T = observations.num_frames();
  const int M = model.num_markers();
  const int Q = model.num_coordinates();
  const std::vector<int> marker_of = MarkerIndexForKeypoints(model, observations.keypoints());
  if (std::all_of(marker_of.begin(), marker_of.end(), [](int m) { return m < 0; }))
    HB_THROW("two_stage: no keypoint of the observations (", Join(observations.keypoints().names(), ", "),
             ") has a marker in model '", model.name(), "' (markers: ", Join(model.KeypointNames(), ", "),
             "); keypoints and markers are matched by name");

  // 1. Robust triangulation of every keypoint-frame (with its 3D confidence).
  RobustTriangulationOptions tri_options;
  tri_options.sigma_m = options.sigma_m;
  tri_options.views = options.views;
  tri_options.num_threads = options.num_threads;
  const Reconstruction tri = RobustTriangulationMethod(tri_options).Reconstruct(input);

  // 2. Marker tracks and the IK targets.
  const MarkerTracks tracks = BuildMarkerTracks(observations, tri, marker_of, M, options);

  // Which coordinates and scale groups the markers with data determine; the
  // others are held at their neutral values (methods/observability.h).
  std::vector<bool> observed(M, false);
  for (size_t i = 0; i < tracks.usable.size(); ++i)
    if (tracks.usable[i]) observed[i % M] = true;
  ObservabilityOptions observability;
  observability.offset_sigma_m = options.offset_sigma_m;
  const Observability gauge = UnobservedParameters(model, observed, observability);
  const std::vector<int> held = gauge.UnobservedCoordinates();

  ModelFit fit;
  fit.coordinates = CoordinateTrajectory::Constant(T, Q, std::numeric_limits<double>::quiet_NaN());
  fit.scales = model.UnitScales();
  fit.offsets = model.ZeroOffsets();
  fit.frame_status.assign(T, PointStatus::kFailed);
  fit.frame_converged.assign(T, 0);
  int iterations = 0;

  // 3. Scaling on the frames with least marker motion.
  SolveLimits ik_limits;
  ik_limits.max_iterations = options.ik_max_iterations;
  ik_limits.function_tolerance = options.function_tolerance;
  ik_limits.parameter_tolerance = options.parameter_tolerance;
  ik_limits.linear_solver = options.ik_linear_solver == "dense_qr"
                                ? IkLinearSolver::kDenseQr
                                : IkLinearSolver::kDenseNormalCholesky;
  const StaticScaling scaling =
      ScaleOnStaticFrames(model, tracks, gauge, held, ik_limits, options, progress, &fit,
                          &iterations);

  // 4. Per-frame IK, then the unfitted frames.
  const IkTotals ik =
      SweepIk(model, tracks, scaling, held, ik_limits, options, progress, &fit, &iterations);
  const bool converged = scaling.scaled.converged && ik.not_converged == 0;
  const int interpolated = InterpolateUnfittedFrames(options.max_gap_frames, &fit);
  int valid = 0, failed = 0;
  for (PointStatus s : fit.frame_status) {
    valid += s == PointStatus::kValid;
    failed += s == PointStatus::kFailed;
  }

  fit.summary.iterations = iterations;
  fit.summary.initial_cost = ik.initial_cost;
  fit.summary.final_cost = ik.final_cost;
  fit.summary.converged = converged;
  fit.summary.solves = ik.solves + 1;
  fit.summary.solves_not_converged = ik.not_converged + (scaling.scaled.converged ? 0 : 1);
  // The strength of the fit at the marker noise it actually has.
  const double marker_sigma_m = MarkerResidualSigma(model, fit, tracks.targets);
  if (marker_sigma_m > 0) observability.marker_sigma_m = marker_sigma_m;
  fit.observability = AnalyzeObservability(model, gauge, fit.coordinates, fit.frame_status,
                                           fit.scales, fit.offsets, tracks.usable, observability);
  fit.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const SolveOutcome& scaled = scaling.scaled;
  fit.summary.message = StrCat(
      "frames: valid ", valid, ", interpolated ", interpolated, ", failed ", failed, " of ", T,
      "; ", tracks.filled, " marker points filled over gaps; scaled on ", scaling.statics.size(),
      " static frames (", scaled.converged ? "converged" : "not converged", ", cost ",
      scaled.initial_cost, " -> ", scaled.final_cost, "); ", ik.not_converged, " of ", ik.solves,
      " IK frames did not converge (iteration limit ", options.ik_max_iterations, ")");
  return fit;
}

TwoStageMethod::TwoStageMethod(const TwoStageOptions& options) : options_(options) {
  CheckCombined(options_);
}

std::string TwoStageFitKey(const TwoStageOptions& options) {
  return "two_stage_fit\n" + TwoStageOptions::Fields().Dump(options).ToYaml();
}

std::shared_ptr<const ModelFit> CachedTwoStageFit(const MethodInput& input,
                                                  const TwoStageOptions& options) {
  if (!input.observations || !input.rig || !input.model)
    HB_THROW("two_stage: needs observations, a camera rig and a kinematic model");
  return CachedIntermediate<ModelFit>(
      input, TwoStageFitKey(options),
      [&] {
        return FitTwoStage(*input.observations, *input.rig, *input.model, options, input.progress);
      });
}

Reconstruction TwoStageMethod::Reconstruct(const MethodInput& input) const {
  if (!input.observations) HB_THROW("two_stage: no observations given");
  if (!input.rig) HB_THROW("two_stage: no camera rig given");
  if (!input.model) HB_THROW("two_stage: no kinematic model given (the method needs one)");
  return ModelFitToReconstruction(*input.model, input.observations->keypoints(),
                                  *CachedTwoStageFit(input, options_));
}

}  // namespace hb
