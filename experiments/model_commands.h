#pragma once

// Library side of `handbench model info` and `handbench model pose`, and the
// loader that reads a model with its YAML marker map (yaml-cpp lives in
// experiments/, so this is where MJCF + map files come together).

#include <ostream>
#include <string>
#include <vector>

#include "core/kinematics.h"

namespace hb {

// The default marker map of a model file: FILE with ".xml" replaced by
// ".map.yaml" ("models/arm_hand_right.xml" -> "models/arm_hand_right.map.yaml").
std::string DefaultMarkerMapPath(const std::string& mjcf_path);

// Loads an MJCF model and its marker map (YAML, see core/marker_map.h). An
// empty `map_path` means DefaultMarkerMapPath(mjcf_path). Throws hb::Error for
// a missing model file (naming it), a missing map (naming the path tried), YAML errors (file:line),
// a malformed MJCF (MuJoCo's message with the file name) and map entries naming missing sites or
// bodies (file:line and the known names).
KinematicModel LoadKinematicModel(const std::string& mjcf_path, const std::string& map_path = "");

// A limit (degrees or metres) as the shortest fixed-point decimal within 5e-10
// of it: "150" for 150.00000000000003, "44.69", "0.05", "-6.75". Values
// entered within 1e-9 of a limit are accepted, so a value reported outside a
// range never prints inside it.
std::string LimitText(double value);

// One message per joint equality whose dependent joint's range does not
// cover the polynomial's values over the driving joint's range (both
// limited), naming the joint, both ranges and the values it reaches
// (docs/model.md, "Dependent joints").
std::vector<std::string> CouplingRangeProblems(const KinematicModel& model);

// `handbench model info FILE [--map MAP]`: coordinates (name, joint kind, body,
// axis, limits in degrees or metres, coupling), dependent joints, warnings
// (CouplingRangeProblems), scale groups, markers (keypoint, site, body, number
// of coordinates moving it) and segment lengths (body offsets from their
// parent and site offsets, millimetres).
void ModelInfo(const std::string& mjcf_path, const std::string& map_path, std::ostream& out);

// Parses "name=value" assignments for `model pose`: angular coordinates in
// degrees, translations in metres. Starts from the neutral coordinates.
// Throws hb::Error for a malformed assignment, an unknown name (listing the
// known coordinates), a dependent joint (naming what it follows), a name
// given twice, a value that is not a plain decimal number (no hex, inf, nan)
// or lies outside the coordinate's limits.
Eigen::VectorXd ParsePoseAssignments(const KinematicModel& model,
                                     const std::vector<std::string>& assignments);
// Parses "group=scale" assignments (unit scales otherwise). Same errors.
Eigen::VectorXd ParseScaleAssignments(const KinematicModel& model,
                                      const std::vector<std::string>& assignments);

// `handbench model pose FILE --set elbow_flexion=90 ... [--scale hand=1.1]`:
// prints the marker positions in world (metres) for that pose.
void ModelPose(const std::string& mjcf_path, const std::string& map_path,
               const std::vector<std::string>& assignments,
               const std::vector<std::string>& scale_assignments, std::ostream& out);

}  // namespace hb
