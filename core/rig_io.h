#pragma once

// Rig files, read and written (docs/rig_formats.md):
// - mrcal .cameramodel: one camera per file, through mrcal's C API. A rig is a
//   single .cameramodel file or a directory of them (cameras ordered by file
//   name, camera name = file stem).
// - anipose / Pose2Sim calibration.toml: [cam_N] tables with name, size
//   (width, height), matrix, distortions, rotation (Rodrigues, cam_from_world),
//   translation (metres, or [metadata].units).
// - OpenCV FileStorage YAML (.yml/.yaml), read and written with cv::FileStorage
//   (translations in metres, or the top-level `units`).
// The format is picked from the path (extension, directory) or named. A rig in
// memory is always in metres; files are written in metres.

#include <string>
#include <vector>

#include "core/camera.h"

namespace hb {

enum class RigFormat { kAuto, kMrcal, kToml, kOpenCvYaml };

// "auto", "mrcal", "toml", "opencv"; throws listing them.
RigFormat RigFormatFromName(const std::string& name);
const char* RigFormatName(RigFormat format);
std::vector<std::string> RigFormatNames();
// The format a path implies; throws when it cannot tell.
RigFormat DetectRigFormat(const std::string& path);

// Units of a rig file's translations: "auto" (the file's own `units`, metres
// when it states none), "m", "cm", "mm" (docs/rig_formats.md, "Units").
std::vector<std::string> RigUnitNames();
// Metres per unit: m 1, cm 0.01, mm 0.001; throws for anything else ("auto"
// included), listing m, cm, mm.
double MetresPerRigUnit(const std::string& units);

// Throws hb::Error naming the file and field for malformed, truncated or
// invalid input (unknown lens model, wrong intrinsics count, NaN/inf values,
// zero image size, a units key other than m/cm/mm, `units` not one of
// RigUnitNames()). `units` other than "auto" says what the translations are
// in (for a file that does not say: mrcal files, or toml/YAML without a
// `units` key); a file whose own `units` differs is an error naming both.
// Translations are scaled to metres; intrinsics are pixels and stay as they are.
Rig ReadRig(const std::string& path, RigFormat format = RigFormat::kAuto,
            const std::string& units = "auto");
void WriteRig(const Rig& rig, const std::string& path, RigFormat format = RigFormat::kAuto);

// A human-readable description: per camera its lens model, image size,
// position in world and focal length, then the baseline distance of every
// pair (metres). Used by `handbench rig show`.
std::string DescribeRig(const Rig& rig);

// Plausibility of a rig for a human-scale capture (docs/rig_formats.md,
// "Plausibility checks"), for the rig read from `source` (named in every
// message):
// - units (error): a camera centre more than kMaxCameraSpreadM from the
//   centroid of the camera centres (translations in mm read as metres);
// - same_pose (error): two cameras whose centres are within kSamePoseM and
//   whose orientations are within kSamePoseDeg; a warning when only the
//   centres coincide (zero baseline);
// - common_region (error when no two cameras look at a common point, a
//   warning for each camera that does not look at the point most cameras
//   look at). Rigs of fewer than two cameras have no findings.
enum class RigFindingSeverity { kWarning, kError };
struct RigFinding {
  RigFindingSeverity severity = RigFindingSeverity::kWarning;
  std::string check;    // "units", "same_pose", "common_region"
  std::string message;  // complete: file, cameras, values, advice
};
constexpr double kMaxCameraSpreadM = 50;
constexpr double kSamePoseM = 1e-3;
constexpr double kSamePoseDeg = 0.1;
std::vector<RigFinding> CheckRigPlausible(const Rig& rig, const std::string& source);
// For runs: throws hb::Error with every error finding's message; returns the
// warnings' messages.
std::vector<std::string> RequirePlausibleRig(const Rig& rig, const std::string& source);

}  // namespace hb
