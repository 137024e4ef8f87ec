// Triangulation speed and the sigma sweep of robust_triangulation
// (docs/performance.md "Triangulation", docs/methods/triangulation.md).
//
//   build/bench/bench_triangulation                 # speed, keypoint-frames/s
//   build/bench/bench_triangulation --sigma_sweep   # accuracy table vs sigma_m
//
// Scene: the flir8 rig (8 cameras, 2048x1536, OPENCV8), 28 keypoints in a
// hand-sized cloud (0.2 m cube) around the rig target, moving from frame to
// frame; 3 px Gaussian noise per axis; 5% outliers (the detection moved in a
// random direction by 10-200 px, confidence drawn lower); detections that
// leave the image are missing. Target: >= 100,000 keypoint-frames/s per core
// for robust_triangulation with 8 cameras.

#include <benchmark/benchmark.h>
#include <glog/logging.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "core/angles.h"
#include "core/keypoint_set.h"
#include "methods/dlt.h"
#include "methods/robust_triangulation.h"
#include "methods/triangulation.h"
#include "synthetic/rigs.h"

namespace hb {
namespace {


struct Scene {
  Rig rig;
  Points3D truth;
  Observations2D observations;
  Observations2D inliers_only;  // outliers removed: the oracle's input
  std::vector<uint8_t> outlier;  // [T][C][J]
};

Scene MakeScene(int num_frames, double noise_px, double outlier_rate, uint64_t seed) {
  Scene s;
  const SyntheticRig rig = MakeRig(RigPresetOptions());
  s.rig = rig.rig;
  const int num_cameras = static_cast<int>(s.rig.size());
  const KeypointSet& keypoints = KeypointSet::ArmHand28();
  const int num_points = keypoints.size();
  s.truth = Points3D(num_frames, num_points);
  s.observations = Observations2D(num_frames, num_cameras, keypoints, rig.fps_hz);
  s.inliers_only = s.observations;
  s.outlier.assign(static_cast<size_t>(num_frames) * num_cameras * num_points, 0);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> cube(-0.1, 0.1);
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> noise(0, noise_px);
  for (int t = 0; t < num_frames; ++t) {
    const Eigen::Vector3d centre =
        rig.target_in_world + Eigen::Vector3d(0.1 * std::sin(2 * kPi * t / 90.0),
                                              0.08 * std::sin(2 * kPi * t / 70.0), 0);
    for (int j = 0; j < num_points; ++j) {
      const Eigen::Vector3d p = centre + Eigen::Vector3d(cube(rng), cube(rng), cube(rng));
      s.truth.at(t, j) = p;
      for (int c = 0; c < num_cameras; ++c) {
        const Camera& cam = s.rig[c];
        Eigen::Vector2d q = cam.Project(p) + Eigen::Vector2d(noise(rng), noise(rng));
        double confidence = 0.6 + 0.4 * unit(rng);
        const bool is_outlier = unit(rng) < outlier_rate;
        if (is_outlier) {
          const double a = 2 * kPi * unit(rng);
          const double r = 10 + 190 * unit(rng);
          q += r * Eigen::Vector2d(std::cos(a), std::sin(a));
          confidence = 0.3 + 0.6 * unit(rng);
        }
        if (!cam.InFront(p) || !cam.InImage(q)) continue;
        s.observations.Set(t, c, j, q[0], q[1], confidence);
        if (!is_outlier) s.inliers_only.Set(t, c, j, q[0], q[1], confidence);
        s.outlier[(static_cast<size_t>(t) * num_cameras + c) * num_points + j] = is_outlier;
      }
    }
  }
  return s;
}

// --- Speed -------------------------------------------------------------------

template <typename MethodT, typename OptionsT>
void BM_Method(benchmark::State& state) {
  const Scene scene = MakeScene(100, 3.0, 0.05, 1);
  OptionsT options;
  options.num_threads = 1;
  const MethodT method(options);
  MethodInput input;
  input.observations = &scene.observations;
  input.rig = &scene.rig;
  for (auto _ : state) {
    Reconstruction r = method.Reconstruct(input);
    benchmark::DoNotOptimize(r.keypoints_in_world.mutable_data().data());
  }
  state.SetItemsProcessed(state.iterations() * scene.observations.num_frames() *
                          scene.observations.num_keypoints());
  state.SetLabel("keypoint-frames, 8 cameras, 1 thread");
}

void BM_Dlt(benchmark::State& state) { BM_Method<DltMethod, DltOptions>(state); }
void BM_RobustTriangulation(benchmark::State& state) {
  BM_Method<RobustTriangulationMethod, RobustTriangulationOptions>(state);
}
BENCHMARK(BM_Dlt)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RobustTriangulation)->Unit(benchmark::kMillisecond);

// The numerical core alone (views already undistorted): what the lens
// unprojection costs is the difference to BM_RobustTriangulation.
void BM_RobustTriangulatePointCore(benchmark::State& state) {
  const Scene scene = MakeScene(20, 3.0, 0.05, 2);
  const ConditionedRig conditioned(scene.rig);
  std::vector<std::vector<TriangulationView>> all;
  for (int t = 0; t < scene.observations.num_frames(); ++t)
    for (int j = 0; j < scene.observations.num_keypoints(); ++j) {
      std::vector<TriangulationView> views;
      GatherViews(scene.observations, scene.rig, t, j, 0, &views);
      all.push_back(views);
    }
  RobustParams params;
  for (auto _ : state)
    for (const auto& views : all) {
      RobustTriangulationResult r = RobustTriangulatePoint(conditioned, views, params);
      benchmark::DoNotOptimize(r.final.point_in_world.data());
    }
  state.SetItemsProcessed(state.iterations() * all.size());
}
BENCHMARK(BM_RobustTriangulatePointCore)->Unit(benchmark::kMillisecond);

// Undistortion of every detection of the scene: Camera::Unproject (Newton on
// the OPENCV8 distortion) against mrcal_unproject, its reference, in the same
// run. Items = detections.
template <bool kMrcal>
void BM_UnprojectDetections(benchmark::State& state) {
  const Scene scene = MakeScene(20, 3.0, 0.05, 2);
  const Observations2D& obs = scene.observations;
  std::vector<std::pair<int, Eigen::Vector2d>> pixels;
  for (int t = 0; t < obs.num_frames(); ++t)
    for (int c = 0; c < obs.num_cameras(); ++c)
      for (int j = 0; j < obs.num_keypoints(); ++j)
        if (!obs.at(t, c, j).IsMissing())
          pixels.emplace_back(c, Eigen::Vector2d(obs.at(t, c, j).u, obs.at(t, c, j).v));
  for (auto _ : state)
    for (const auto& [c, q] : pixels) {
      const Eigen::Vector3d ray =
          kMrcal ? scene.rig[c].UnprojectWithMrcal(q) : scene.rig[c].Unproject(q);
      benchmark::DoNotOptimize(ray.data());
    }
  state.SetItemsProcessed(state.iterations() * pixels.size());
}
void BM_Unproject(benchmark::State& state) { BM_UnprojectDetections<false>(state); }
void BM_UnprojectMrcalReference(benchmark::State& state) { BM_UnprojectDetections<true>(state); }
BENCHMARK(BM_Unproject)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_UnprojectMrcalReference)->Unit(benchmark::kMicrosecond);

