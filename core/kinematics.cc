// KinematicModel's names and kinds, MJCF loading, lookups by name and the
// conversions to and from MuJoCo's qpos and scaled mjModel. Building the model
// is in core/kinematics_build.cc, the forward kinematics in core/kinematics_impl.h
// and core/kinematics_evaluate.cc, the Jacobian in core/kinematics_jacobian.cc.
#include "core/kinematics.h"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>

#include <ceres/rotation.h>

#include <filesystem>
#include <fstream>
#include <mutex>

#include "core/error.h"
#include "core/input_limits.h"
#include "core/marker_map.h"

namespace hb {

namespace {

constexpr CoordinateKind kAllCoordinateKinds[] = {
    CoordinateKind::kHinge, CoordinateKind::kSlide, CoordinateKind::kFreePosition,
    CoordinateKind::kFreeRotation, CoordinateKind::kBallRotation};

Eigen::Matrix3d Hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d h;
  h << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return h;
}

}  // namespace

const char* JointKindName(JointKind kind) {
  switch (kind) {
    case JointKind::kFree: return "free";
    case JointKind::kBall: return "ball";
    case JointKind::kSlide: return "slide";
    case JointKind::kHinge: return "hinge";
  }
  return "?";
}

const char* CoordinateKindName(CoordinateKind kind) {
  switch (kind) {
    case CoordinateKind::kHinge: return "hinge";
    case CoordinateKind::kSlide: return "slide";
    case CoordinateKind::kFreePosition: return "free_position";
    case CoordinateKind::kFreeRotation: return "free_rotation";
    case CoordinateKind::kBallRotation: return "ball_rotation";
  }
  return "?";
}

std::optional<CoordinateKind> CoordinateKindFromName(const std::string& name) {
  for (CoordinateKind kind : kAllCoordinateKinds)
    if (name == CoordinateKindName(kind)) return kind;
  return std::nullopt;
}

std::vector<std::string> CoordinateKindNames() {
  std::vector<std::string> names;
  for (CoordinateKind kind : kAllCoordinateKinds) names.push_back(CoordinateKindName(kind));
  return names;
}

CoordinateUnit CoordinateKindUnit(CoordinateKind kind) {
  return kind == CoordinateKind::kSlide || kind == CoordinateKind::kFreePosition
             ? CoordinateUnit::kMetre
             : CoordinateUnit::kRadian;
}

Eigen::Matrix3d LeftJacobianSO3(const Eigen::Vector3d& r) {
  const double theta = r.norm();
  const Eigen::Matrix3d k = Hat(r);
  if (theta < 1e-4) return Eigen::Matrix3d::Identity() + 0.5 * k + (k * k) / 6.0;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + ((1 - std::cos(theta)) / t2) * k +
         ((theta - std::sin(theta)) / (t2 * theta)) * (k * k);
}

namespace {

// MuJoCo's warnings while one file loads; mju_user_warning is a global, so
// loads are serialised.
std::mutex mjcf_load_mutex;
std::string* mjcf_warnings = nullptr;

// A warning about the file (the XML parser's, the compiler's). Not those of
// the simulation step the compiler runs at the reference pose ("... Time =
// 0.0000."), which say nothing about the file's contents being read wrongly
// (the shipped model's near-singular inertia at the reference pose).
bool IsSimulationWarning(const std::string& text) {
  return text.find(" Time = ") != std::string::npos;
}

void CollectMjcfWarning(const char* message) {
  const std::string text(message);
  if (IsSimulationWarning(text)) return;
  if (mjcf_warnings) *mjcf_warnings += (mjcf_warnings->empty() ? "" : "; ") + text;
}

std::string TrimmedMujocoMessage(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (char& c : s)
    if (c == '\n') c = ' ';
  return s;
}

}  // namespace

