#pragma once

// The kinematic model (docs/architecture.md s.5): a kinematic description built from any
// MuJoCo model (mjModel) plus a marker map, and forward kinematics
//   (coordinates, scale per scale group, 3D offset per marker)
//     -> marker positions in world and the world pose of every body,
// templated on the scalar so that ceres::Jet passes through, with a double
// path that also returns the full Jacobian and a batched path over frames.
//
// Coordinates (the vector methods estimate), in joint order of the mjModel:
// - free joint: 6 coordinates <joint>_tx, _ty, _tz (body position in world,
//   metres) then <joint>_rx, _ry, _rz (Rodrigues rotation vector of
//   world_from_body, radians);
// - ball joint: 3 coordinates <joint>_rx, _ry, _rz (rotation vector of
//   parent-rotated frame, radians);
// - hinge / slide joint: 1 coordinate named as the joint (radians / metres),
//   equal to MuJoCo's qpos; the motion is qpos - qpos0 as in mj_kinematics;
// - a hinge/slide joint that is joint1 of an active MuJoCo joint equality is a
//   dependent joint and has no coordinate: its value follows the equality's
//   polynomial (polycoef) of joint2 (or is constant when joint2 is absent).
// Scales: one isotropic factor per scale group of the marker map; a body's
// scale is the product of the scales of the groups that list it (1 if none)
// and multiplies the offsets of its children (body_pos), its sites
// (site_pos) and its joint anchors (jnt_pos). Offsets: one 3D vector per
// marker, in the frame of the marker's body, metres, added after scaling.
// docs/model.md documents the layout of the shipped model.
//
// Conventions: world_from_body poses; rotations rotate body-frame vectors
// into world; Jacobian rows are outputs (row 3 m + k = coordinate k of marker m).

#include <array>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/angles.h"

struct mjModel_;

