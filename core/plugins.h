#pragma once

// The two plugin interfaces (docs/architecture.md s.6). Implementations live in
// detectors/, synthetic/ (synthetic error models) and methods/; they are
// registered in experiments/ (the composition root).

#include <cstdint>
#include <memory>
#include <string>

#include "core/camera.h"
#include "core/data.h"
#include "core/keypoint_set.h"
#include "core/registry.h"

namespace hb {

class KinematicModel;  // core/kinematics.h

// What a detector gets. Synthetic error models read the ground truth (they
// turn true projections into detections); real detectors read files.
struct DetectorInput {
  const Rig* rig = nullptr;
  const KeypointSet* keypoints = nullptr;
  const GroundTruth* ground_truth = nullptr;  // synthetic data only
  std::string source_path;                    // recordings: detections or video
  int num_frames = 0;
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
};

// What a method gets: never ground truth.
struct MethodInput {
  const Observations2D* observations = nullptr;
  const Rig* rig = nullptr;
  const KinematicModel* model = nullptr;  // nullptr for model-free methods
  uint64_t seed = 0;
};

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