// --- Sigma sweep -----------------------------------------------------------------

struct ErrorStats {
  double mean_mm = 0, median_mm = 0, p95_mm = 0, max_mm = 0;
  int valid = 0, total = 0;
};

ErrorStats Stats(const Reconstruction& r, const Points3D& truth) {
  std::vector<double> e;
  ErrorStats s;
  for (int t = 0; t < truth.num_frames(); ++t)
    for (int j = 0; j < truth.num_points(); ++j) {
      ++s.total;
      if (r.status(t, j) != PointStatus::kValid) continue;
      e.push_back(1e3 * (r.keypoints_in_world.at(t, j) - truth.at(t, j)).norm());
    }
  s.valid = static_cast<int>(e.size());
  if (e.empty()) return s;
  std::sort(e.begin(), e.end());
  for (double x : e) s.mean_mm += x / e.size();
  s.median_mm = e[e.size() / 2];
  s.p95_mm = e[static_cast<size_t>(0.95 * (e.size() - 1))];
  s.max_mm = e.back();
  return s;
}

void PrintRow(const std::string& name, const ErrorStats& s, const std::string& extra) {
  std::printf("| %s | %.3f | %.3f | %.3f | %.2f | %d/%d | %s |\n", name.c_str(), s.mean_mm,
              s.median_mm, s.p95_mm, s.max_mm, s.valid, s.total, extra.c_str());
}

