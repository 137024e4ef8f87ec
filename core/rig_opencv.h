#pragma once

// Internals shared by the rig readers and writers of core/rig_io.h (the
// public API; docs/rig_formats.md describes the formats): core/rig_io.cc
// (mrcal .cameramodel, format detection, units, plausibility) and
// core/rig_opencv.cc (OpenCV FileStorage YAML); calibration.toml is
// core/rig_toml.h.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/camera.h"

namespace hb::rig_internal {

// A double as text that reads back bit-identical (shortest of 15..17 digits).
std::string Repr(double v);

// Camera(name, width, height, lens, intrinsics, cam_from_world = (r, t)),
// with `where` ("FILE: camera 2") in front of the message of any hb::Error.
Camera MakeCamera(const std::string& where, std::string name, int width, int height,
                  const std::string& lens_name, std::vector<double> intrinsics,
                  const Eigen::Vector3d& r, const Eigen::Vector3d& t);

// OpenCV FileStorage YAML (%YAML:1.0, a camera_names list and one map per
// camera) -> rig. Translations as written; *units receives the file's
// top-level `units` ("" when absent). Throws hb::Error naming the file and
// the field for anything docs/rig_formats.md does not allow.
Rig ReadOpenCvRig(const std::string& path, std::string* units);

// Rig -> OpenCV FileStorage YAML text (translations in metres); `path` names
// the destination in error messages.
std::string FormatOpenCvRig(const Rig& rig, const std::string& path);

}  // namespace hb::rig_internal
