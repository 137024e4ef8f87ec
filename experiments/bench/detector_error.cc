// Synthetic detections for one detector on a whole trial: 900 frames (30 s at
// 30 fps) x 8 cameras (flir8) x 28 keypoints, every preset. Target
// (docs/performance.md "Synthetic detections"): 5 detectors in < 5 s, so one
// detector well under 1 s.

#include <benchmark/benchmark.h>
#include <glog/logging.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/angles.h"
#include "core/keypoint_set.h"
#include "synthetic/detector_error.h"
#include "synthetic/rigs.h"

namespace hb {
namespace {


// A hand-like trajectory near the flir8 target (as in
// tests/synthetic/detector_error_test.cc): wrist wander, pronation, flexion.
Points3D Motion(int num_frames, double fps_hz, const Eigen::Vector3d& target) {
  const KeypointSet& kp = KeypointSet::ArmHand28();
  Points3D p(num_frames, kp.size());
  for (int t = 0; t < num_frames; ++t) {
    const double s = t / fps_hz;
    const Eigen::Vector3d wrist =
        target + Eigen::Vector3d(0.08 * std::sin(2 * kPi * s / 4), 0.06 * std::sin(2 * kPi * s / 3),
                                 0.05 * std::sin(2 * kPi * s / 5));
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(1.3 * std::sin(2 * kPi * s / 6), Eigen::Vector3d::UnitX())
            .toRotationMatrix();
    const Eigen::Vector3d forward = Eigen::Vector3d::UnitX(), side = R * Eigen::Vector3d::UnitY();
    for (int j = 0; j < kp.size(); ++j) {
      // Points spread over a hand-sized patch and the forearm.
      const double a = j < 7 ? -0.05 * j : 0.01 * (j - 7);
      p.at(t, j) = wrist + a * forward + 0.004 * ((j * 7) % 11 - 5) * side;
    }
  }
  return p;
}

void BM_SyntheticErrorTrial(benchmark::State& state, const std::string& preset) {
  const SyntheticRig rig = MakeRig(RigPresetOptions());
  GroundTruth gt;
  gt.keypoints_in_world = Motion(900, rig.fps_hz, rig.target_in_world);
  gt.occluded.assign(static_cast<size_t>(900) * rig.rig.size() * 28, 0);
  for (size_t i = 0; i < gt.occluded.size(); i += 9) gt.occluded[i] = 1;
  DetectorInput input;
  input.rig = &rig.rig;
  input.keypoints = &KeypointSet::ArmHand28();
  input.ground_truth = &gt;
  input.num_frames = 900;
  input.fps_hz = rig.fps_hz;
  input.seed = 1;
  const SyntheticErrorDetector detector(SyntheticErrorPreset(preset));
  for (auto _ : state) {
    Observations2D obs = detector.Detect(input);
    benchmark::DoNotOptimize(obs.data().data());
  }
  state.counters["detections_per_s"] = benchmark::Counter(
      900.0 * rig.rig.size() * 28, benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK_CAPTURE(BM_SyntheticErrorTrial, rtm_hand5, std::string("rtm_hand5"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SyntheticErrorTrial, rtm_coco, std::string("rtm_coco"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SyntheticErrorTrial, freihand, std::string("freihand"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SyntheticErrorTrial, hrnet_onehand10k, std::string("hrnet_onehand10k"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SyntheticErrorTrial, halpe, std::string("halpe"))
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hb

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