namespace hb {

class MarkerMap;

enum class JointKind { kFree, kBall, kSlide, kHinge };
// "free", "ball", "slide", "hinge".
const char* JointKindName(JointKind kind);

// Loads an MJCF file with mj_loadXML. MuJoCo's warnings (a NaN in the XML,
// ...) are errors, and MuJoCo's log file (MUJOCO_LOG.TXT) is not written.
// Throws hb::Error "WHAT 'PATH': ..." (a directory, unreadable, MuJoCo's
// error or warning). The caller owns the model (mj_deleteModel).
mjModel_* LoadMjcfFile(const std::string& path, const std::string& what);

// One joint of the mjModel.
struct KinematicJoint {
  std::string name;             // MJCF name ("joint<i>" when unnamed)
  JointKind kind = JointKind::kHinge;
  int body = 0;                 // index of the body that the joint moves
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit axis in the body frame (hinge, slide)
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero(); // jnt_pos in the body frame, metres
  bool has_anchor = false;      // anchor != 0
  double reference = 0;         // qpos0 of a hinge/slide (rad or m)
  bool limited = false;         // hinge/slide with a range (free/ball: false)
  double lower = -INFINITY;     // range, rad (hinge) or m (slide)
  double upper = INFINITY;
  int coordinate = -1;          // first coordinate index; -1 for a dependent joint
  int coupling = -1;            // index into couplings() for a dependent joint
};

// An active MuJoCo joint equality: value(dependent) - ref(dependent) =
//   a0 + a1 d + a2 d^2 + a3 d^3 + a4 d^4,  d = value(independent) - ref(independent).
struct JointCoupling {
  std::string name;       // equality name ("equality<i>" when unnamed)
  int dependent = -1;     // joint index (hinge or slide)
  int independent = -1;   // joint index; -1: the dependent joint is constant
  std::array<double, 5> polycoef{};
};

enum class CoordinateUnit { kRadian, kMetre };

// What a coordinate is, from the MuJoCo joint type (set by the loader), so
// that consumers (the joint-angle metric, stored results) need not guess it
// from the name:
enum class CoordinateKind {
  kHinge,         // angle of a hinge joint, radians (an anatomical joint angle)
  kSlide,         // displacement of a slide joint, metres
  kFreePosition,  // free joint: body position in world (_tx _ty _tz), metres
  kFreeRotation,  // free joint: rotation-vector component (_rx _ry _rz), radians
  kBallRotation,  // ball joint: rotation-vector component (_rx _ry _rz), radians
};
// "hinge", "slide", "free_position", "free_rotation", "ball_rotation" (the
// strings stored in HDF5 results; docs/hdf5_schema.md).
const char* CoordinateKindName(CoordinateKind kind);
// The inverse of CoordinateKindName; std::nullopt for any other string.
std::optional<CoordinateKind> CoordinateKindFromName(const std::string& name);
// Every kind's name, in enum order (for error messages).
std::vector<std::string> CoordinateKindNames();
// The unit of a kind's values: metres for kSlide and kFreePosition, else radians.
CoordinateUnit CoordinateKindUnit(CoordinateKind kind);

// One entry of the coordinate vector.
struct Coordinate {
  std::string name;     // see the file comment
  int joint = 0;        // joint index
  int component = 0;    // free: 0..5 (tx ty tz rx ry rz); ball: 0..2; hinge/slide: 0
  CoordinateKind kind = CoordinateKind::kHinge;   // from the joint type (see CoordinateKind)
  CoordinateUnit unit = CoordinateUnit::kRadian;  // = CoordinateKindUnit(kind)
  bool limited = false;
  double lower = -INFINITY;  // SI (rad or m)
  double upper = INFINITY;
  double neutral = 0;        // value in the model's reference pose (qpos0)
  // Limits in degrees for angular coordinates (metres for translations).
  double lower_display() const { return unit == CoordinateUnit::kRadian ? RadToDeg(lower) : lower; }
  double upper_display() const { return unit == CoordinateUnit::kRadian ? RadToDeg(upper) : upper; }
};

// One body of the tree (index 0 is the world).
struct KinematicBody {
  std::string name;
  int parent = -1;                                   // -1 for the world body
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();     // body_pos: origin in the parent frame, m
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // parent_from_body at zero motion (body_quat)
  bool identity_rotation = true;                     // rotation is exactly the identity
  int first_joint = 0;
  int num_joints = 0;
  std::vector<int> scale_groups;                     // groups listing this body
};

// A marker: a keypoint of the map at an MJCF site or a body origin.
struct KinematicMarker {
  std::string keypoint;
  std::string site;                                  // site name, or "body:<name>" for a body origin
  bool body_origin = false;                          // the map's "body:<name>": pos is zero
  int body = 0;                                      // body of the site (or the body itself)
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();     // site_pos in the body frame, m
  // Sorted coordinate indices that move this marker (its ancestors' joints and
  // the independent coordinates of their couplings): the only non-zero columns
  // of its rows of d markers / d coordinates.
  std::vector<int> coordinates;
};

struct ScaleGroup {
  std::string name;
  std::vector<int> bodies;
};

// world_from_body of one body.
template <typename T>
struct BodyPose {
  Eigen::Matrix<T, 3, 3> rotation = Eigen::Matrix<T, 3, 3>::Identity();
  Eigen::Matrix<T, 3, 1> position = Eigen::Matrix<T, 3, 1>::Zero();
};

// Per-call intermediate values of the forward kinematics (reusable between
// calls to avoid allocation). Filled by KinematicModel::Evaluate.
template <typename T>
struct KinematicFrames {
  std::vector<BodyPose<T>> bodies;                    // [nbody] world_from_body
  std::vector<T> body_scale;                          // [nbody]
  std::vector<T> joint_value;                         // [njoint] hinge/slide value
  std::vector<Eigen::Matrix<T, 3, 1>> joint_axis;     // [njoint] world axis (hinge, slide)
  std::vector<Eigen::Matrix<T, 3, 1>> joint_anchor;   // [njoint] world anchor
  std::vector<Eigen::Matrix<T, 3, 3>> joint_frame;    // [njoint] world rotation before a ball joint (other kinds: unset)
  std::vector<Eigen::Matrix<T, 3, 1>> body_offset;    // [nbody] parent rotation * body_pos (unscaled)
  std::vector<Eigen::Matrix<T, 3, 1>> anchor_shift;   // [nbody] origin shift per unit own scale
};

// Marker positions, one row per marker, metres in world.
using MarkerPoints = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

// Which form of d markers / d coordinates KinematicModel::Evaluate fills (the
// scale and offset derivatives are filled with either form).
enum class JacobianForm {
  kNone,     // markers and body poses only
  kDense,    // KinematicsResult::dmarkers_dcoordinates [3M x Q]
  kCompact,  // KinematicsResult::dmarkers_dcoordinates_compact (per-marker blocks)
};

// Output of the double path.
struct KinematicsResult {
  MarkerPoints markers;                        // [M x 3] world, m
  KinematicFrames<double> frames;              // frames.bodies = world pose of every body
  // Filled when a Jacobian is requested:
  // [3M x Q]; zero outside marker.coordinates (those entries are zeroed when
  // the matrix is first sized and never written again: do not write into them).
  Eigen::MatrixXd dmarkers_dcoordinates;
  Eigen::MatrixXd dmarkers_dscales;            // [3M x G]
  // d marker_m / d offset_m (= rotation of the marker's body); marker m does
  // not depend on other markers' offsets.
  std::vector<Eigen::Matrix3d> dmarker_doffset;  // [M]
  // Filled with JacobianForm::kCompact (dmarkers_dcoordinates is then left as
  // it was): the non-zero part of d markers / d coordinates, marker by marker.
  // Block m is 3 x K_m, K_m = markers()[m].coordinates.size(), column-major
  // (column i = d marker_m / d coordinate markers()[m].coordinates[i], the
  // values of the dense matrix's columns exactly), and starts at element
  // compact_offsets[m]; the blocks lie back to back in marker order.
  Eigen::VectorXd dmarkers_dcoordinates_compact;  // [3 * sum K_m]
  std::vector<int> compact_offsets;               // [M + 1]
  // Block m of the compact form, 3 x K_m.
  Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>> CompactJacobian(int m) const {
    return {dmarkers_dcoordinates_compact.data() + compact_offsets[m], 3,
            (compact_offsets[m + 1] - compact_offsets[m]) / 3};
  }
};

class KinematicModel {
 public:
  // Loads an MJCF file with MuJoCo and builds the model. Throws hb::Error
  // naming the file and passing on MuJoCo's message for a malformed model, and
  // naming the map entry (file:line), the missing site or body and the known
  // ones when the map does not fit the model.
  static KinematicModel Load(const std::string& mjcf_path, const MarkerMap& map);
  // Builds from a loaded mjModel (copied; the caller keeps ownership of `model`).
  static KinematicModel FromMjModel(const mjModel_* model, const MarkerMap& map,
                                    const std::string& source);

