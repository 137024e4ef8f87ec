// Speed of the `end_to_end` MLP trajectory (methods/mlp_trajectory.h,
// docs/methods/end_to_end_mlp.md): AdamW iterations per second on the
// reprojection objective at the CPU default size and at the paper's size
// (F.5: 128..4096 widths; "more than 150 iterations a second for a single
// trajectory of 30 seconds" on an A6000), single-threaded.
//
//   build/bench/bench_end_to_end_mlp                                   # all
//   build/bench/bench_end_to_end_mlp --benchmark_filter=Iteration      # iterations/s only
//
// Data: a synthetic task-A trial of the shipped model on the flir8 rig (8
// cameras, OPENCV8, 30 fps), every keypoint projected exactly through every
// camera plus 1 px Gaussian noise, confidence 0.9 (no occlusion: every
// detection is a term, the most work per iteration). The init is the ground
// truth moved by 3 degrees / 1 cm per coordinate (timing only; the method
// itself never sees ground truth).
//
// BM_MlpIteration/<frames>/<size>: one AdamW iteration = MLP forward, output
// map, kinematics with Jacobians, projections with gradients, backward pass,
// AdamW update (size 0: the CPU default, 1: the paper preset).
// BM_MlpNetworkOnly/<frames>/<size>: the MLP forward + backward alone (the
// part the paper's GPU accelerates). BM_MlpFit/300/...: whole fits
// (pretraining + iterations) of a 10 s, 300-frame trial.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <map>
#include <memory>
#include <random>

#include "experiments/bench/bench_fixture.h"
#include "methods/mlp_trajectory.h"
#include "methods/reprojection_objective.h"

namespace hb {
namespace {

struct Data {
  Observations2D observations;
  ModelFit init;
  MarkerPoints truth_markers;  // [T*M x 3], model marker order
  double truth_objective = 0;  // objective of the ground truth itself (noise floor)
};

// Cached per frame count (the trial takes a moment to generate).
const Data& MakeData(int num_frames) {
  static std::map<int, std::unique_ptr<Data>> cache;
  std::unique_ptr<Data>& d = cache[num_frames];
  if (d) return *d;
  d = std::make_unique<Data>();
  const Trial trial = bench::Flir8Trial("A", num_frames / 30.0, 30, 3, /*occlusion=*/false);
  const GroundTruth& gt = *trial.ground_truth;
  const Rig& rig = bench::Flir8Rig();
  const KinematicModel& model = bench::ShippedModel();
  const int T = gt.keypoints_in_world.num_frames();
  const int C = static_cast<int>(rig.size());
  const int J = trial.keypoints.size();
  d->observations = Observations2D(T, C, trial.keypoints, 30);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0, 1);
  for (int t = 0; t < T; ++t)
    for (int c = 0; c < C; ++c)
      for (int j = 0; j < J; ++j) {
        const Eigen::Vector2d p = rig[c].Project(gt.keypoints_in_world.at(t, j));
        d->observations.Set(t, c, j, p[0] + noise(rng), p[1] + noise(rng), 0.9);
      }
  const int Q = model.num_coordinates();
  d->init.coordinates.resize(T, Q);
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < Q; ++i) {
      const Coordinate& c = model.coordinates()[i];
      double q =
          gt.JointAngle(t, i) + (i % 2 ? 1 : -1) * (c.unit == CoordinateUnit::kMetre ? 0.01 : 0.05);
      if (c.limited) q = std::clamp(q, c.lower, c.upper);
      d->init.coordinates(t, i) = q;
    }
  d->init.scales = model.UnitScales();
  d->init.offsets = model.ZeroOffsets();
  d->init.frame_status.assign(T, PointStatus::kValid);
  ModelFit truth = d->init;
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < Q; ++i) truth.coordinates(t, i) = gt.JointAngle(t, i);
  for (int g = 0; g < model.num_scales(); ++g) truth.scales[g] = gt.scales[g];
  const std::vector<int> marker = MarkerIndexForKeypoints(model, trial.keypoints);
  for (int j = 0; j < J; ++j)
    if (marker[j] >= 0)
      for (int k = 0; k < 3; ++k) truth.offsets(marker[j], k) = gt.marker_offsets_m[j * 3 + k];
  d->truth_markers = model.MarkersBatch(truth.coordinates, truth.scales, truth.offsets);
  d->truth_objective = EvaluateReprojectionObjective(d->observations, rig, model, truth, {}).total;
  return *d;
}

