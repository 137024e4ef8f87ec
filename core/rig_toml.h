#pragma once

// Internals of the rig readers and writers (core/rig_io.h is the public API;
// docs/rig_formats.md describes the formats). core/rig_toml.cc is the only
// file that includes toml++ (it is slow to compile); core/rig_io.cc and
// core/rig_opencv.cc hold the other formats (whole-file reading and writing:
// core/text_file.h).

#include <string>
#include <string_view>

#include "core/camera.h"

namespace hb::rig_internal {

// anipose / Pose2Sim calibration.toml text -> rig. `source` names the file in
// error messages ("calibration.toml: [cam_2].matrix[1][1]: ..."). Cameras are
// every top-level table except [metadata], in file order. Translations are
// returned as written; `units` (when not null) receives [metadata].units ("m",
// "cm" or "mm"; "" when the file has none). Throws hb::Error for syntax errors
// (with line:column), missing keys, wrong types, non-finite numbers,
// unsupported distortion counts, fisheye = true, an unknown units value,
// invalid cameras and an empty rig.
Rig ParseTomlRig(std::string_view text, const std::string& source, std::string* units = nullptr);

// Rig -> calibration.toml text that anipose and Pose2Sim read: [cam_N] tables
// (N from 1, zero-padded so that sorted keys keep the rig order) with name,
// size = [width, height], matrix, distortions, rotation (Rodrigues,
// cam_from_world), translation (metres), fisheye = false, then a [metadata]
// table like Pose2Sim's. Throws hb::Error (naming `destination`, the camera and
// its lens model) for a lens model the format cannot carry: only PINHOLE
// (written as 4 zero distortions) and OPENCV4/5/8/12.
std::string FormatTomlRig(const Rig& rig, const std::string& destination);

// Re-throws hb::Error `e` from building a camera with `where` ("FILE: [cam_2]")
// in front of its message.
[[noreturn]] void RethrowWithContext(const std::string& where, const std::exception& e);

}  // namespace hb::rig_internal