  KinematicModel(const KinematicModel&) = default;
  KinematicModel(KinematicModel&&) = default;
  KinematicModel& operator=(const KinematicModel&) = default;
  KinematicModel& operator=(KinematicModel&&) = default;

  // The mjModel it was built from (for geoms, rendering, reference kinematics).
  const mjModel_* mj_model() const { return mj_model_.get(); }
  const std::string& source() const { return source_; }  // MJCF path
  const std::string& name() const { return name_; }      // model name

  int num_coordinates() const { return static_cast<int>(coordinates_.size()); }
  int num_scales() const { return static_cast<int>(scale_groups_.size()); }
  int num_markers() const { return static_cast<int>(markers_.size()); }
  int num_bodies() const { return static_cast<int>(bodies_.size()); }
  int num_joints() const { return static_cast<int>(joints_.size()); }
  const std::vector<Coordinate>& coordinates() const { return coordinates_; }
  const std::vector<KinematicJoint>& joints() const { return joints_; }
  const std::vector<KinematicBody>& bodies() const { return bodies_; }
  const std::vector<KinematicMarker>& markers() const { return markers_; }
  const std::vector<ScaleGroup>& scale_groups() const { return scale_groups_; }
  const std::vector<JointCoupling>& couplings() const { return couplings_; }
  std::vector<std::string> CoordinateNames() const;
  std::vector<std::string> KeypointNames() const;
  // Index by name; throws hb::Error listing the known names.
  int CoordinateIndex(const std::string& name) const;
  int MarkerIndex(const std::string& keypoint) const;
  int BodyIndex(const std::string& name) const;
  int JointIndex(const std::string& name) const;

  // The reference pose (qpos0: root at its MJCF position), unit scales, zero offsets.
  Eigen::VectorXd NeutralCoordinates() const;
  Eigen::VectorXd UnitScales() const { return Eigen::VectorXd::Ones(num_scales()); }
  MarkerPoints ZeroOffsets() const { return MarkerPoints::Zero(num_markers(), 3); }

  // MuJoCo qpos (nq) for coordinates, dependent joints set by their couplings.
  Eigen::VectorXd ToQpos(const Eigen::VectorXd& coordinates) const;
  // Coordinates from a MuJoCo qpos (dependent joints' values are dropped).
  Eigen::VectorXd FromQpos(const Eigen::VectorXd& qpos) const;
  // A copy of the mjModel whose body_pos, site_pos and jnt_pos are multiplied
  // by the scales as the kinematics does (for reference computations and
  // rendering of a scaled subject). The caller frees it with mj_deleteModel.
  mjModel_* ScaledMjModel(const Eigen::VectorXd& scales) const;

