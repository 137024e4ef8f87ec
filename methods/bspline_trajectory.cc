#include "methods/bspline_trajectory.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

#include "core/error.h"
#include "methods/bspline_problem.h"
#include "methods/model_fit.h"
#include "methods/solver_progress.h"

namespace hb {

using bspline_internal::BSplineProblem;
using bspline_internal::ControlRange;
using bspline_internal::CountBSplineBlocks;
using bspline_internal::SplineWindow;

double EstimateBSplineProblemBytes(const Observations2D& observations, const KinematicModel& model,
                                   const ReprojectionObjectiveOptions& objective) {
  return static_cast<double>(CountBSplineBlocks(observations, model, objective)) *
         kBSplineBytesPerBlock;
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
  if (rig.size() < 2) HB_THROW("end_to_end: needs at least 2 cameras, the rig has ", rig.size());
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
                "stop when the max-norm of the projected gradient is below this", Rule::Positive())
           .Add("compress_residuals", &O::compress_residuals, "",
                "compress each (frame, keypoint) block's rows to 4 (exact for the "
                "Gauss-Newton model)")
           .Add("init_smoothing", &O::init_smoothing, "",
                "second-difference smoothing of the initial control-point fit", Rule::NonNegative())
           .Add("linear_solver", &O::linear_solver, "", "linear solver of the LM steps",
                Rule::OneOf({"sparse_normal_cholesky", "sparse_schur"}))
           .Add("sparse_library", &O::sparse_library, "",
                "sparse Cholesky library, eigen_sparse (single-threaded) or suite_sparse",
                Rule::OneOf({"eigen_sparse", "suite_sparse"}))
           .Add("min_scale", &O::min_scale, "", "lower bound of every scale", Rule::Positive())
           .Add("max_scale", &O::max_scale, "", "upper bound of every scale", Rule::Positive())
           .Add("window_frames", &O::window_frames, "frames",
                "0: fit the whole trial in one problem; > 0: a longer trial is fitted in "
                "consecutive windows of this many frames (the subject fitted first, on a sample "
                "spread "
                "over the trial)",
                Rule::NonNegative())
           .Add("window_overlap_frames", &O::window_overlap_frames, "frames",
                "frames a window refits of the previous one (with window_frames)",
                Rule::NonNegative())
           .Add("max_memory_gb", &O::max_memory_gb, "GB",
                "largest problem the fit builds (estimated from its blocks); a longer trial is "
                "an error",
                Rule::Positive())
           .Add("num_threads", &O::num_threads, "",
                "solver threads; 1 = bit-reproducible, > 1 is faster but not", Rule::AtLeast(1));
  return *f;
}

void BSplineTrajectoryOptions::Check() const {
  Fields().Check(*this);
  if (window_frames > 0 && !(window_frames >= window_overlap_frames + 2 * knot_spacing_frames))
    HB_THROW(
        "BSplineTrajectoryOptions::window_frames = ", window_frames,
        ", window_overlap_frames = ", window_overlap_frames,
        ", knot_spacing_frames = ", knot_spacing_frames,
        ". Violated constraint: window_frames >= window_overlap_frames + 2 x knot_spacing_frames");
  if (!(min_scale < max_scale))
    HB_THROW("BSplineTrajectoryOptions::min_scale = ", min_scale, ", max_scale = ", max_scale,
             ". Violated constraint: min_scale < max_scale");
}

UniformCubicBSpline TrialSpline(const std::vector<double>& timestamps_s,
                                double knot_spacing_frames) {
  const int T = static_cast<int>(timestamps_s.size());
  if (T < kMinFramesForSpline)
    HB_THROW("end_to_end (bspline): the trial has ", T,
             " frames; the cubic B-spline needs at least ", kMinFramesForSpline);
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
  solver.linear_solver_type =
      options.linear_solver == "sparse_schur" ? ceres::SPARSE_SCHUR : ceres::SPARSE_NORMAL_CHOLESKY;
  solver.sparse_linear_algebra_library_type =
      options.sparse_library == "suite_sparse" ? ceres::SUITE_SPARSE : ceres::EIGEN_SPARSE;
  if (options.linear_solver == "sparse_schur") {
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (double* block : problem->blocks())
      ordering->AddElementToGroup(block, problem->IsOffsetBlock(block) ? 0 : 1);
    solver.linear_solver_ordering = ordering;
  }
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = options.function_tolerance;
  solver.parameter_tolerance = options.parameter_tolerance;
  solver.gradient_tolerance = options.gradient_tolerance;
  solver.num_threads = options.num_threads;
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
  return solver;
}

