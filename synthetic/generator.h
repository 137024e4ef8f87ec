#pragma once

// A generator model other than the fit model (docs/synthetic.md "A different
// model as generator"): synthetic subjects move with model A (e.g. MyoSuite's
// MyoArm) while the methods fit model B (models/arm_hand_right.xml), so that
// the generator's joint centres, axes, couplings and segment proportions are
// not the fit model's (no "inverse crime").
//
// The generator map (a YAML file, experiments/configs/generators/) says how
// the motion library's coordinates, which are the fit model's names, drive
// model A and where our keypoints are on it:
//
//   marker_map:                 # a marker map of model A (core/marker_map.h):
//     keypoint_set: arm_hand_28 #   keypoint -> site, site:<name> or body:<name>
//     markers: {...}
//     scale_groups: {...}       #   the fit model's group names, A's bodies
//   coordinates:                # every non-root fit coordinate:
//     elbow_flexion: {joint: elbow_flexion, sign: 1, scale: 1, offset_deg: 0}
//     thumb_mcp_abduction: none #   A has no such motion
//     shoulder_elevation_plane: {joint: elv_angle, also: [{joint: shoulder_rot}]}
//   base:
//     body: thorax              # A's body that the fit model's root carries
//     axes_in_root:             # A's body axes in the fit model's root frame
//       x: [1, 0, 0]
//       y: [0, 0, 1]
//       z: [0, -1, 0]
//     align: [shoulder]         # translation: these keypoints coincide (mean)
//                               #   at both models' reference poses
//   occlusion_geom_groups: [4]  # A's geom groups that occlude (default 0..5)
//
// Joint values: A's joint = offset + sign * scale * coordinate (radians; the
// offset is written in degrees) plus the `also` terms of other coordinates
// that name it, clamped into A's range; the ground truth's joint angles are
// the realised values mapped back through each coordinate's own joint (the
// other terms subtracted; NaN for a coordinate A lacks). Root coordinates (the fit model's free
// joint: the subject's thorax pose) place A's base body: world_from_A-world =
// world_from_root * root_from_base * base_from_A-world, with base_from_A-world
// from A at its reference pose (the base body must not move relative to A's
// world). Scales: the subject's scale of group g multiplies A's bodies of
// group g (A's own segment lengths times the subject's factor). Offsets: per
// keypoint in the frame of its body of A, as in core/kinematics.h.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/config.h"
#include "core/kinematics.h"
#include "core/marker_map.h"

namespace hb {

// A further joint that a coordinate drives (`also:`): the joint's value gets
// sign * scale * coordinate added (a convention in which one of our
// coordinates is a combination of the generator's, e.g. the plane of
// elevation of a shoulder whose axial rotation is measured from the plane).
struct GeneratorAlso {
  std::string joint;
  double sign = 1;
  double scale = 1;
};

// One fit-model coordinate -> generator joint line of the map.
struct GeneratorCoordinate {
  std::string coordinate;   // fit-model coordinate (motion library name)
  std::string joint;        // generator joint ("" = none: the generator lacks the motion)
  double sign = 1;          // +1 or -1
  double scale = 1;         // > 0
  double offset_deg = 0;    // generator joint value at coordinate 0, degrees
  std::vector<GeneratorAlso> also;  // further joints it adds to
  SourceMark mark;
};

struct GeneratorMap {
  MarkerMap markers;
  std::vector<GeneratorCoordinate> coordinates;
  std::string base_body;
  Eigen::Matrix3d root_from_base = Eigen::Matrix3d::Identity();  // columns: base axes in root
  std::vector<std::string> align;                                // keypoints
  std::vector<int> occlusion_geom_groups = {0, 1, 2, 3, 4, 5};
  std::string source;       // the file, for messages

  // Parses a map node (see the file comment). Throws hb::Error with
  // file:line for an unknown key, a missing section, a bad sign / scale /
  // offset, axes that are not a right-handed orthonormal frame, and the
  // marker map's own errors.
  static GeneratorMap FromConfig(const ConfigNode& node);
};

// The generator, checked against the fit model.
class Generator {
 public:
  // Loads `mjcf_path` with the map's markers and checks every name: a
  // keypoint set differing from the fit model's, a site or body A lacks, a
  // fit coordinate without a line (or a line for an unknown or root
  // coordinate), an unknown or dependent joint of A, a joint named twice, a
  // scale group the fit model does not have (or lacks), an unknown or moving
  // base body, an unknown align keypoint. Errors name the map file and
  // entry, or the MJCF file.
  static Generator Load(const std::string& mjcf_path, const GeneratorMap& map,
                        const KinematicModel& fit);

  const KinematicModel& model() const { return *model_; }
  const GeneratorMap& map() const { return map_; }
  // The fit model's root frame from A's world frame (rotation and the
  // alignment translation).
  const Eigen::Isometry3d& root_from_generator_world() const { return root_from_world_; }

  // A copy whose model is `varied` (the generator with a subject's anatomy,
  // synthetic/anatomy.h: it moves nothing at the reference pose, so the
  // base alignment stays). `varied` must have the generator's coordinates.
  Generator WithModel(std::shared_ptr<const KinematicModel> varied) const;
  // The subject's scales (the fit model's group order) in the generator's
  // group order (its map's scale_groups).
  std::vector<double> GeneratorScales(const std::vector<double>& fit_scales) const;

  struct Frames {
    MarkerPoints markers;                 // [T*J x 3] world (frame t, keypoint j at row t*J+j)
    std::vector<double> coordinates;      // [T][Q] fit coordinates as realised (NaN: A lacks it)
    std::vector<double> generator_values; // [T][Q_A] A's coordinates
    std::vector<Eigen::Isometry3d> world_from_generator_world;  // [T]
    std::vector<std::string> warnings;    // coordinates clamped into A's ranges
  };
  // Forward kinematics of A for fit coordinates `values` [T][Q] (the fit
  // model's coordinate order), the subject's `scales` (the fit model's group
  // order) and `offsets` [J x 3].
  Frames Generate(const std::vector<double>& values, int num_frames,
                  const std::vector<double>& scales, const MarkerPoints& offsets) const;

 private:
  Generator() = default;

  std::shared_ptr<const KinematicModel> model_;
  GeneratorMap map_;
  std::string source_;
  int fit_num_coordinates_ = 0;
  int root_first_ = -1;                   // fit coordinate index of root_tx
  struct Term {
    int generator = -1;                   // A's coordinate (-1: none or root)
    double sign = 1, scale = 1, offset = 0;  // offset in radians
    std::vector<std::pair<int, double>> also;  // (A's coordinate, sign * scale)
  };
  std::vector<Term> terms_;               // [Q] per fit coordinate
  std::vector<std::string> fit_names_;
  std::vector<int> scale_from_fit_;       // A's group g takes the fit's group scale_from_fit_[g]
  Eigen::Isometry3d root_from_world_ = Eigen::Isometry3d::Identity();
};

}  // namespace hb