  // Checked double path. Empty `scales` means unit scales, empty `offsets`
  // zero offsets. Throws hb::Error on a vector of the wrong length, a NaN or
  // infinite coordinate/scale/offset (naming it), or a scale <= 0.
  MarkerPoints Markers(const Eigen::VectorXd& coordinates, const Eigen::VectorXd& scales = {},
                       const MarkerPoints& offsets = {}) const;
  // Markers, body poses and (with_jacobian) the Jacobians, into `result`
  // (reused between calls without allocating once sized). Same checks.
  void Evaluate(const Eigen::VectorXd& coordinates, const Eigen::VectorXd& scales,
                const MarkerPoints& offsets, bool with_jacobian, KinematicsResult* result) const;
  // The same with the choice of Jacobian form: kDense is Evaluate(..., true, ...),
  // kNone Evaluate(..., false, ...); kCompact fills the per-marker blocks of
  // KinematicsResult::dmarkers_dcoordinates_compact instead of the dense
  // matrix (faster: no [3M x Q] matrix, which is mostly zeros).
  void Evaluate(const Eigen::VectorXd& coordinates, const Eigen::VectorXd& scales,
                const MarkerPoints& offsets, JacobianForm form, KinematicsResult* result) const;
  // Batched: one row of `coordinates` per frame ([F x Q]); shared scales and
  // offsets. Returns [F*M x 3] (frame f, marker m at row f*M+m). Errors name
  // the frame.
  MarkerPoints MarkersBatch(
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& coordinates,
      const Eigen::VectorXd& scales = {}, const MarkerPoints& offsets = {}) const;
  // Batched Evaluate: results->size() becomes F.
  void EvaluateBatch(
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& coordinates,
      const Eigen::VectorXd& scales, const MarkerPoints& offsets, bool with_jacobian,
      std::vector<KinematicsResult>* results) const;

  // Unchecked kernel, templated on the scalar (double, ceres::Jet<double, N>):
  // coordinates [Q], scales [G], offsets [M*3] (may be nullptr: zero),
  // markers [M*3] out (world, m); frames (nullable) receives the intermediate
  // frames incl. every body's world pose. The double path calls this same
  // code, so Jet and double values agree exactly.
  template <typename T>
  void Evaluate(const T* coordinates, const T* scales, const T* offsets, T* markers,
                KinematicFrames<T>* frames) const;
  // Convenience for cost functors.
  template <typename T>
  void Markers(const T* coordinates, const T* scales, const T* offsets, T* markers) const {
    KinematicFrames<T> frames;
    Evaluate(coordinates, scales, offsets, markers, &frames);
  }

 private:
  KinematicModel() = default;
  // Build and its stages, in order (core/kinematics_build.cc).
  void Build(const MarkerMap& map);
  void BuildBodiesAndJoints(const mjModel_* m);
  void BuildCouplings(const mjModel_* m);  // also coupling_order_
  void BuildCoordinates(const mjModel_* m);
  void BuildMarkers(const mjModel_* m, const MarkerMap& map);
  void BuildScaleGroups(const mjModel_* m, const MarkerMap& map);
  void BuildShortcuts();  // joint_unit_axis_, body_pos_mask_, marker_pos_mask_
  // Sorted coordinate indices that move a marker on `body` (KinematicMarker::coordinates).
  std::vector<int> MarkerCoordinates(int body) const;
  void CheckInputs(const double* coordinates, int num_coordinates, const Eigen::VectorXd& scales,
                   const MarkerPoints& offsets, const std::string& frame) const;
  // The preamble of MarkersBatch and EvaluateBatch: CheckInputs on every frame
  // (scales and offsets with frame 0), then the kernel's scales (*unit holds
  // unit scales when `scales` is empty) and offsets (nullptr when all zero).
  void CheckBatchInputs(
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& coordinates,
      const Eigen::VectorXd& scales, const MarkerPoints& offsets, Eigen::VectorXd* unit,
      const double** kernel_scales, const double** kernel_offsets) const;
  // The Jacobian of the double path (core/kinematics_jacobian.cc) and its stages:
  // d value / d independent coordinate of every joint through its couplings
  // into dv [njoint], the coordinate columns into jq_data (dense or compact,
  // columns of one joint `stride` apart), the scale columns and d marker / d offset.
  void Jacobian(const double* coordinates, const double* scales, JacobianForm form,
                KinematicsResult* result) const;
  void JointValueRates(const KinematicFrames<double>& frames, double* dv) const;
  void CoordinateColumns(const double* coordinates, const double* dv, bool dense, int stride,
                         double* jq_data, KinematicsResult* result) const;
  void ScaleColumns(const double* scales, KinematicsResult* result) const;
  // Stages of the templated Evaluate (core/kinematics_impl.h): scalar joint
  // values, body scales, body poses (joint by joint within a body) and markers.
  template <typename T>
  void EvaluateJointValues(const T* coordinates, KinematicFrames<T>* frames) const;
  template <typename T>
  void EvaluateBodyScales(const T* scales, KinematicFrames<T>* frames) const;
  template <typename T>
  void EvaluateBodyPoses(const T* coordinates, KinematicFrames<T>* frames) const;
  // Moves the pose (rot, pos) of a non-free body through its joint j; shift
  // accumulates the origin shift per unit own scale (s_own) of the anchors.
  template <typename T>
  void EvaluateJoint(int j, const T* coordinates, const T& s_own, Eigen::Matrix<T, 3, 3>* rot,
                     Eigen::Matrix<T, 3, 1>* pos, Eigen::Matrix<T, 3, 1>* shift,
                     KinematicFrames<T>* frames) const;
  template <typename T>
  void EvaluateMarkers(const T* offsets, const KinematicFrames<T>& frames, T* markers) const;
  void BuildJacobianTerms();