// What SolveWithBounds did.
struct BoundedSolve {
  ceres::Solver::Summary last;  // the last solve's summary
  int iterations = 0;           // over all solves
  double initial_cost = 0;      // before the first solve
  int solves = 0;
  int bounds_held = 0;  // entries held on their bound at the end
  bool active_set_stable = false;
  bool converged() const {
    return active_set_stable && last.termination_type == ceres::CONVERGENCE;
  }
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
  int windows_not_converged = 0;  // with the subject sample's solve
  int sample_ranges = 0;          // of the subject sample (windows only)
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
    const bool negligible =
        out.solves > 1 && out.last.initial_cost - out.last.final_cost <=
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
    if (c.limited)
      fit.coordinates.col(i) = fit.coordinates.col(i).cwiseMax(c.lower).cwiseMin(c.upper);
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
    fit.frame_status[t] =
        solved.frame_has_data[t] ? PointStatus::kValid : PointStatus::kInterpolated;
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
      solved.sample_ranges == 0
          ? std::string()
          : StrCat("; the subject fitted on a sample of ", solved.sample_ranges,
                   " ranges spread over the trial, then ", solved.windows,
                   " windows (sample and windows: ", solved.windows_not_converged,
                   " not converged)");
  fit.summary.message = StrCat(
      "bspline: ", spline.num_control_points(), " control points x ", fit.coordinates.cols(),
      " coordinates, ", solved.num_detections, " (frame, keypoint) blocks; ", valid, " valid and ",
      T - valid, " interpolated frames",
      usable_solution ? "" : " (solution unusable: every frame failed)", windows, "; ",
      solved.solves, " solve(s), ", solved.bounds_held, " bounded entries held on their bound",
      solved.windows_not_converged == 0 ? "" : " (not converged)",
      "; ceres (last solve): ", solved.ceres_report);
  return fit;
}

// Control points of a window: window_frames / knot spacing + 3.
int WindowControlPoints(const BSplineTrajectoryOptions& o) {
  return static_cast<int>(std::ceil(o.window_frames / o.knot_spacing_frames)) + 3;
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
  for (const ControlRange& r : window.ranges) {
    const int first = window.hold_start ? r.begin + 3 : r.begin;
    const int end = std::min(r.end, spline.num_control_points());
    if (end > first)
      solved->control.middleRows(first, end - first) = control.middleRows(first, end - first);
  }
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
// spacing control points before the previous one ends, with the subject held
// (SubjectSample fits it).
std::vector<SplineWindow> Windows(const UniformCubicBSpline& spline,
                                  const BSplineTrajectoryOptions& o) {
  const int n = spline.num_control_points();
  const int size = WindowControlPoints(o);
  const int overlap =
      3 + static_cast<int>(std::ceil(o.window_overlap_frames / o.knot_spacing_frames));
  std::vector<SplineWindow> windows;
  for (int begin = 0;;) {
    SplineWindow w;
    w.ranges = {{begin, std::min(begin + size, n)}};
    w.hold_start = !windows.empty();
    w.hold_subject = true;
    windows.push_back(w);
    if (w.ranges[0].end >= n) break;
    begin = w.ranges[0].end - overlap;
  }
  return windows;
}

// The problem that fits the subject of a windowed fit: one range of control
// points in the middle of each window, as many in all as one window has
// (at least kMinSampleControlPoints per range), so that the scales and
// offsets see the whole trial, not its first window, at a window's memory.
std::vector<ControlRange> SubjectSample(const std::vector<SplineWindow>& windows, int n,
                                        const BSplineTrajectoryOptions& o) {
  constexpr int kMinSampleControlPoints = 8;
  const int k = static_cast<int>(windows.size());
  const int length = std::max(kMinSampleControlPoints, WindowControlPoints(o) / k);
  std::vector<ControlRange> ranges;
  for (const SplineWindow& w : windows) {
    const ControlRange& r = w.ranges[0];
    const int begin = std::max(0, std::min((r.begin + r.end - length) / 2, n - length));
    ranges.push_back({begin, std::min(n, begin + length)});
  }
  return ranges;
}

}  // namespace

ModelFit FitBSplineTrajectory(const Observations2D& observations, const Rig& rig,
                              const KinematicModel& model, const ModelFit& init,
                              const ReprojectionObjectiveOptions& objective,
                              const BSplineTrajectoryOptions& options, ProgressSink* progress) {
  const auto start = std::chrono::steady_clock::now();
  objective.Check();
  options.Check();
  CheckTrajectoryFitInput(observations, rig);
  const UniformCubicBSpline spline =
      TrialSpline(observations.timestamps_s(), options.knot_spacing_frames);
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
  const bool windowed =
      options.window_frames > 0 && observations.num_frames() > options.window_frames;
  const std::vector<SplineWindow> windows =
      windowed ? Windows(spline, options) : std::vector<SplineWindow>{SplineWindow()};
  solved.windows = static_cast<int>(windows.size());
  if (windowed) {
    // The subject first, on a sample spread over the trial; the windows hold
    // it. Only the sample's parameters and solver counts are kept: the
    // windows count the blocks and frames, and refit the sample's curve.
    SplineWindow sample;
    sample.ranges = SubjectSample(windows, spline.num_control_points(), options);
    SolvedParameters fitted = solved;
    SolveWindow(observations, rig, model, spline, objective, options, held, held_scales, sample,
                progress, "bspline: LM, subject sample", &fitted);
    solved.control = fitted.control;
    solved.scales = fitted.scales;
    solved.offsets = fitted.offsets;
    solved.iterations = fitted.iterations;
    solved.solves = fitted.solves;
    solved.usable = fitted.usable;
    solved.windows_not_converged = fitted.windows_not_converged;
    solved.sample_ranges = static_cast<int>(sample.ranges.size());
  }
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
      fit.summary.final_cost =
          EvaluateReprojectionObjective(observations, rig, model, fit, objective).total;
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
  objective.Check();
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
