// Speed and accuracy of the `two_stage` method (methods/two_stage.h) on a
// 10 s synthetic trial: 300 frames, the flir8 rig (8 cameras), 28 keypoints,
// task A, one subject (scaled, with marker offsets).
// Target (experiments of 80 trials x 300 frames on 2 cores): well under 1 s
// per 300-frame trial on one core.
//
//   build/bench/bench_two_stage
//
// BM_TwoStage/detected:0: exact projections of the ground truth (every
// camera, every keypoint, confidence 0.9); detected:1: the rtm_hand5 error
// model (heavy tails, outliers, swaps, dropouts, occlusion). settings:0 the
// defaults, settings:1 the reference (the defaults before 2026-12-22),
// settings:2 and 3 one of the two changes each (Settings below). Counters:
// mpjpe_mm (true mean 3D marker error over frames that are not failed),
// scale_error_pct (mean |s - s_true| / s_true), ms_per_frame (CPU),
// valid_frames, lm_iterations (summed over every solve), not_converged
// (solves stopped by their iteration limit).

#include <benchmark/benchmark.h>

#include <cmath>
#include <ctime>
#include <string>

#include "core/random.h"
#include "experiments/bench/bench_fixture.h"
#include "methods/two_stage.h"

namespace hb {
namespace {

struct Fixture {
  Trial trial = bench::Flir8Trial("A", 10, 30, 11);
  Observations2D exact = bench::ProjectedGroundTruth(trial, 0.9);
  Observations2D detected =
      bench::Detect(trial, SyntheticErrorPreset("rtm_hand5"), DeriveSeed(11, 1));
  double MpjpeMm(const ModelFit& fit) const {
    return bench::MarkerMpjpeMm(bench::ShippedModel(), trial.keypoints, fit, *trial.ground_truth);
  }
  double ScaleErrorPct(const ModelFit& fit) const {
    const std::vector<double>& s = trial.ground_truth->scales;
    double sum = 0;
    for (size_t g = 0; g < s.size(); ++g) sum += std::abs(fit.scales[g] - s[g]) / s[g];
    return s.empty() ? 0 : 100 * sum / s.size();
  }
};

const Fixture& F() {
  static const Fixture* f = new Fixture();
  return *f;
}

// The settings of a row: 0 the defaults (IK by DENSE_NORMAL_CHOLESKY,
// tolerances 1e-6); 1 the reference, the defaults before 2026-12-22 (IK by
// DENSE_QR, tolerances 1e-10); 2 and 3 one change each (the reference's
// tolerances with the new solver, the new tolerances with DENSE_QR), to
// tell the two gains apart.
TwoStageOptions Settings(int settings) {
  TwoStageOptions o;
  if (settings == 1 || settings == 2) {
    o.function_tolerance = 1e-10;
    o.parameter_tolerance = 1e-10;
  }
  if (settings == 1 || settings == 3) o.ik_linear_solver = "dense_qr";
  return o;
}

const char* SettingsLabel(int settings) {
  switch (settings) {
    case 0: return "defaults";
    case 1: return "reference: dense_qr, tolerances 1e-10";
    case 2: return "dense_normal_cholesky, tolerances 1e-10";
    default: return "dense_qr, default tolerances";
  }
}

void BM_TwoStage(benchmark::State& state) {
  const Fixture& f = F();
  const Observations2D& obs = state.range(0) ? f.detected : f.exact;
  const TwoStageOptions options = Settings(static_cast<int>(state.range(1)));
  ModelFit fit;
  double cpu_s = 0;
  for (auto _ : state) {
    const std::clock_t start = std::clock();
    fit = FitTwoStage(obs, f.trial.rig, bench::ShippedModel(), options);
    cpu_s += static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC;
    benchmark::DoNotOptimize(fit.coordinates.data());
  }
  int valid = 0;
  for (PointStatus s : fit.frame_status) valid += s == PointStatus::kValid;
  state.counters["mpjpe_mm"] = f.MpjpeMm(fit);
  state.counters["scale_error_pct"] = f.ScaleErrorPct(fit);
  state.counters["ms_per_frame"] =
      1e3 * cpu_s / (static_cast<double>(state.iterations()) * obs.num_frames());
  state.counters["valid_frames"] = valid;
  state.counters["lm_iterations"] = fit.summary.iterations;
  state.counters["not_converged"] = fit.summary.solves_not_converged;
  state.SetLabel(std::string(state.range(0) ? "rtm_hand5" : "exact") + ", 300 frames, " +
                 SettingsLabel(static_cast<int>(state.range(1))));
}
BENCHMARK(BM_TwoStage)
    ->ArgNames({"detected", "settings"})
    ->ArgsProduct({{0, 1}, {0, 1, 2, 3}})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hb

BENCHMARK_MAIN();