  // Static per-marker lists for the Jacobian path.
  struct JointTerm {
    int joint;   // joint on the marker's path to the root
    int column;  // first coordinate column it drives (through couplings for dependent joints)
    JointKind kind;
    bool first;  // first term of this marker that drives `column`
  };
  struct ScaleTerm {
    enum Kind { kSite, kAnchorShift, kBodyOffset } kind;
    int body;        // body whose site / anchor shift / offset vector is used
    int scale_body;  // body whose scale multiplies it
  };
  std::vector<std::vector<JointTerm>> marker_joint_terms_;
  // The markers a joint moves, as parallel arrays; the terms that write their
  // column come first, then those that add to it (a coupling onto a column
  // written by an earlier joint).
  struct JointMarkerTerms {
    std::vector<int> marker_element;  // 3 * marker (its row in the marker array)
    std::vector<int> dense;    // element of the joint's first column for the marker, dense form
    std::vector<int> compact;  // the same in the compact form
    int num_first = 0;         // terms [0, num_first) write, the others add
  };
  void BuildJointMajorTerms();
  std::vector<JointMarkerTerms> joint_terms_;  // [joint]
  std::vector<int> joint_columns_;                     // [joint] first column it drives
  std::vector<int> compact_offsets_;                   // [M + 1] see KinematicsResult
  std::vector<std::vector<ScaleTerm>> marker_scale_terms_;
  // The scale terms per marker regrouped by scale group (stable: in term
  // order within a group) without the terms that are always exactly zero, so
  // that each column of d marker / d scales sums in registers.
  struct ScaleEntry {
    int group;
    ScaleTerm::Kind kind;
    int body;
    int scale_body;  // body whose other groups' scales multiply; -1 when it has one group
  };
  void BuildScaleEntries();
  std::vector<std::vector<ScaleEntry>> marker_scale_entries_;
  // Static shortcuts of the forward kinematics (same values, fewer operations).
  std::vector<int> joint_unit_axis_;  // [joint] k when the axis is +-e_k exactly, else -1
  std::vector<int> body_pos_mask_;    // [body] non-zero components of body.pos (bit k)
  std::vector<int> marker_pos_mask_;  // [marker] non-zero components of marker.pos

  std::shared_ptr<const mjModel_> mj_model_;
  std::string source_;
  std::string name_;
  std::vector<KinematicBody> bodies_;
  std::vector<KinematicJoint> joints_;
  std::vector<Coordinate> coordinates_;
  std::vector<JointCoupling> couplings_;
  std::vector<int> coupling_order_;  // couplings in dependency order
  std::vector<KinematicMarker> markers_;
  std::vector<ScaleGroup> scale_groups_;
};

// Left Jacobian of SO(3) at rotation vector r: R(r + dr) ~ exp([J(r) dr]x) R(r),
// so d(R(r) y)/dr = -[R(r) y]x J(r). Series expansion below 1e-4 rad.
Eigen::Matrix3d LeftJacobianSO3(const Eigen::Vector3d& r);

}  // namespace hb

#include "core/kinematics_impl.h"
