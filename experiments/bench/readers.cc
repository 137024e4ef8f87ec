// Speed of the `precomputed` readers (docs/performance.md "Readers"):
// detections per second from files on disk (page cache warm), CPU time.
//
//   build/bench/bench_readers
//
// Scene: the flir8 rig (8 cameras), arm_hand_28 (28 keypoints), 900 frames
// (30 s at 30 fps): 201,600 detections, written once per run into a
// temporary directory as a detections CSV, OpenPose per-frame JSON (one
// person) and an MMPose video JSON per camera, with 9-decimal pixels. The
// reference row, BM_ReadBytes, reads the same CSV's bytes and counts its
// lines: the floor a reader of that file cannot go below. Target: >= 1M
// detections/s for CSV and JSON.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/keypoint_set.h"
#include "core/text_file.h"
#include "detectors/precomputed.h"
#include "synthetic/rigs.h"

namespace hb {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 900;

struct Files {
  Rig rig;
  std::string dir;
  size_t detections = 0;
};

const Files& TheFiles() {
  static const Files* files = [] {
    auto* f = new Files;
    f->rig = MakeRig(RigPresetOptions()).rig;
    f->dir = (fs::temp_directory_path() / ("hb_bench_readers_" + std::to_string(getpid()))).string();
    fs::create_directories(f->dir);
    const KeypointSet& set = KeypointSet::ArmHand28();
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> px(0, 2000), conf(0.3, 1.0);
    std::ofstream csv(f->dir + "/detections.csv");
    csv << "frame,camera,keypoint,u,v,confidence\n";
    for (size_t c = 0; c < f->rig.size(); ++c) {
      const std::string cam = f->rig[c].name();
      fs::create_directories(f->dir + "/" + cam + "_json");
      std::ofstream mm(f->dir + "/" + cam + ".json");
      mm << "[";
      for (int t = 0; t < kFrames; ++t) {
        std::string op = "{\"version\":1.3,\"people\":[{\"person_id\":[-1],\"pose_keypoints_2d\":[";
        std::string kps = "[", scores = "[";
        for (int j = 0; j < set.size(); ++j) {
          char u[32], v[32], s[32];
          std::snprintf(u, sizeof u, "%.9f", px(rng));
          std::snprintf(v, sizeof v, "%.9f", px(rng));
          std::snprintf(s, sizeof s, "%.6f", conf(rng));
          csv << t << ',' << cam << ',' << set.Name(j) << ',' << u << ',' << v << ',' << s << '\n';
          op += std::string(j ? "," : "") + u + "," + v + "," + s;
          kps += std::string(j ? "," : "") + "[" + u + "," + v + "]";
          scores += std::string(j ? "," : "") + s;
          ++f->detections;
        }
        op += "]}]}";
        char name[64];
        std::snprintf(name, sizeof name, "/%s_json/%s_%012d_keypoints.json", cam.c_str(),
                      cam.c_str(), t);
        std::ofstream(f->dir + name) << op;
        mm << (t ? "," : "") << "{\"frame_id\":" << t << ",\"instances\":[{\"keypoints\":" << kps
           << "],\"keypoint_scores\":" << scores << "]}]}";
      }
      mm << "]";
    }
    return f;
  }();
  return *files;
}

void Read(benchmark::State& state, const std::string& format, const std::string& path) {
  const Files& f = TheFiles();
  PrecomputedOptions o;
  o.format = format;
  o.path = path;
  DetectorInput in;
  in.rig = &f.rig;
  in.keypoints = &KeypointSet::ArmHand28();
  in.source_path = f.dir;
  in.fps_hz = 30;
  in.num_frames = kFrames;
  const PrecomputedDetector detector(o);
  for (auto _ : state) benchmark::DoNotOptimize(detector.Detect(in));
  state.counters["detections_per_s"] =
      benchmark::Counter(static_cast<double>(f.detections), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_ReadBytes(benchmark::State& state) {
  const Files& f = TheFiles();
  for (auto _ : state) {
    const std::string text = ReadTextFile(f.dir + "/detections.csv");
    size_t lines = 0;
    for (const char* p = text.data(); (p = static_cast<const char*>(
                                           std::memchr(p, '\n', text.data() + text.size() - p)));
         ++p)
      ++lines;
    benchmark::DoNotOptimize(lines);
  }
  state.counters["detections_per_s"] =
      benchmark::Counter(static_cast<double>(f.detections), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ReadBytes)->Unit(benchmark::kMillisecond);

void BM_Csv(benchmark::State& state) { Read(state, "csv", "detections.csv"); }
BENCHMARK(BM_Csv)->Unit(benchmark::kMillisecond);

void BM_OpenPoseJson(benchmark::State& state) { Read(state, "openpose_json", "{camera}_json"); }
BENCHMARK(BM_OpenPoseJson)->Unit(benchmark::kMillisecond);

void BM_MmposeJson(benchmark::State& state) { Read(state, "mmpose_json", "{camera}.json"); }
BENCHMARK(BM_MmposeJson)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hb

BENCHMARK_MAIN();
