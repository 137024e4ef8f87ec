// Speed (and accuracy) of the B-spline end-to-end fit on a 30 s trial: 900
// frames, the flir8 rig (8 cameras), 28 keypoints, the rtm_hand5 error model
// at 3 px mean end-point error (heavy tails, outliers, swaps, dropouts and
// occlusion included), initialised from the two-stage fit.
// Target (issue 5): under 20 s wall on the 2-core machine, against the paper's
// 40,000 iterations at 150 it/s on a GPU = 267 s.
//
//   build/bench/bench_end_to_end --benchmark_filter=BSpline
//
// BM_TwoStageInit: the initialisation alone.
// BM_EndToEndBSpline/<knots>/<compress>/<cholmod>/<adaptive>: FitBSplineTrajectory from that
// initialisation with knot spacing <knots> frames, residual compression on (1) or off (0), CHOLMOD
// (1) or Eigen's sparse Cholesky (0), the Huber threshold scaled to the initial errors (1, the
// plugin's default) or the paper's 1 px (0); the other solver settings at their defaults.
// BM_EndToEndBSplineClippedSteps: the reference for the defaults, the bounds as before
// 2026-12-22 (one Ceres solve whose steps are clipped to the joint limits, max_bound_solves 0,
// function tolerance 1e-6).
// BM_EndToEndBSplinePreviousDefaults: the settings before the adaptive threshold.
// BM_EndToEndGrowth/<frames>/<cameras>/<window>: the default fit (from two-stage) on a trial of
// that many frames, on the flir8 rig (8) or a ring of 4 or 16 cameras with flir8's lens model, to
// state how time grows with trial length and cameras; window > 0 fits in windows of that many
// frames (window_frames) and overlap > 0 sets window_overlap_frames.
// BM_EndToEndMethod: the whole plugin (initialisation included). Counters: mpjpe_mm (true mean 3D
// marker error of the fit), init_mpjpe_mm (of the two-stage fit), lm_iterations, paper_ratio (267 s
// / wall seconds of one fit), huber_px.

#include <benchmark/benchmark.h>

#include "core/random.h"
#include "experiments/bench/bench_fixture.h"
#include "methods/end_to_end.h"
#include "methods/reprojection_objective.h"
#include "methods/two_stage.h"
#include "synthetic/rigs.h"
#include "synthetic/trial.h"