// Mean camera weight that the robust scheme gives to outlier and inlier views.
std::pair<double, double> MeanCameraWeights(const Scene& scene, double sigma_m) {
  const ConditionedRig conditioned(scene.rig);
  RobustParams params;
  params.sigma_m = sigma_m;
  const int C = scene.observations.num_cameras(), J = scene.observations.num_keypoints();
  double w_out = 0, w_in = 0;
  int n_out = 0, n_in = 0;
  std::vector<TriangulationView> views;
  for (int t = 0; t < scene.observations.num_frames(); ++t)
    for (int j = 0; j < J; ++j) {
      GatherViews(scene.observations, scene.rig, t, j, 0, &views);
      const RobustTriangulationResult r = RobustTriangulatePoint(conditioned, views, params);
      if (r.final.status != PointStatus::kValid) continue;
      for (size_t k = 0; k < views.size(); ++k) {
        const bool out = scene.outlier[(static_cast<size_t>(t) * C + views[k].camera) * J + j];
        (out ? w_out : w_in) += r.camera_weights[k];
        ++(out ? n_out : n_in);
      }
    }
  return {n_out ? w_out / n_out : 0, n_in ? w_in / n_in : 0};
}

// Fixed against adaptive sigma as the detector noise grows: mean error (mm)
// per noise level, 300 frames each, 5% outliers.
void RunSpreadSweep() {
  std::printf("\nFixed sigma_m = 0.02 against the adaptive spread "
              "(sigma = max(sigma_m, f x median pair distance)); mean error, mm; "
              "300 frames, 5%% outliers (10-200 px), seed 7\n\n");
  const std::vector<double> factors = {0, 1, 2, 3, 4};
  std::printf("| noise px | dlt | oracle |");
  for (double f : factors) std::printf(" f = %s |", FormatDouble(f).c_str());
  std::printf("\n|---|---|---|");
  for (size_t i = 0; i < factors.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (double noise_px : {1.0, 3.0, 8.0, 16.0, 32.0}) {
    const Scene scene = MakeScene(300, noise_px, 0.05, 7);
    MethodInput input;
    input.observations = &scene.observations;
    input.rig = &scene.rig;
    MethodInput oracle_input = input;
    oracle_input.observations = &scene.inliers_only;
    std::printf("| %s | %.3f | %.3f |", FormatDouble(noise_px).c_str(),
                Stats(DltMethod(DltOptions()).Reconstruct(input), scene.truth).mean_mm,
                Stats(DltMethod(DltOptions()).Reconstruct(oracle_input), scene.truth).mean_mm);
    for (double f : factors) {
      RobustTriangulationOptions options;
      options.sigma_spread_factor = f;
      std::printf(" %.3f |",
                  Stats(RobustTriangulationMethod(options).Reconstruct(input), scene.truth).mean_mm);
    }
    std::printf("\n");
  }
}

int RunSigmaSweep() {
  const Scene scene = MakeScene(900, 3.0, 0.05, 7);
  MethodInput input;
  input.observations = &scene.observations;
  input.rig = &scene.rig;
  std::printf("Scene: flir8 rig, 900 frames x 28 keypoints, 3 px noise, 5%% outliers "
              "(10-200 px), seed 7\n\n");
  std::printf("| method | mean mm | median mm | p95 mm | max mm | valid | "
              "mean camera weight outlier / inlier views |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  PrintRow("dlt", Stats(DltMethod(DltOptions()).Reconstruct(input), scene.truth), "");
  MethodInput oracle_input = input;
  oracle_input.observations = &scene.inliers_only;
  PrintRow("oracle (dlt on inlier views)",
           Stats(DltMethod(DltOptions()).Reconstruct(oracle_input), scene.truth), "");
  for (double sigma_mm : {2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 50.0, 100.0, 150.0}) {
    RobustTriangulationOptions options;
    options.sigma_m = sigma_mm / 1000;
    options.sigma_spread_factor = 0;  // the fixed-sigma sweep (the adaptive one follows)
    const Reconstruction r = RobustTriangulationMethod(options).Reconstruct(input);
    const auto [w_out, w_in] = MeanCameraWeights(scene, options.sigma_m);
    char extra[64];
    std::snprintf(extra, sizeof(extra), "%.3f / %.3f", w_out, w_in);
    PrintRow("robust sigma_m = " + FormatDouble(options.sigma_m), Stats(r, scene.truth), extra);
  }
  RunSpreadSweep();
  return 0;
}

}  // namespace
}  // namespace hb

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--sigma_sweep") == 0) return hb::RunSigmaSweep();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
