#pragma once

// Trials from recordings on disk (`data.source: recordings`,
// docs/recordings.md): per trial a directory holding (or pointing at) a rig
// file in any format core/rig_io.h reads, detections per camera (read by the
// `precomputed` detector, which gets the trial directory as
// DetectorInput::source_path) and optionally a video per camera, whose frame
// size and rate are checked against the calibration and data.fps_hz.
// Recordings have no ground truth: their metrics are GC and pixel MPJPE only.
//
// Paths are resolved when a trial is loaded, not when the experiment is
// parsed, so an experiment whose data is absent (e.g. ../shared in a user's
// clone) still parses; its tasks then fail with a message naming the path.

#include <string>
#include <vector>

#include "core/data.h"
#include "experiments/experiment.h"

namespace hb {

// The directory of one trial: data.path (resolved like every experiment
// path) joined with the trial id unless data.trials is empty. Throws naming
// the path when it is not a directory.
std::string RecordingTrialDir(const ExperimentSpec& point, const std::string& trial_id);

// data.keypoints: a built-in set name or a YAML file (resolved like every
// experiment path). Throws naming the file (and line) or listing the sets.
KeypointSet RecordingKeypointSet(const ExperimentSpec& point);

// What a video file holds, as OpenCV's videoio reports it.
struct VideoInfo {
  int width = 0;   // px
  int height = 0;  // px
  double fps_hz = 0;
  int num_frames = 0;  // as the container reports it (may be an estimate)
};
// Throws naming the file when it does not exist or cannot be opened.
VideoInfo ProbeVideo(const std::string& path);

// The video of each rig camera (data.videos, `{camera}` = camera name,
// relative to the trial directory unless absolute) as absolute, normalised
// paths in rig order; empty when data.videos is "". Whether the files exist
// is not checked here (LoadRecordingTrial does that).
std::vector<std::string> RecordingVideoPaths(const ExperimentSpec& point, const Rig& rig,
                                             const std::string& trial_dir);

// The trial's rig as LoadRecordingTrial reads it (data.rig_file in
// data.rig_units, checked, renamed by data.camera_names), without the video
// checks. Throws hb::Error naming the file.
Rig LoadRecordingRig(const ExperimentSpec& point, const std::string& trial_id);

// One loaded trial and its warnings: the rig's plausibility warnings
// (CheckRigPlausible; its errors throw) and the video mismatches (warnings
// under video_check: warn; under video_check: error they throw instead).
struct RecordingTrial {
  // id, subject (= id), task "recording", rig, keypoints, video_paths
  // (RecordingVideoPaths, also under video_check: off); no ground truth.
  Trial trial;
  std::string directory;
  std::vector<std::string> warnings;
};
// Reads the rig (in data.rig_units, checked by RequirePlausibleRig, renamed
// by data.camera_names), the keypoint set and checks the videos. Throws
// hb::Error naming the file and what is wrong.
RecordingTrial LoadRecordingTrial(const ExperimentSpec& point, const std::string& trial_id);

// The warnings LoadRecordingTrial would return, for the task's notes.
std::vector<std::string> RecordingWarnings(const ExperimentSpec& point,
                                           const std::string& trial_id);

}  // namespace hb
