#pragma once

// Detections files (`handbench detect`, docs/hdf5_schema.md "Detections
// files"): the 2D detections of one or more detectors on one or more trials,
// stored at full precision so that the `precomputed` detector (format
// handbench_h5) reads back exactly what the detector returned.
//
//   /                               attributes: format = "handbench detections",
//                                   format_version = 1, code_version
//   /trials/<trial id>/<detector>/  one group per (trial, detector label);
//                                   attributes: cameras (names, rig order),
//                                   keypoints (names), keypoint_set (its name),
//                                   fps_hz, config (the detector's effective
//                                   YAML), notes (the detector's notes)
//     uvc           float64 [T][C][J][3]  u (px), v (px), confidence (0..1);
//                                         missing = NaN with confidence 0
//                                         (as .../detections/<det>/uvc of
//                                         results files)
//     timestamps    float64 [T]           s
// Every dataset has a `units` attribute; an empty list attribute is stored as
// `<name>_count` = 0 (the rules of docs/hdf5_schema.md).
// No timestamps or modification times are stored in the file: the same
// detections give the same bytes.

#include <string>
#include <vector>

#include "core/data.h"

namespace hb {

struct StoredDetections {
  std::string trial_id;
  std::string detector;  // label
  std::vector<std::string> cameras;
  std::string config_yaml;
  std::vector<std::string> notes;
  Observations2D observations;
};

// Writes `entries` into a new file at `path` (replacing it). Throws hb::Error
// naming the file on an HDF5 error or two entries with the same (trial,
// detector).
void WriteDetectionsFile(const std::string& path, const std::string& code_version,
                         const std::vector<StoredDetections>& entries);

// The (trial id, detector) pairs of a detections file, in name order.
std::vector<std::pair<std::string, std::string>> ListDetections(const std::string& path);

// Reads one entry; `detector` "" = the trial's only detector. Throws
// hb::Error naming the file and the group for a file that is not a
// detections file, a missing trial or detector (listing those present),
// and datasets whose shapes disagree with the attributes.
StoredDetections ReadDetections(const std::string& path, const std::string& trial_id,
                                const std::string& detector);

}  // namespace hb