MlpTrajectoryOptions Size(int64_t size) {
  return size == 0 ? MlpTrajectoryOptions() : MlpTrajectoryOptions::PaperPreset();
}

void BM_MlpIteration(benchmark::State& state) {
  const int frames = static_cast<int>(state.range(0));
  const MlpTrajectoryOptions options = Size(state.range(1));
  const Data& d = MakeData(frames);
  MlpTrajectoryProblem problem(d.observations, bench::Flir8Rig(), bench::ShippedModel(), d.init, {},
                               options, 1);
  Eigen::VectorXd x = problem.parameters();
  Eigen::VectorXd gradient;
  AdamWState adam;
  for (auto _ : state) {
    const double loss = problem.Objective(&gradient);
    benchmark::DoNotOptimize(loss);
    AdamWStep(gradient, problem.decay_mask(), options.learning_rate_initial, options, &adam, &x);
    problem.set_parameters(x);
  }
  state.counters["iterations_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["network_parameters"] = problem.num_network_parameters();
  state.SetLabel(state.range(1) == 0 ? "default" : "paper");
}
BENCHMARK(BM_MlpIteration)
    ->Args({900, 0})
    ->Args({300, 0})
    ->Args({30, 1})
    ->Args({900, 1})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

void BM_MlpNetworkOnly(benchmark::State& state) {
  const int frames = static_cast<int>(state.range(0));
  const MlpTrajectoryOptions options = Size(state.range(1));
  Mlp mlp(2 * options.encoding_frequencies, options.hidden_widths,
          bench::ShippedModel().num_coordinates());
  const Eigen::VectorXd p = mlp.Initialize(Eigen::VectorXd::Zero(mlp.num_outputs()), 1);
  const Eigen::MatrixXd encoding =
      PositionalEncoding(PrescaledTime(MakeData(frames).observations.timestamps_s()),
                         EncodingFrequencies(options.encoding_frequencies, frames));
  const Eigen::MatrixXd doutputs = Eigen::MatrixXd::Constant(mlp.num_outputs(), frames, 1e-3);
  Eigen::VectorXd gradient = Eigen::VectorXd::Zero(mlp.num_parameters());
  for (auto _ : state) {
    benchmark::DoNotOptimize(mlp.Forward(p, encoding).data());
    mlp.Backward(p, doutputs, &gradient);
  }
  state.counters["passes_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(state.range(1) == 0 ? "default" : "paper");
}
BENCHMARK(BM_MlpNetworkOnly)
    ->Args({900, 0})
    ->Args({300, 0})
    ->Args({900, 1})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// Whole fits, for the choice of the default: arg 1 picks the widths (0: the
// default, 1: 64,64, 2: 256,256,256, 3: 128,128), arg 2 the iterations (the
// pretraining stays the default's). Counters: objective before / after, the
// ground truth's objective (the noise floor) and the mean 3D marker error
// against the ground truth, mm.
void BM_MlpFit(benchmark::State& state) {
  const int frames = static_cast<int>(state.range(0));
  const Data& d = MakeData(frames);
  MlpTrajectoryOptions options;
  const std::vector<std::vector<int>> widths = {
      options.hidden_widths, {64, 64}, {256, 256, 256}, {128, 128}};
  options.hidden_widths = widths.at(state.range(1));
  options.iterations = static_cast<int>(state.range(2));
  ModelFit fit;
  for (auto _ : state)
    fit = FitMlpTrajectory(d.observations, bench::Flir8Rig(), bench::ShippedModel(), d.init, {},
                           options, 1);
  const MarkerPoints markers =
      bench::ShippedModel().MarkersBatch(fit.coordinates, fit.scales, fit.offsets);
  const MarkerPoints init_markers =
      bench::ShippedModel().MarkersBatch(d.init.coordinates, d.init.scales, d.init.offsets);
  state.counters["initial_objective"] = fit.summary.initial_cost;
  state.counters["final_objective"] = fit.summary.final_cost;
  state.counters["truth_objective"] = d.truth_objective;
  state.counters["init_error_mm"] = 1e3 * (init_markers - d.truth_markers).rowwise().norm().mean();
  state.counters["fit_error_mm"] = 1e3 * (markers - d.truth_markers).rowwise().norm().mean();
}
BENCHMARK(BM_MlpFit)
    ->Args({300, 0, 2000})
    ->Args({300, 0, 1000})
    ->Args({300, 1, 2000})
    ->Args({300, 2, 2000})
    ->Args({300, 3, 2000})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

}  // namespace
}  // namespace hb

BENCHMARK_MAIN();
