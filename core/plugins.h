#pragma once

// The two plugin interfaces (docs/architecture.md s.6). Implementations live in
// detectors/, synthetic/ (synthetic error models) and methods/; they are
// registered in experiments/ (the composition root).

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/camera.h"
#include "core/data.h"
#include "core/keypoint_set.h"
#include "core/registry.h"

namespace hb {

class KinematicModel;  // core/kinematics.h

// What a detector gets. Synthetic error models read the ground truth (they
// turn true projections into detections); real detectors read files: the
// trial's directory, its videos, and files named in their options.
struct DetectorInput {
  const Rig* rig = nullptr;
  const KeypointSet* keypoints = nullptr;
  const GroundTruth* ground_truth = nullptr;  // synthetic data only
  std::string trial_id;
  std::string source_path;  // recordings: the trial directory
  // The directory of the experiment file ("" for an experiment given as a
  // string): where files named in a detector's options (model weights)
  // are looked for first when relative.
  std::string config_dir;
  // Recordings: per rig camera, in rig order, a video file or a folder of
  // images (Trial::video_paths); empty when the trial has none.
  std::vector<std::string> video_paths;
  // Frames of the trial: the ground truth's (synthetic), the videos'
  // (recordings with data.videos: Trial::num_frames), 0 = unknown.
  int num_frames = 0;
  // num_frames is what the videos' containers report (recordings), an
  // estimate: detectors that place detections by frame id (`precomputed`)
  // do not require their span to equal it; those that read the videos
  // (`onnx`) read that many frames.
  bool num_frames_estimated = false;
  double fps_hz = 30;
  uint64_t seed = 0;  // derived from (experiment seed, task id)
};

class Detector {
 public:
  virtual ~Detector() = default;
  // [T][C][J] detections for the input's rig and keypoint set. Throws
  // hb::Error on bad input (naming the file and what is wrong).
  virtual Observations2D Detect(const DetectorInput& input) const = 0;
  // Detect, plus plain sentences on what the detector did with its input
  // (points it dropped and why, the frame ids each camera's files held),
  // which the runner records in the task's notes. Default: Detect, no notes.
  virtual Observations2D DetectWithNotes(const DetectorInput& input,
                                         std::vector<std::string>* notes) const {
    (void)notes;
    return Detect(input);
  }
  // The files the detector reads for `input` besides the trial's videos
  // (model weights, detection files or directories), absolute or relative to
  // the working directory. The runner hashes their contents into the
  // detections' key (experiments/experiment.h TaskSpec::detections_config),
  // so that editing one reruns the detection. Called before the trial is
  // loaded: `input` has the rig (recordings, when it can be read; nullptr
  // otherwise), trial_id, source_path and config_dir, nothing else. A path
  // that does not exist is allowed here (Detect reports it). Default: none.
  virtual std::vector<std::string> ResourcePaths(const DetectorInput& input) const {
    (void)input;
    return {};
  }
  // Whether ResourcePaths can return anything (lets the runner skip loading
  // a rig for detectors that read no files).
  virtual bool ReadsFiles() const { return false; }
};

// What a method gets: never ground truth.
// Intermediate results that several methods compute from the same inputs,
// computed once per run: end_to_end's two-stage initialisation is the
// two_stage method's fit when their options agree. The runner gives each
// task a cache scoped to its trial's detections, rig and model; a value is
// computed by the first task that asks and shared with the others (which
// wait for it). A method must store only what depends on nothing but the
// scope's inputs and the key, so that a reused value is bit-identical to a
// recomputed one. Thread-safe.
class IntermediateCache {
 public:
  virtual ~IntermediateCache() = default;
  // Whether the cache was made for exactly these observations, rig and model
  // (a method run on other inputs, e.g. with a camera held out, must not
  // use it).
  virtual bool Covers(const Observations2D* observations, const Rig* rig,
                      const KinematicModel* model) const = 0;
  virtual std::shared_ptr<const void> GetOrCompute(
      const std::string& key, const std::function<std::shared_ptr<const void>()>& compute) = 0;
};

// Where a long computation inside a method (an iterative fit) says how far
// it is, for the person waiting: the runner shows it under its progress bar
// on a terminal (experiments/run_progress.cc, docs/running.md "Progress"). Progress
// must never change a result, and no result records it: a fit calls
// ReportProgress and carries on. Called from the task's own thread, once per
// iteration at most, so an implementation must be cheap.
class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  // `stage` names what runs ("two_stage: IK", "mlp: AdamW"); `iteration`
  // (0 = the starting point) never decreases within a stage;
  // `max_iterations` is its limit (0 = unknown); `cost` the stage's current
  // objective (NaN: none).
  // From a Ceres solve: a ceres::IterationCallback that passes
  // IterationSummary::iteration and ::cost (methods/solver_progress.h).
  virtual void Report(std::string_view stage, int iteration, int max_iterations,
                      double cost) = 0;
};

// sink->Report(...) when there is a sink.
inline void ReportProgress(ProgressSink* sink, std::string_view stage, int iteration,
                           int max_iterations, double cost) {
  if (sink) sink->Report(stage, iteration, max_iterations, cost);
}

struct MethodInput {
  const Observations2D* observations = nullptr;
  const Rig* rig = nullptr;
  const KinematicModel* model = nullptr;  // nullptr for model-free methods
  uint64_t seed = 0;
  // Optional (nullptr: compute everything); see CachedIntermediate.
  IntermediateCache* intermediates = nullptr;
  // Optional (nullptr: nobody is told); see ProgressSink.
  ProgressSink* progress = nullptr;
};

// compute() through the input's cache under `key` when it has one that
// covers the input, else compute() itself.
template <typename V, typename F>
std::shared_ptr<const V> CachedIntermediate(const MethodInput& input, const std::string& key,
                                            F compute) {
  if (!input.intermediates ||
      !input.intermediates->Covers(input.observations, input.rig, input.model))
    return std::make_shared<const V>(compute());
  return std::static_pointer_cast<const V>(input.intermediates->GetOrCompute(
      key, [&]() -> std::shared_ptr<const void> { return std::make_shared<const V>(compute()); }));
}

class Method {
 public:
  virtual ~Method() = default;
  virtual bool NeedsModel() const { return false; }
  // Never NaN without a status saying why; throws hb::Error for input it
  // cannot use at all (e.g. fewer than two cameras).
  virtual Reconstruction Reconstruct(const MethodInput& input) const = 0;
};

using DetectorRegistry = Registry<Detector>;
using MethodRegistry = Registry<Method>;

}  // namespace hb
