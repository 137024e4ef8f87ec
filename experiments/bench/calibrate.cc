// Calibration speed (docs/performance.md "Calibration").
//
//   build/bench/bench_calibrate             # Google Benchmark: solve, whole command, detection
//   build/bench/bench_calibrate --vs_mrcal  # whole `handbench calibrate` vs
//                                           # mrcal-calibrate-cameras on the same corners.vnl
//   build/bench/bench_calibrate --from_images N  # whole `handbench calibrate` on rendered
//                                           # ChArUco images of the first N poses
//
// Scene: the flir8 rig (8 cameras, 2048x1536, OPENCV8), 100 poses of the
// paper's 7x5 ChArUco board (110 mm squares), true corners + 0.15 px noise
// (synthetic/calibration_scene.h), written as mrcal's corners.vnl. Target: the
// whole command (read corners, seed, solve, diagnostics, figures, outputs) in
// at most 1/4 of mrcal-calibrate-cameras' wall time on the same corners.

#include <benchmark/benchmark.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "core/calibration/calibrate.h"
#include "core/calibration/detect.h"
#include "experiments/calibrate_command.h"
#include "synthetic/calibration_scene.h"
#include "synthetic/charuco.h"
#include "synthetic/rigs.h"

namespace hb {
namespace {

namespace fs = std::filesystem;

struct Scene {
  SyntheticRig truth;
  std::vector<RigidTransform> poses;
  BoardObservations observations;
  std::string dir;  // corners.vnl and calib.yaml
};

const Scene& GetScene() {
  static const Scene* scene = [] {
    auto* s = new Scene;
    s->truth = MakeRig(RigPresetOptions());
    CalibrationSceneOptions o;
    o.frames = 100;
    o.noise_px = 0.15;
    o.seed = 5;
    const BoardOptions board;
    s->poses = CalibrationBoardPoses(s->truth.rig, board, s->truth.target_in_world, o);
    s->observations = ProjectBoardViews(s->truth.rig, board, s->poses, o);
    s->dir = (fs::temp_directory_path() / ("hb_bench_calibrate_" + std::to_string(getpid()))).string();
    fs::create_directories(s->dir);
    WriteCornersVnl(s->observations, s->dir + "/corners.vnl");
    std::ofstream cfg(s->dir + "/calib.yaml");
    cfg << "board: {type: charuco, squares_x: 7, squares_y: 5, square_m: 0.11, marker_m: 0.08}\n"
        << "corners: corners.vnl\ncameras:\n";
    for (const Camera& c : s->truth.rig.cameras())
      cfg << "  - {name: " << c.name() << ", image_size: [" << c.width() << ", " << c.height() << "]}\n";
    return s;
  }();
  return *scene;
}

void BM_CalibrateSolve(benchmark::State& state) {
  const Scene& s = GetScene();
  for (auto _ : state) benchmark::DoNotOptimize(Calibrate(s.observations, CalibrationOptions()));
}
BENCHMARK(BM_CalibrateSolve)->Unit(benchmark::kMillisecond);

// The same without the projection uncertainty: the difference is its cost.
void BM_CalibrateSolveNoUncertainty(benchmark::State& state) {
  const Scene& s = GetScene();
  DiagnosticsOptions diagnostics;
  diagnostics.uncertainty = false;
  for (auto _ : state)
    benchmark::DoNotOptimize(Calibrate(s.observations, CalibrationOptions(), diagnostics));
}
BENCHMARK(BM_CalibrateSolveNoUncertainty)->Unit(benchmark::kMillisecond);

void BM_CalibrateCommand(benchmark::State& state) {
  const Scene& s = GetScene();
  std::ostringstream log;
  for (auto _ : state) RunCalibrate(s.dir + "/calib.yaml", s.dir + "/out", log);
}
BENCHMARK(BM_CalibrateCommand)->Unit(benchmark::kMillisecond);

// ChArUco detection per 2048x1536 view (rendered once, not timed).
void BM_DetectCharuco2048(benchmark::State& state) {
  const Scene& s = GetScene();
  const CharucoBoard charuco;
  const RigidTransform ours_from_opencv(Eigen::Vector3d::Zero(), Eigen::Vector3d(-0.11, -0.11, 0));
  std::vector<cv::Mat> images;
  for (size_t f = 0; f < s.poses.size() && images.size() < 4; ++f)
    if (!s.observations.views[0][f].empty())
      images.push_back(charuco.Render(s.truth.rig[0], s.poses[f] * ours_from_opencv).image);
  const BoardDetector detector(s.observations.board);
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(detector.Detect(images[i++ % images.size()], 8));
  state.counters["views/s"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DetectCharuco2048)->Unit(benchmark::kMillisecond);

double Seconds(const std::function<void()>& f) {
  const auto start = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int VsMrcal() {
  const Scene& s = GetScene();
  std::ostringstream log;
  const double ours = Seconds([&] { RunCalibrate(s.dir + "/calib.yaml", s.dir + "/out", log); });
  std::ostringstream cmd;
  cmd << "cd " << s.dir << " && mkdir -p mrcal && mrcal-calibrate-cameras --corners-cache corners.vnl"
      << " --lensmodel LENSMODEL_OPENCV8 --focal 1800 --object-spacing 0.11 --object-width-n 6"
      << " --object-height-n 4 --imagersize 2048 1536 --outdir mrcal";
  for (const std::string& c : s.observations.cameras) cmd << " '" << CornersVnlGlob(c) << "'";
  cmd << " > mrcal.log 2>&1";
  int rc = 0;
  const double theirs = Seconds([&] { rc = std::system(cmd.str().c_str()); });
  std::printf("8 cameras x %d board poses, OPENCV8, corners.vnl\n", s.observations.NumFrames());
  std::printf("handbench calibrate (whole command): %.2f s\n", ours);
  std::printf("mrcal-calibrate-cameras:             %.2f s (exit %d)\n", theirs, rc);
  std::printf("ratio: %.3f (target <= 0.25)\n", ours / theirs);
  fs::remove_all(s.dir);
  return rc == 0 ? 0 : 1;
}

// The whole command from images: every camera's view of the first `frames`
// poses rendered (synthetic/charuco.h, not timed) into one PNG folder per
// camera, then `handbench calibrate` on the folders (decoding, ChArUco
// detection, solve, diagnostics, uncertainty, outputs) timed, and the same
// corners from corners.vnl timed in the same run for the difference.
int FromImages(int frames) {
  const Scene& s = GetScene();
  frames = std::min(frames, s.observations.NumFrames());
  const CharucoBoard charuco;
  const RigidTransform ours_from_opencv(Eigen::Vector3d::Zero(), Eigen::Vector3d(-0.11, -0.11, 0));
  CharucoRenderOptions render;
  render.supersample = 1;
  render.ray_grid_px = 4;
  const std::string dir = s.dir + "/images";
  std::ofstream cfg(dir + ".yaml");
  cfg << "board: {type: charuco, squares_x: 7, squares_y: 5, square_m: 0.11, marker_m: 0.08}\n"
      << "detection: {progress: false}\ncameras:\n";
  const auto start = std::chrono::steady_clock::now();
  for (const Camera& c : s.truth.rig.cameras()) {
    fs::create_directories(dir + "/" + c.name());
    cfg << "  - {name: " << c.name() << ", images: images/" << c.name() << "}\n";
    for (int f = 0; f < frames; ++f) {
      render.seed = f;
      char name[32];
      std::snprintf(name, sizeof(name), "/%04d.png", f);
      cv::imwrite(dir + "/" + c.name() + name, charuco.Render(c, s.poses[f] * ours_from_opencv, render).image);
    }
  }
  cfg.close();
  std::printf("rendered %d x %d views of 2048x1536 in %.1f s (not timed below)\n",
              static_cast<int>(s.truth.rig.size()), frames,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  std::ostringstream log;
  const double whole = Seconds([&] { RunCalibrate(dir + ".yaml", s.dir + "/out_images", log); });
  // The corners it detected, from corners.vnl, for the part that is not detection.
  std::ofstream vnl_cfg(s.dir + "/detected.yaml");
  vnl_cfg << "board: {type: charuco, squares_x: 7, squares_y: 5, square_m: 0.11, marker_m: 0.08}\n"
          << "corners: out_images/corners.vnl\ncameras:\n";
  for (const Camera& c : s.truth.rig.cameras())
    vnl_cfg << "  - {name: " << c.name() << ", image_size: [" << c.width() << ", " << c.height() << "]}\n";
  vnl_cfg.close();
  const double corners = Seconds([&] { RunCalibrate(s.dir + "/detected.yaml", s.dir + "/out_vnl", log); });
  std::printf("handbench calibrate from %d x %d images: %.2f s\n",
              static_cast<int>(s.truth.rig.size()), frames, whole);
  std::printf("handbench calibrate from the corners it detected (corners.vnl): %.2f s\n", corners);
  std::printf("decoding + detection: %.2f s (%.1f views/s)\n", whole - corners,
              s.truth.rig.size() * frames / (whole - corners));
  fs::remove_all(s.dir);
  return 0;
}

}  // namespace
}  // namespace hb

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--vs_mrcal") == 0) return hb::VsMrcal();
    else if (std::strcmp(argv[i], "--from_images") == 0 && i + 1 < argc)
      return hb::FromImages(std::atoi(argv[i + 1]));
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  std::error_code ec;
  std::filesystem::remove_all(hb::GetScene().dir, ec);
  return 0;
}