mjModel_* LoadMjcfFile(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    HB_THROW(what, " '", path, "': is a directory, expected an MJCF file");
  if (!std::ifstream(path).good())
    HB_THROW(what, " '", path, "' cannot be read (missing or no permission)");
  std::lock_guard<std::mutex> lock(mjcf_load_mutex);
  std::string warnings;
  // MuJoCo's own handler would also write MUJOCO_LOG.TXT into the working
  // directory.
  void (*previous)(const char*) = mju_user_warning;
  mjcf_warnings = &warnings;
  mju_user_warning = CollectMjcfWarning;
  char error[1024] = "";
  mjModel* model = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  mju_user_warning = previous;
  mjcf_warnings = nullptr;
  if (model == nullptr)
    HB_THROW(what, " '", path, "': MuJoCo could not load it: ", TrimmedMujocoMessage(error));
  // A warning is an error: "XML contains a 'NaN'" loads a NaN body position
  // as 0 (a 0 mm bone).
  // (mj_loadXML also copies its last warning into `error`.)
  if (warnings.empty() && error[0] != '\0' && !IsSimulationWarning(error)) warnings = error;
  if (!warnings.empty()) {
    mj_deleteModel(model);
    HB_THROW(what, " '", path, "': MuJoCo warns: ", TrimmedMujocoMessage(warnings),
             " (handbench treats MuJoCo's warnings as errors)");
  }
  return model;
}

KinematicModel KinematicModel::Load(const std::string& mjcf_path, const MarkerMap& map) {
  mjModel* model = LoadMjcfFile(mjcf_path, "model file");
  std::unique_ptr<mjModel, void (*)(mjModel*)> owner(model, mj_deleteModel);
  return ReadingInput(mjcf_path, [&] { return FromMjModel(model, map, mjcf_path); });
}

KinematicModel KinematicModel::FromMjModel(const mjModel_* model, const MarkerMap& map,
                                           const std::string& source) {
  HB_CHECK(model != nullptr);
  KinematicModel km;
  mjModel* copy = mj_copyModel(nullptr, model);
  HB_CHECK(copy != nullptr, "mj_copyModel failed");
  km.mj_model_ = std::shared_ptr<const mjModel>(copy, [](const mjModel* m) {
    mj_deleteModel(const_cast<mjModel*>(m));
  });
  km.source_ = source;
  km.Build(map);
  return km;
}

std::vector<std::string> KinematicModel::CoordinateNames() const {
  std::vector<std::string> names;
  for (const Coordinate& c : coordinates_) names.push_back(c.name);
  return names;
}

std::vector<std::string> KinematicModel::KeypointNames() const {
  std::vector<std::string> names;
  for (const KinematicMarker& m : markers_) names.push_back(m.keypoint);
  return names;
}

int KinematicModel::CoordinateIndex(const std::string& name) const {
  for (int i = 0; i < num_coordinates(); ++i)
    if (coordinates_[i].name == name) return i;
  HB_THROW("model '", source_, "': ", UnknownNameMessage("coordinate", name, CoordinateNames()));
}

int KinematicModel::MarkerIndex(const std::string& keypoint) const {
  for (int i = 0; i < num_markers(); ++i)
    if (markers_[i].keypoint == keypoint) return i;
  HB_THROW("model '", source_, "': ", UnknownNameMessage("marker", keypoint, KeypointNames()));
}

int KinematicModel::BodyIndex(const std::string& name) const {
  std::vector<std::string> names;
  for (int i = 0; i < num_bodies(); ++i) {
    if (bodies_[i].name == name) return i;
    names.push_back(bodies_[i].name);
  }
  HB_THROW("model '", source_, "': ", UnknownNameMessage("body", name, names));
}

int KinematicModel::JointIndex(const std::string& name) const {
  std::vector<std::string> names;
  for (int i = 0; i < num_joints(); ++i) {
    if (joints_[i].name == name) return i;
    names.push_back(joints_[i].name);
  }
  HB_THROW("model '", source_, "': ", UnknownNameMessage("joint", name, names));
}

Eigen::VectorXd KinematicModel::NeutralCoordinates() const {
  Eigen::VectorXd q(num_coordinates());
  for (int i = 0; i < num_coordinates(); ++i) q[i] = coordinates_[i].neutral;
  return q;
}

