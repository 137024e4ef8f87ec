#pragma once

// One synthetic trial with ground truth (docs/architecture.md s.7): a subject sampled
// from the population, a motion of the library, forward kinematics of the
// scaled generator with the subject's marker offsets, a rig, and self-occlusion
// flags from ray casts against the generator's geoms. The generator is the
// model itself, or another model (SyntheticTrialOptions::generator,
// synthetic/generator.h), and with `anatomy.enabled` a per-subject copy of
// either with tilted hinge axes, moved joint centres and varied couplings
// (synthetic/anatomy.h) that the fitting model cannot copy. Detections are added by the
// detector plugins (synthetic_error), not here.

#include <cstdint>
#include <string>
#include <vector>

#include "core/data.h"
#include "core/kinematics.h"
#include "core/marker_map.h"
#include "synthetic/anatomy.h"
#include "synthetic/generator.h"
#include "synthetic/motions.h"
#include "synthetic/occlusion.h"
#include "synthetic/rigs.h"
#include "synthetic/subjects.h"

namespace hb {

struct SyntheticTrialOptions {
  std::string trial_id = "s01_A_1";
  std::string subject_id = "s01";
  int subject_index = 0;        // which subject of the population (0-based)
  int trial_index = 1;          // repetition of the task by this subject (1-based)
  uint64_t seed = 0;            // experiment seed: every stream derives from it
  SubjectOptions subject;       // population (its seed is derived from `seed`)
  MotionOptions motion;         // task, duration, fps, tremor (seed derived)
  AnatomyOptions anatomy;       // the generator's anatomy (synthetic/anatomy.h; off = the model's own)
  // Another model as the generator (synthetic/generator.h; nullptr = the
  // fit model itself). Not owned; it must outlive the call.
  const Generator* generator = nullptr;
  bool occlusion = true;        // compute self-occlusion flags
  OcclusionOptions occlusion_options;
};

struct SyntheticTrial {
  Trial trial;                         // rig, keypoints, ground truth; no detections
  Subject subject;
  SubjectAnatomy anatomy;              // how the generator differs from the model (empty: not at all)
  std::vector<uint8_t> static_frame;   // [T] frames of holds (Motion::static_frame)
  std::vector<std::string> warnings;   // e.g. a camera that never sees the hand
};

// Generates the trial on `rig`. Deterministic in (options, model, rig).
// Throws hb::Error for bad options (naming them), a motion beyond the joint
// limits, or a model whose markers are not the keypoint set's.
SyntheticTrial GenerateSyntheticTrial(const KinematicModel& model, const MarkerMap& map,
                                      const Rig& rig, const SyntheticTrialOptions& options);

}  // namespace hb
