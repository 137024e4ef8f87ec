#pragma once

// The `precomputed` detector (docs/architecture.md s.6; docs/recordings.md): reads 2D
// detections that another tool wrote to disk, maps the file's keypoint order
// to the experiment's keypoint set by name, and picks one person per view.
//
// Formats (paths are patterns in which `{camera}` is the rig camera's name,
// relative to the trial directory DetectorInput::source_path unless absolute):
// - openpose_json: per camera a directory of per-frame JSON files as OpenPose
//   writes them ({"people": [{"pose_keypoints_2d": [x, y, c, ...]}, ...]}),
//   the frame id of a file the last number in its name. Keypoints with x = 0
//   or y = 0 are missing whatever their confidence (OpenPose writes (0, 0, 0)).
// - mmpose_json: per camera either one JSON file of frames
//   ([{"frame_id": k, "instances": [...]}] or {"instance_info": [...]}, as
//   MMPose's inferencer and demos write for videos; ids must increase in file
//   order) or a directory of per-frame files (ids from the names, as for
//   OpenPose), each a list of instances (or {"instances": [...]}). An
//   instance has "keypoints" [[x, y], ...] and "keypoint_scores" [s, ...].
// - handbench_h5: a detections file written by `handbench detect`
//   (detectors/detections_h5.h; docs/hdf5_schema.md "Detections files"), read
//   exactly as stored: cameras and keypoints by name, one person per view.
// - sleap_h5: per camera a SLEAP analysis HDF5 file; dlc_csv / dlc_h5: per
//   camera a DeepLabCut CSV or HDF5 file (detectors/tool_formats.h). The files
//   name their keypoints (SLEAP's nodes, DeepLabCut's bodyparts), matched to the
//   experiment's by name unless file_keypoints or layout rename them; persons
//   are SLEAP's tracks or DeepLabCut's individuals; frame 0 is video frame 0.
// - csv: one file with the header frame,camera,keypoint,u,v,confidence (any
//   column order; frame 0-based; keypoint by name; empty or nan u/v =
//   missing). Single person.
// Frames are placed by frame id on one axis for all cameras: frame 0 is the
// smallest first id over the cameras (CSV: frame 0); a camera without an id
// has an empty frame there.
// Pixels are taken as written: (0, 0) is the centre of the top-left pixel in
// OpenPose and MMPose, as in handbench.

#include <string>
#include <vector>

#include "core/keypoint_set.h"
#include "core/options.h"
#include "core/plugins.h"

namespace hb {

struct PrecomputedOptions {
  std::string format = "openpose_json";  // openpose_json, mmpose_json, csv, handbench_h5,
                                        // sleap_h5, dlc_csv, dlc_h5
  // Where the detections are, `{camera}` replaced by each camera's name;
  // relative to the trial directory.
  std::string path = "{camera}";
  // openpose_json: which array of each person to read.
  std::string openpose_field = "pose_keypoints_2d";
  // Keypoint order in the file: a layout name (body_25, body_25b, coco_17,
  // hand_21, coco_wholebody_133, halpe_136) or "" for the experiment's own
  // set in its order. Overridden by `file_keypoints` when that is non-empty.
  std::string layout;
  // coco_wholebody_133 / halpe_136 layouts: the hand (right or left) whose 21
  // points also answer to the hand_21 names (wrist, thumb_cmc, ...), so that
  // the file feeds hand_21 or arm_hand_28 (KeypointSet::HandAliases).
  std::string hand_side = "right";
  std::vector<std::string> file_keypoints;  // names in file order
  // Experiment keypoints the file does not have: an error (false), or always
  // missing (true), e.g. hand-only detections in the arm+hand set.
  bool allow_missing_keypoints = false;
  // Several persons in a view: cross_view or highest_confidence
  // (detectors/person_selection.h).
  std::string person = "cross_view";
  // Keypoints below this confidence take no part in the cross-view choice.
  double person_min_confidence = 0.1;
  // Detections below this confidence become missing (NaN, confidence 0).
  double min_confidence = 0;
  // mmpose_json / sleap_h5: scores above 1 (RTMPose's SimCC scores and SLEAP's
  // confidence-map peaks can be) are clipped to 1; with false they are an error.
  bool clip_scores = true;
  // handbench_h5: which (trial, detector) of the detections file to read
  // ("" = the trial's own id; "" = the trial's only detector).
  std::string h5_trial;
  std::string h5_detector;

  void Check() const;
  static const OptionFields<PrecomputedOptions>& Fields();
};

// Keypoint names of a built-in file layout; throws listing the layouts.
const std::vector<std::string>& PrecomputedLayout(const std::string& name);
std::vector<std::string> PrecomputedLayoutNames();

// What one camera's files held.
struct PrecomputedCameraReport {
  std::string camera;
  std::string path;        // the file or directory read
  long long first_id = 0;  // its first and last frame id
  long long last_id = 0;
  int frames_read = 0;  // frame entries (files, list entries, CSV frames)
  // openpose_json: points at x = 0 or y = 0 with confidence > 0, made missing.
  int zero_coordinate_points = 0;
};

struct PrecomputedDetections {
  Observations2D observations;
  long long first_frame_id = 0;  // the frame id of frame 0
  std::vector<PrecomputedCameraReport> cameras;
  // One line each: the spread of the cameras' first and last ids; for
  // openpose_json the zero-coordinate counts per camera.
  std::vector<std::string> notes;
};

class PrecomputedDetector : public Detector {
 public:
  explicit PrecomputedDetector(PrecomputedOptions options);
  // Needs input.rig and input.keypoints; with input.num_frames > 0 (and not
  // num_frames_estimated, a video container's count) the detections must
  // span exactly that many frames. Throws hb::Error naming
  // the file (and position, entry, row or person) for missing files or
  // directories, malformed JSON or CSV, wrong keypoint counts, cameras that
  // are not the rig's, frame ids that repeat or go backwards in a file, and
  // ids past the trial's frames.
  Observations2D Detect(const DetectorInput& input) const override;
  PrecomputedDetections DetectWithDetails(const DetectorInput& input) const;
  // DetectWithDetails' observations and notes.
  Observations2D DetectWithNotes(const DetectorInput& input,
                                 std::vector<std::string>* notes) const override;
  // The file or directory of each rig camera (`path` resolved; each once).
  // Without a rig, only a `path` without {camera}.
  std::vector<std::string> ResourcePaths(const DetectorInput& input) const override;
  bool ReadsFiles() const override { return true; }

 private:
  PrecomputedOptions options_;
};

void RegisterPrecomputedDetector(DetectorRegistry* registry);

}  // namespace hb