namespace hb {
namespace {

constexpr double kPaperSeconds = 40000.0 / 150.0;

// rtm_hand5 at 3 px mean end-point error.
SyntheticErrorOptions DetectorOptions() {
  SyntheticErrorOptions o = SyntheticErrorPreset("rtm_hand5");
  o.epe_px = 3;
  return o;
}

struct Fixture {
  const KinematicModel& model = bench::ShippedModel();
  Trial trial = bench::Flir8Trial("A", 30, 30, 7);
  Observations2D observations = bench::Detect(trial, DetectorOptions(), DeriveSeed(7, 1));
  ModelFit init = FitTwoStage(observations, trial.rig, model, TwoStageOptions());
  // Mean 3D marker error against the ground truth, millimetres (frames that
  // are not failed).
  double MpjpeMm(const ModelFit& fit) const {
    return bench::MarkerMpjpeMm(model, trial.keypoints, fit, *trial.ground_truth);
  }
};

const Fixture& F() {
  static const Fixture* f = new Fixture();
  return *f;
}

void BM_TwoStageInit(benchmark::State& state) {
  const Fixture& f = F();
  for (auto _ : state) {
    ModelFit fit = FitTwoStage(f.observations, f.trial.rig, f.model, TwoStageOptions());
    benchmark::DoNotOptimize(fit.coordinates.data());
  }
  state.counters["mpjpe_mm"] = f.MpjpeMm(f.init);
  state.SetLabel("900 frames, 8 cameras, 28 keypoints, 3 px");
}
BENCHMARK(BM_TwoStageInit)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// The objective with the Huber threshold of EndToEndOptions: adaptive (the
// plugin's default, from the initial fit's errors) or the paper's fixed 1 px.
ReprojectionObjectiveOptions Objective(const Fixture& f, bool adaptive) {
  EndToEndOptions options;
  if (!adaptive) options.huber_median_factor = 0;
  return options.ObjectiveFor(f.observations, f.trial.rig, f.model, f.init);
}

void Report(benchmark::State& state, const Fixture& f, const ModelFit& fit, double huber_px) {
  state.counters["mpjpe_mm"] = f.MpjpeMm(fit);
  state.counters["init_mpjpe_mm"] = f.MpjpeMm(f.init);
  state.counters["lm_iterations"] = fit.summary.iterations;
  state.counters["paper_ratio"] = kPaperSeconds / fit.summary.seconds;
  state.counters["final_cost"] = fit.summary.final_cost;
  state.counters["huber_px"] = huber_px;
  state.SetLabel(fit.summary.converged ? "converged" : "not converged");
}

// Times FitBSplineTrajectory from the two-stage fit and reports its counters.
void RunFit(benchmark::State& state, const Fixture& f, const ReprojectionObjectiveOptions& objective,
            const BSplineTrajectoryOptions& options) {
  ModelFit fit;
  for (auto _ : state) {
    fit = FitBSplineTrajectory(f.observations, f.trial.rig, f.model, f.init, objective, options);
    benchmark::DoNotOptimize(fit.coordinates.data());
  }
  Report(state, f, fit, objective.huber_px);
}

// FitBSplineTrajectory at the default solver settings, from the two-stage fit.
void BM_EndToEndBSpline(benchmark::State& state) {
  const Fixture& f = F();
  BSplineTrajectoryOptions options;
  options.knot_spacing_frames = static_cast<double>(state.range(0));
  options.compress_residuals = state.range(1) != 0;
  options.sparse_library = state.range(2) ? "suite_sparse" : "eigen_sparse";
  const ReprojectionObjectiveOptions objective = Objective(f, state.range(3) != 0);
  RunFit(state, f, objective, options);
}
BENCHMARK(BM_EndToEndBSpline)
    ->ArgNames({"knots", "compress", "cholmod", "adaptive_huber"})
    ->Args({5, 1, 0, 1})  // the defaults
    ->Args({5, 1, 1, 1})
    ->Args({5, 0, 0, 1})
    ->Args({3, 1, 0, 1})
    ->Args({8, 1, 0, 1})
    ->Args({5, 1, 0, 0})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

// The reference in the same run: the bounds handled by Ceres alone, as
// before the active set (and Ceres's default function tolerance).
void BM_EndToEndBSplineClippedSteps(benchmark::State& state) {
  const Fixture& f = F();
  BSplineTrajectoryOptions options;
  options.max_bound_solves = 0;
  options.function_tolerance = 1e-6;
  RunFit(state, f, Objective(f, true), options);
}
BENCHMARK(BM_EndToEndBSplineClippedSteps)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// The defaults before the adaptive Huber threshold (knots every 3 frames,
// Huber 1 px, at most 30 iterations, function tolerance 1e-4, clipped steps).
void BM_EndToEndBSplinePreviousDefaults(benchmark::State& state) {
  const Fixture& f = F();
  BSplineTrajectoryOptions options;
  options.max_bound_solves = 0;
  options.knot_spacing_frames = 3;
  options.max_iterations = 30;
  options.function_tolerance = 1e-4;
  const ReprojectionObjectiveOptions objective = Objective(f, false);
  RunFit(state, f, objective, options);
}
BENCHMARK(BM_EndToEndBSplinePreviousDefaults)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

// The whole `end_to_end` plugin as the runner calls it: two-stage
// initialisation, adaptive Huber threshold, B-spline fit, reconstruction.
void BM_EndToEndMethod(benchmark::State& state) {
  const Fixture& f = F();
  const EndToEndMethod method{EndToEndOptions()};
  MethodInput input;
  input.observations = &f.observations;
  input.rig = &f.trial.rig;
  input.model = &f.model;
  double seconds = 0;
  Reconstruction r;
  for (auto _ : state) {
    r = method.Reconstruct(input);
    seconds = r.summary.seconds;
    benchmark::DoNotOptimize(r.keypoints_in_world.at(0, 0).data());
  }
  state.counters["paper_ratio"] = kPaperSeconds / seconds;
  state.counters["lm_iterations"] = r.summary.iterations;
  state.SetLabel(r.summary.converged ? "converged" : "not converged");
}
BENCHMARK(BM_EndToEndMethod)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// A trial of `frames` frames (30 fps, letter A, seed 7) on `cameras` cameras
// (flir8 for 8, else a ring with flir8's lens model), its rtm_hand5
// detections and two-stage fit.
struct GrowthFixture {
  Rig rig;
  Trial trial;
  Observations2D observations;
  ModelFit init;
  GrowthFixture(int frames, int cameras) {
    if (cameras == 8) {
      rig = bench::Flir8Rig();
    } else {
      RigPresetOptions o;
      o.preset = "ring";
      o.num_cameras = cameras;
      o.lens_model = "OPENCV8";
      rig = MakeRig(o).rig;
    }
    trial = GenerateSyntheticTrial(bench::ShippedModel(), bench::ShippedMarkerMap(), rig,
                                   bench::TrialOptions("A", frames / 30.0, 30, 7))
                .trial;
    observations = bench::Detect(trial, DetectorOptions(), DeriveSeed(7, 1));
    init = FitTwoStage(observations, trial.rig, bench::ShippedModel(), TwoStageOptions());
  }
};

void BM_EndToEndGrowth(benchmark::State& state) {
  const GrowthFixture f(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const KinematicModel& model = bench::ShippedModel();
  EndToEndOptions e2e;
  e2e.bspline.window_frames = static_cast<double>(state.range(2));
  if (state.range(3) > 0) e2e.bspline.window_overlap_frames = static_cast<double>(state.range(3));
  const ReprojectionObjectiveOptions objective = e2e.ObjectiveFor(f.observations, f.trial.rig, model, f.init);
  ModelFit fit;
  for (auto _ : state) {
    fit = FitBSplineTrajectory(f.observations, f.trial.rig, model, f.init, objective, e2e.bspline);
    benchmark::DoNotOptimize(fit.coordinates.data());
  }
  state.counters["mpjpe_mm"] = bench::MarkerMpjpeMm(model, f.trial.keypoints, fit, *f.trial.ground_truth);
  state.counters["init_mpjpe_mm"] = bench::MarkerMpjpeMm(model, f.trial.keypoints, f.init, *f.trial.ground_truth);
  state.counters["lm_iterations"] = fit.summary.iterations;
  state.counters["s_per_1000_frames"] = fit.summary.seconds * 1000.0 / static_cast<double>(state.range(0));
  state.SetLabel(fit.summary.converged ? "converged" : "not converged");
}
BENCHMARK(BM_EndToEndGrowth)
    ->ArgNames({"frames", "cameras", "window", "overlap"})
    ->Args({300, 8, 0, 0})
    ->Args({900, 8, 0, 0})
    ->Args({1800, 8, 0, 0})
    ->Args({3600, 8, 0, 0})
    ->Args({900, 4, 0, 0})
    ->Args({900, 16, 0, 0})
    ->Args({1800, 8, 900, 0})
    ->Args({3600, 8, 900, 0})
    ->Args({1800, 8, 900, 300})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace
}  // namespace hb

BENCHMARK_MAIN();
