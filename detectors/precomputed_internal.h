#pragma once

// What the files of the `precomputed` detector (detectors/precomputed.h) share
// and is not its interface: detectors/precomputed.cc holds the plugin (options,
// layouts, keypoint mapping, the frame axis, person selection),
// detectors/precomputed_json.cc the OpenPose and MMPose JSON readers and
// detectors/precomputed_csv.cc the CSV reader. Each reader returns one camera's
// frames (or all cameras', for CSV) in the file's keypoint order.

#include <limits>
#include <string>
#include <vector>

#include "core/data.h"
#include "core/camera.h"

namespace hb::precomputed_internal {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Persons of one frame of one camera, in the file's keypoint order.
using Person = std::vector<Detection2D>;

// One camera's frames as read: frame ids ascending and unique, the persons of
// each id, and the OpenPose points made missing for a zero coordinate.
struct CameraFrames {
  std::vector<long long> ids;
  std::vector<std::vector<Person>> persons;  // parallel to ids
  int zero_coordinate_points = 0;
};

// What a missing camera path's parent holds, to make name mismatches obvious:
// " (DIR holds: a, b, ...)" or " (DIR does not exist either)".
std::string ParentListing(const std::string& path);

// openpose_json: the per-frame files of directory `dir` (frame ids from the
// names), `field` of each person, num_keypoints points each (layout_name
// says whose, for errors).
CameraFrames ReadOpenPoseCamera(const std::string& dir, const std::string& camera,
                                const std::string& field, size_t num_keypoints,
                                const std::string& layout_name);

// mmpose_json: one video file of frames, or a directory of per-frame files;
// scores above 1 clipped to 1 when `clip` (else an error).
CameraFrames ReadMmposeCamera(const std::string& path, const std::string& camera,
                              size_t num_keypoints, const std::string& layout_name, bool clip);

// csv: all cameras from one or more CSV files, one person per frame; the frame
// column is the frame id.
std::vector<CameraFrames> ReadCsv(const std::vector<std::string>& files, const Rig& rig,
                                  const std::vector<std::string>& file_keypoints);

}  // namespace hb::precomputed_internal
