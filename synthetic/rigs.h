#pragma once

// Synthetic camera rigs (docs/architecture.md s.7): presets that make a calibrated Rig
// from a few options.
//
// World frame of the presets (docs/synthetic.md "Rigs"): z up, origin on the
// floor below the thorax, the seated subject faces +x, +y is the subject's
// left. The right hand rests near the armrest point (0.35, -0.25, 0.75) m,
// the default `target_m`; every camera looks at the target.
//
//   flir8: the paper's rig (section II.B): 8 FLIR BlackFly S cameras of
//          2048x1536 px (Sony IMX265, 3.45 um pixels) at 30 fps, a mix of
//          F1.4/6 mm and F1.6/4.4-11 mm variable-focus lenses (set to 5.5-9
//          mm), with barrel distortion, at 1.3-2.5 m from the hand, heights
//          0.4-2.3 m, arranged so that a +-0.25 m box around the target stays
//          in every image.
//   ring:  num_cameras evenly spaced on a horizontal circle of radius_m around
//          the target at height_m, all looking at the target.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/data.h"
#include "core/options.h"

namespace hb {

// Options of MakeRig. Fields marked (ring) are used by the ring preset only;
// flir8 rejects values other than their defaults.
struct RigPresetOptions {
  std::string preset = "flir8";  // rig preset: flir8 or ring
  int num_cameras = 8;           // (ring) number of cameras
  double radius_m = 2.0;         // (ring) horizontal distance from the target, metres
  double height_m = 1.5;         // (ring) camera height above the floor (world z), metres
  std::vector<double> target_m = {0.35, -0.25, 0.75};  // point every camera looks at, world, metres
  int width = 2048;              // (ring) image width, pixels
  int height = 1536;             // (ring) image height, pixels
  double focal_px = 1739.13;     // (ring) focal length, pixels (6 mm / 3.45 um)
  // Lens model by mrcal name; "" = the preset's (flir8: OPENCV8, ring:
  // PINHOLE). Supported: PINHOLE, STEREOGRAPHIC, OPENCV4/5/8/12 (flir8's
  // distortion coefficients are truncated or zero-padded to fit).
  std::string lens_model;
  double fps_hz = 30;            // frame rate, Hz
  bool perturb = true;           // add small seeded perturbations (position, aim, roll, principal point)
  uint64_t seed = 0;             // seed of the perturbations

  // Throws "RigPresetOptions::field = value. Violated constraint: rule".
  void Check() const;
  static const OptionFields<RigPresetOptions>& Fields();
};

// A rig made by a preset, with its frame rate.
struct SyntheticRig {
  Rig rig;
  double fps_hz = 30;
  Eigen::Vector3d target_in_world = Eigen::Vector3d::Zero();  // metres
};

// Names of the rig presets ("flir8", "ring").
std::vector<std::string> RigPresetNames();

// Builds the preset's rig. Throws hb::Error for options that fail Check(), an
// unknown preset (listing the known ones), an unsupported lens model, or a
// ring-only option set for flir8. Deterministic in (options, seed).
SyntheticRig MakeRig(const RigPresetOptions& options);

// The rotation cam_from_world of a camera at `center` looking at `target`
// with the world's +z up in the image (camera y down), then rolled by
// roll_rad about its optical axis. Throws if center == target or the view
// direction is vertical.
RigidTransform LookAt(const Eigen::Vector3d& center_in_world,
                      const Eigen::Vector3d& target_in_world, double roll_rad = 0);

// Whether a camera sees a point: in front of it, inside the field of view
// that the image border spans (this guards against polynomial distortion
// folding far off-axis points back into the image), and projecting inside
// the image. Precomputes the border's field of view once per camera.
class ViewCheck {
 public:
  explicit ViewCheck(const Camera& camera);
  // The pixel of a visible point; nullopt when the camera does not see it.
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& p_in_world) const;
  const Camera& camera() const { return *camera_; }

 private:
  const Camera* camera_;
  double max_tan2_;  // largest (x^2 + y^2) / z^2 of a ray through the image border, with margin
};

// Indices of the cameras that see none of `points_in_world` (a point is seen
// as ViewCheck decides).
// Non-finite points are skipped. Used to warn about a rig in which a camera
// never sees the hand.
std::vector<int> CamerasNotSeeing(const Rig& rig,
                                  const std::vector<Eigen::Vector3d>& points_in_world);
// Same over every frame of `points` (all points, or only `point_indices`
// when non-empty, e.g. KeypointSet::hand_indices()).
std::vector<int> CamerasNotSeeing(const Rig& rig, const Points3D& points,
                                  const std::vector<int>& point_indices = {});

}  // namespace hb