Eigen::VectorXd KinematicModel::ToQpos(const Eigen::VectorXd& coordinates) const {
  CheckInputs(coordinates.data(), static_cast<int>(coordinates.size()), {}, {}, "");
  const mjModel* m = mj_model_.get();
  Eigen::VectorXd qpos = Eigen::Map<const Eigen::VectorXd>(m->qpos0, m->nq);
  KinematicFrames<double> frames;
  MarkerPoints markers(num_markers(), 3);
  const Eigen::VectorXd scales = UnitScales();
  Evaluate(coordinates.data(), scales.data(), static_cast<const double*>(nullptr), markers.data(),
           &frames);
  for (int j = 0; j < num_joints(); ++j) {
    const KinematicJoint& joint = joints_[j];
    const int adr = m->jnt_qposadr[j];
    switch (joint.kind) {
      case JointKind::kFree:
        qpos.segment<3>(adr) = coordinates.segment<3>(joint.coordinate);
        ceres::AngleAxisToQuaternion(coordinates.data() + joint.coordinate + 3, qpos.data() + adr + 3);
        break;
      case JointKind::kBall:
        ceres::AngleAxisToQuaternion(coordinates.data() + joint.coordinate, qpos.data() + adr);
        break;
      default: qpos[adr] = frames.joint_value[j]; break;
    }
  }
  return qpos;
}

Eigen::VectorXd KinematicModel::FromQpos(const Eigen::VectorXd& qpos) const {
  const mjModel* m = mj_model_.get();
  if (qpos.size() != m->nq)
    HB_THROW("model '", source_, "': qpos has ", qpos.size(), " values, the model has nq = ", m->nq);
  Eigen::VectorXd q(num_coordinates());
  for (int j = 0; j < num_joints(); ++j) {
    const KinematicJoint& joint = joints_[j];
    if (joint.coordinate < 0) continue;
    const int adr = m->jnt_qposadr[j];
    switch (joint.kind) {
      case JointKind::kFree: {
        q.segment<3>(joint.coordinate) = qpos.segment<3>(adr);
        Eigen::Vector4d quat = qpos.segment<4>(adr + 3).normalized();
        ceres::QuaternionToAngleAxis(quat.data(), q.data() + joint.coordinate + 3);
        break;
      }
      case JointKind::kBall: {
        Eigen::Vector4d quat = qpos.segment<4>(adr).normalized();
        ceres::QuaternionToAngleAxis(quat.data(), q.data() + joint.coordinate);
        break;
      }
      default: q[joint.coordinate] = qpos[adr]; break;
    }
  }
  return q;
}

mjModel_* KinematicModel::ScaledMjModel(const Eigen::VectorXd& scales) const {
  CheckInputs(NeutralCoordinates().data(), num_coordinates(), scales, {}, "");
  mjModel* m = mj_copyModel(nullptr, mj_model_.get());
  HB_CHECK(m != nullptr, "mj_copyModel failed");
  std::vector<double> s(num_bodies(), 1.0);
  for (int b = 0; b < num_bodies(); ++b)
    for (int g : bodies_[b].scale_groups) s[b] *= scales.size() ? scales[g] : 1.0;
  for (int b = 1; b < m->nbody; ++b)
    for (int k = 0; k < 3; ++k) m->body_pos[3 * b + k] *= s[m->body_parentid[b]];
  for (int i = 0; i < m->nsite; ++i)
    for (int k = 0; k < 3; ++k) m->site_pos[3 * i + k] *= s[m->site_bodyid[i]];
  for (int j = 0; j < m->njnt; ++j)
    for (int k = 0; k < 3; ++k) m->jnt_pos[3 * j + k] *= s[m->jnt_bodyid[j]];
  for (int b = 0; b < m->nbody; ++b)
    for (int k = 0; k < 3; ++k) m->body_ipos[3 * b + k] *= s[b];
  for (int g = 0; g < m->ngeom; ++g) {
    for (int k = 0; k < 3; ++k) {
      m->geom_pos[3 * g + k] *= s[m->geom_bodyid[g]];
      m->geom_size[3 * g + k] *= s[m->geom_bodyid[g]];
    }
    m->geom_rbound[g] *= s[m->geom_bodyid[g]];
    // MuJoCo's compiler marks geoms and sites that coincide with their body
    // (or inertial) frame and then ignores their pos: after scaling they no
    // longer coincide, so the shortcut must go.
    m->geom_sameframe[g] = 0;
  }
  for (int i = 0; i < m->nsite; ++i) m->site_sameframe[i] = 0;
  return m;
}

}  // namespace hb
