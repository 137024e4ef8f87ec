#pragma once

// Self-occlusion of keypoints by the model's own geoms (docs/architecture.md s.7), by ray
// casts: for each frame, camera and keypoint, is the keypoint hidden from the
// camera centre by the model's geoms? Output [T][C][J] uint8 as
// GroundTruth::occluded (1 = hidden).
//
// The rule (docs/synthetic.md "Occlusion"). Keypoints are sites at joint
// centres or landmarks under the skin, so most lie inside the geoms of their
// own segments. A ray from the camera centre to the site is cast against every
// geom (MuJoCo's mju_rayGeom on the poses of mj_kinematics); a geom G whose
// surface the ray enters at distance x_enter < d_site - tolerance_m hides the
// site when
//   - the site is outside G (G lies between the camera and the site), or
//   - the site is inside G but the ray travels through G for more than the
//     site's depth in G (its distance to G's surface) plus skin_depth_m: the
//     site sits on the far side of G, under more than a layer of skin.
// So a finger joint centre (near the axis of its capsules) is visible from
// every side when nothing else is in the way, while the medial epicondyle is
// hidden from a camera on the lateral side by the arm it belongs to. This is
// why no body is "excluded" wholesale (mj_ray can exclude only one body, and
// a joint-centre site lies inside the geoms of both the parent and the child
// segment).
//
// Geoms: only those in OcclusionOptions::geom_groups occlude; a mesh or
// height field in those groups is an error (a model whose skin is primitive
// geoms in one group and whose bones are meshes in another, as MyoSuite's
// MyoArm, is checked with that group alone).
//
// Scaling: a subject's segment scales and marker offsets are applied to a copy
// of the mjModel, as core/kinematics.h does (a body's scale is the product of
// the scales of the groups listing it and multiplies its children's body_pos,
// its site_pos and jnt_pos; the offset of a marker is added to its site_pos
// after scaling), and in addition to the pos and size (and bounding radius) of
// the body's geoms, so that the geoms follow the scaled segments. The site
// positions that the rays aim at come from mj_kinematics on that same copy,
// so the check is self-consistent; they equal the kinematics' marker
// positions (tests/synthetic/occlusion_test.cc compares the two).

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "core/kinematics.h"
#include "core/marker_map.h"
#include "core/options.h"

struct mjModel_;
struct mjData_;

namespace hb {

// Owning pointers to MuJoCo objects.
struct MjModelDeleter {
  void operator()(mjModel_* m) const;
};
struct MjDataDeleter {
  void operator()(mjData_* d) const;
};
using MjModelPtr = std::unique_ptr<mjModel_, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData_, MjDataDeleter>;

// Loads an MJCF file with mj_loadXML. Throws hb::Error naming the file and
// passing on MuJoCo's message.
MjModelPtr LoadMjcf(const std::string& path);

// Site ids of `site_names` in `model`; throws hb::Error naming an unknown
// site and listing the model's sites.
std::vector<int> SiteIds(const mjModel_* model, const std::vector<std::string>& site_names);

struct OcclusionOptions {
  double tolerance_m = 0.001;   // hits within this distance in front of the site do not count, metres
  double skin_depth_m = 0.02;   // path through a geom containing the site allowed beyond the site's depth, metres
  std::vector<int> geom_groups = {0, 1, 2, 3, 4, 5};  // MuJoCo geom groups whose geoms occlude

  // Throws "OcclusionOptions::field = value. Violated constraint: rule".
  void Check() const;
  static const OptionFields<OcclusionOptions>& Fields();
};

// A keypoint the rays aim at: a site (site >= 0), or the origin of body
// `body` (site < 0: a marker map's "body:<name>").
struct OcclusionPoint {
  int site = -1;
  int body = -1;
};
// The points of a marker map's entries in `model` (sites or body origins);
// throws hb::Error naming an unknown site or body and listing the known ones.
std::vector<OcclusionPoint> OcclusionPoints(const mjModel_* model,
                                            const std::vector<MarkerMapEntry>& markers);

// A model prepared for occlusion rays (a private, possibly scaled, copy of
// an mjModel) and the sites it checks. Not thread-safe (it owns one mjData);
// use one per thread.
class OcclusionChecker {
 public:
  // Unscaled: the model's geometry as it is. `site_ids` are the keypoints (J).
  // Throws hb::Error for options that fail Check() or a bad site id, and for
  // geom types the ray test does not support (mesh, height field) naming the
  // geom.
  OcclusionChecker(const mjModel_* model, const std::vector<int>& site_ids,
                   const OcclusionOptions& options = OcclusionOptions());
  // Scaled for a subject: scale_groups[g] (bodies by name, as in the marker
  // map) gets scales[g]; marker_offsets_m [J][3] (empty: zero) are added to
  // the sites in their body frames. Throws hb::Error for a size mismatch,
  // an unknown body (naming the group and listing the bodies), a scale that
  // is not positive and finite.
  OcclusionChecker(const mjModel_* model, const std::vector<int>& site_ids,
                   const std::vector<ScaleGroupSpec>& scale_groups,
                   const std::vector<double>& scales,
                   const std::vector<double>& marker_offsets_m,
                   const OcclusionOptions& options = OcclusionOptions());
  // The same for keypoints that are sites or body origins (an offset of a
  // body origin is added in its body frame, as for a site).
  OcclusionChecker(const mjModel_* model, const std::vector<OcclusionPoint>& points,
                   const std::vector<ScaleGroupSpec>& scale_groups,
                   const std::vector<double>& scales,
                   const std::vector<double>& marker_offsets_m,
                   const OcclusionOptions& options = OcclusionOptions());
  ~OcclusionChecker();
  OcclusionChecker(OcclusionChecker&&) noexcept;
  OcclusionChecker& operator=(OcclusionChecker&&) noexcept;

  // The (scaled) copy the rays use.
  const mjModel_* model() const { return model_.get(); }
  int num_sites() const { return static_cast<int>(site_ids_.size()); }

  // Occlusion flags [T][C][J] (index (t * C + c) * J + j) for qpos [T][nq]
  // (rows of the copy's nq) and camera centres in world (metres; e.g.
  // Camera::CenterInWorld()). Throws hb::Error when qpos.size() != T * nq.
  std::vector<uint8_t> Compute(const std::vector<double>& qpos, int num_frames,
                               const std::vector<Eigen::Vector3d>& camera_centers_in_world);

  // One frame: runs mj_kinematics for `qpos` (nq numbers) and fills
  // occluded [C][J]; sites_in_world (nullable) receives the J site positions.
  void ComputeFrame(const double* qpos, const std::vector<Eigen::Vector3d>& camera_centers_in_world,
                    uint8_t* occluded, std::vector<Eigen::Vector3d>* sites_in_world = nullptr);

 private:
  void Init(const OcclusionOptions& options);

  MjModelPtr model_;
  MjDataPtr data_;
  std::vector<int> site_ids_;                 // [J] site, or -1 for a body origin
  std::vector<int> origin_bodies_;            // [J] body of a body-origin keypoint (-1: a site)
  std::vector<Eigen::Vector3d> origin_offsets_;  // [J] its offset in the body frame
  std::vector<int> geoms_;  // geoms that occlude (in the selected groups)
  OcclusionOptions options_;
};

}  // namespace hb
