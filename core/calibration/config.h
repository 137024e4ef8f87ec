#pragma once

// The `handbench calibrate` config (docs/calibration.md "Config"), parsed from a
// ConfigNode (experiments/ turns the YAML file into one), with file:line
// errors for unknown keys, wrong types and broken rules.
//
//   board: {type: charuco, squares_x: 7, squares_y: 5, square_m: 0.11, marker_m: 0.08,
//           dictionary: DICT_4X4_50}
//   cameras:                      # recordings: a video or an image folder per camera
//     - {name: cam0, video: cam0.mp4}
//     - {name: cam1, images: cam1/}
//   corners: corners.vnl          # or detected corners (then per camera glob, image_size)
//   detection: {every_nth_frame: 1, min_corners: 8, progress: true}
//   solve: {lens_model: OPENCV8, world: camera, world_camera: cam0, ...}
//   diagnostics: {uncertainty: true, uncertainty_distance_m: 0, ...}
//
// Relative paths are relative to the config file's folder.

#include <string>
#include <vector>

#include "core/calibration/calibrate.h"
#include "core/calibration/detect.h"
#include "core/config.h"

namespace hb {

struct CalibrationCamera {
  std::string name;
  std::string video;               // a video file, or
  std::string images;              // a folder of images (sorted by name), or
  std::string glob;                // (corners.vnl) its filenames; "" = CornersVnlGlob(name)
  std::vector<int> image_size;     // (corners.vnl) width, height in pixels
  static const OptionFields<CalibrationCamera>& Fields();
};

struct CalibrationConfig {
  std::string path;                // the config file
  BoardOptions board;
  std::vector<CalibrationCamera> cameras;
  std::string corners;             // corners.vnl; "" = detect in the recordings
  DetectionOptions detection;
  CalibrationOptions solve;
  DiagnosticsOptions diagnostics;
};

// `base_dir` resolves relative paths. Throws hb::Error naming file:line and the
// field for unknown keys, missing cameras, a camera with neither or both of
// video/images (without corners), duplicate names, a bad image_size.
CalibrationConfig ParseCalibrationConfig(const ConfigNode& root, const std::string& base_dir);

// The board observations the config describes: read from corners.vnl, or
// detected in the recordings (progress on `log`).
BoardObservations LoadBoardObservations(const CalibrationConfig& config, std::ostream* log);

// The field list of the `detection` section.
const OptionFields<DetectionOptions>& DetectionOptionFields();

}  // namespace hb
