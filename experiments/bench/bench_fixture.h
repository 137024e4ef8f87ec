// Shared fixtures of the Google Benchmark programs in experiments/bench/: the
// shipped arm+hand model and its marker map (loaded once per process), the
// flir8 rig, synthetic trials on it, synthetic_error detections of a trial and
// the true 3D marker error of a model fit. Header only (every .cc in this
// folder becomes a benchmark executable), namespace hb::bench.
//
// Everything here is deterministic: the same arguments give the same trial,
// detections and errors, bit for bit, so that a benchmark's accuracy counters
// stay comparable between runs and between programs.

#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/data.h"
#include "core/error.h"
#include "core/kinematics.h"
#include "core/marker_map.h"
#include "core/plugins.h"
#include "experiments/yaml_config.h"
#include "methods/model_fit.h"
#include "synthetic/detector_error.h"
#include "synthetic/rigs.h"
#include "synthetic/trial.h"

namespace hb {
namespace bench {

// Absolute path of the shipped MJCF model, models/arm_hand_right.xml.
inline std::string ShippedModelPath() {
  return std::string(HB_SOURCE_DIR) + "/models/arm_hand_right.xml";
}

// Absolute path of its marker map, models/arm_hand_right.map.yaml.
inline std::string ShippedMarkerMapPath() {
  return std::string(HB_SOURCE_DIR) + "/models/arm_hand_right.map.yaml";
}

// The shipped marker map, parsed on the first call and kept for the process.
// Throws hb::Error (naming the file) when it does not parse.
inline const MarkerMap& ShippedMarkerMap() {
  static const MarkerMap* map =
      new MarkerMap(MarkerMap::FromConfig(LoadYamlFile(ShippedMarkerMapPath())));
  return *map;
}

// The shipped model with ShippedMarkerMap(), loaded on the first call and kept
// for the process. Throws hb::Error (naming the file) when it does not load.
inline const KinematicModel& ShippedModel() {
  static const KinematicModel* model =
      new KinematicModel(KinematicModel::Load(ShippedModelPath(), ShippedMarkerMap()));
  return *model;
}

// The flir8 rig preset (8 cameras, OPENCV8 lenses, 30 fps; synthetic/rigs.h),
// built on the first call and kept for the process.
inline const Rig& Flir8Rig() {
  static const Rig* rig = [] {
    RigPresetOptions options;
    options.preset = "flir8";
    return new Rig(MakeRig(options).rig);
  }();
  return *rig;
}

// Options of a synthetic trial of `task` (a motion task name, e.g. "A"),
// `duration_s` seconds at `fps_hz` frames a second, every random stream
// derived from `seed`, with or without self-occlusion flags; the subject and
// the rest of the motion at their defaults.
inline SyntheticTrialOptions TrialOptions(const std::string& task, double duration_s, double fps_hz,
                                          uint64_t seed, bool occlusion = true) {
  SyntheticTrialOptions o;
  o.seed = seed;
  o.motion.task = task;
  o.motion.duration_s = duration_s;
  o.motion.fps_hz = fps_hz;
  o.occlusion = occlusion;
  return o;
}

// A synthetic trial of the shipped model on the flir8 rig with
// TrialOptions(task, duration_s, fps_hz, seed, occlusion): rig, keypoints and
// ground truth, no detections. Throws hb::Error when the options fail their
// checks (unknown task, duration or fps not positive).
inline Trial Flir8Trial(const std::string& task, double duration_s, double fps_hz, uint64_t seed,
                        bool occlusion = true) {
  return GenerateSyntheticTrial(ShippedModel(), ShippedMarkerMap(), Flir8Rig(),
                                TrialOptions(task, duration_s, fps_hz, seed, occlusion))
      .trial;
}

// What a detector gets for the whole of a synthetic `trial` (rig, keypoints,
// ground truth, its frame count) at `fps_hz`, with detector seed `seed`. The
// input points into `trial`, which must outlive it. Throws hb::Error when the
// trial has no ground truth.
inline DetectorInput DetectorInputFor(const Trial& trial, uint64_t seed, double fps_hz = 30) {
  if (!trial.ground_truth)
    HB_THROW("bench::DetectorInputFor: trial '", trial.id,
             "' has no ground truth (only synthetic trials can be detected here)");
  DetectorInput in;
  in.rig = &trial.rig;
  in.keypoints = &trial.keypoints;
  in.ground_truth = &*trial.ground_truth;
  in.num_frames = trial.ground_truth->keypoints_in_world.num_frames();
  in.fps_hz = fps_hz;
  in.seed = seed;
  return in;
}

// The synthetic_error detector with `options` (e.g. SyntheticErrorPreset(
// "rtm_hand5")) run on the whole of `trial` with DetectorInputFor(trial,
// seed, fps_hz): [T][C][J] detections in pixels. Throws hb::Error when the
// options fail their checks or the trial has no ground truth.
inline Observations2D Detect(const Trial& trial, const SyntheticErrorOptions& options,
                             uint64_t seed, double fps_hz = 30) {
  return SyntheticErrorDetector(options).Detect(DetectorInputFor(trial, seed, fps_hz));
}

// Exact projections of the ground-truth keypoints of `trial` through every
// camera of its rig (no noise, no occlusion, no dropouts), every detection
// with confidence `confidence`, timestamps at `fps_hz`. Throws hb::Error when
// the trial has no ground truth.
inline Observations2D ProjectedGroundTruth(const Trial& trial, double confidence,
                                           double fps_hz = 30) {
  if (!trial.ground_truth)
    HB_THROW("bench::ProjectedGroundTruth: trial '", trial.id, "' has no ground truth");
  const Points3D& truth = trial.ground_truth->keypoints_in_world;
  const int num_cameras = static_cast<int>(trial.rig.size());
  Observations2D obs(truth.num_frames(), num_cameras, trial.keypoints, fps_hz);
  for (int t = 0; t < truth.num_frames(); ++t)
    for (int c = 0; c < num_cameras; ++c)
      for (int j = 0; j < truth.num_points(); ++j) {
        const Eigen::Vector2d q = trial.rig[c].Project(truth.at(t, j));
        obs.Set(t, c, j, q[0], q[1], confidence);
      }
  return obs;
}

// True mean 3D marker error of `fit`, millimetres: the Euclidean distance
// between each model marker (forward kinematics of the fit's coordinates,
// scales and offsets) and the ground-truth keypoint it stands for, averaged
// over every frame whose status is not kFailed and every keypoint of
// `keypoints` that has a marker. Throws hb::Error when the fit and the ground
// truth disagree in frame count, or when no frame and keypoint is left to
// compare (every frame failed, or no keypoint has a marker).
inline double MarkerMpjpeMm(const KinematicModel& model, const KeypointSet& keypoints,
                            const ModelFit& fit, const GroundTruth& truth) {
  const Points3D& points = truth.keypoints_in_world;
  if (static_cast<int>(fit.coordinates.rows()) != points.num_frames() ||
      static_cast<int>(fit.frame_status.size()) != points.num_frames())
    HB_THROW("bench::MarkerMpjpeMm: the fit has ", fit.coordinates.rows(), " frames (",
             fit.frame_status.size(), " statuses), the ground truth ", points.num_frames());
  if (keypoints.size() != points.num_points())
    HB_THROW("bench::MarkerMpjpeMm: ", keypoints.size(), " keypoints, the ground truth has ",
             points.num_points(), " points per frame");
  const std::vector<int> marker = MarkerIndexForKeypoints(model, keypoints);
  double sum = 0;
  int count = 0;
  for (int t = 0; t < points.num_frames(); ++t) {
    if (fit.frame_status[t] == PointStatus::kFailed) continue;
    const MarkerPoints m =
        model.Markers(fit.coordinates.row(t).transpose(), fit.scales, fit.offsets);
    for (int j = 0; j < points.num_points(); ++j) {
      if (marker[j] < 0) continue;
      sum += (m.row(marker[j]).transpose() - points.at(t, j)).norm();
      ++count;
    }
  }
  if (count == 0)
    HB_THROW("bench::MarkerMpjpeMm: nothing to compare (every one of the ", points.num_frames(),
             " frames failed, or no keypoint has a marker in model '", model.name(), "')");
  return 1e3 * sum / count;
}

}  // namespace bench
}  // namespace hb
