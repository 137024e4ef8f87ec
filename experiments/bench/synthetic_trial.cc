// Speed of synthetic data generation (issue: a 30 s, 8-camera trial with
// occlusion and 5 detectors in under 5 s on the 2-core machine).
//
//   build/bench/bench_synthetic_trial --benchmark_repetitions=3
//
// BM_SyntheticTrial: subject + motion + forward kinematics + occlusion rays of
// one 30 s trial (900 frames) on the flir8 rig. BM_SyntheticTrialWithDetectors:
// the same plus the five detector presets. Reference in the same run:
// BM_ForwardKinematicsOnly, the kinematics part alone.

#include <benchmark/benchmark.h>

#include "core/random.h"
#include "experiments/bench/bench_fixture.h"

namespace hb {
namespace {

SyntheticTrialOptions Options30s(bool occlusion) {
  return bench::TrialOptions("A", 30, 30, 7, occlusion);
}

void BM_SyntheticTrial(benchmark::State& state) {
  const SyntheticTrialOptions o = Options30s(state.range(0) != 0);
  const KinematicModel& model = bench::ShippedModel();  // loaded outside the timed loop
  const MarkerMap& map = bench::ShippedMarkerMap();
  const Rig& rig = bench::Flir8Rig();
  for (auto _ : state) {
    SyntheticTrial t = GenerateSyntheticTrial(model, map, rig, o);
    benchmark::DoNotOptimize(t.trial.ground_truth->keypoints_in_world.data().data());
  }
  state.SetLabel(state.range(0) ? "with occlusion" : "no occlusion");
}
BENCHMARK(BM_SyntheticTrial)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_SyntheticTrialWithDetectors(benchmark::State& state) {
  const SyntheticTrialOptions o = Options30s(true);
  const KinematicModel& model = bench::ShippedModel();
  const MarkerMap& map = bench::ShippedMarkerMap();
  const Rig& rig = bench::Flir8Rig();
  std::vector<SyntheticErrorDetector> detectors;
  for (const std::string& p : SyntheticErrorPresetNames())
    detectors.emplace_back(SyntheticErrorPreset(p));
  for (auto _ : state) {
    SyntheticTrial t = GenerateSyntheticTrial(model, map, rig, o);
    for (size_t d = 0; d < detectors.size(); ++d) {
      Observations2D obs = detectors[d].Detect(bench::DetectorInputFor(t.trial, DeriveSeed(7, d)));
      benchmark::DoNotOptimize(obs.data().data());
    }
  }
  state.SetLabel("30 s, 8 cameras, occlusion, 5 detectors");
}
BENCHMARK(BM_SyntheticTrialWithDetectors)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hb

BENCHMARK_MAIN();
