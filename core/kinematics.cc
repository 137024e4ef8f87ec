#include "core/kinematics.h"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>

#include <ceres/rotation.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <set>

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

std::string NameOr(const mjModel* m, int type, int id, const std::string& fallback) {
  const char* name = mj_id2name(m, type, id);
  return name != nullptr && name[0] != '\0' ? std::string(name) : fallback;
}

std::vector<std::string> Names(const mjModel* m, int type, int count) {
  std::vector<std::string> names;
  for (int i = 0; i < count; ++i) {
    const char* name = mj_id2name(m, type, i);
    if (name != nullptr && name[0] != '\0') names.push_back(name);
  }
  return names;
}

std::string Where(const SourceMark& mark, const std::string& map_source) {
  if (mark.line > 0 || !mark.file.empty()) return mark.ToString();
  return "marker map " + map_source;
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

void KinematicModel::Build(const MarkerMap& map) {
  const mjModel* m = mj_model_.get();
  name_ = (m->names != nullptr && m->names[0] != '\0') ? std::string(m->names) : "model";

  // Bodies and joints, in mjModel order (parents precede children).
  bodies_.resize(m->nbody);
  for (int b = 0; b < m->nbody; ++b) {
    KinematicBody& body = bodies_[b];
    body.name = NameOr(m, mjOBJ_BODY, b, b == 0 ? "world" : "body" + std::to_string(b));
    body.parent = b == 0 ? -1 : m->body_parentid[b];
    body.pos = Eigen::Vector3d(m->body_pos + 3 * b);
    const mjtNum* q = m->body_quat + 4 * b;
    body.rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
    body.identity_rotation = body.rotation == Eigen::Matrix3d::Identity();
    body.first_joint = m->body_jntadr[b] >= 0 ? m->body_jntadr[b] : 0;
    body.num_joints = m->body_jntnum[b];
  }
  joints_.resize(m->njnt);
  for (int j = 0; j < m->njnt; ++j) {
    KinematicJoint& joint = joints_[j];
    joint.name = NameOr(m, mjOBJ_JOINT, j, "joint" + std::to_string(j));
    switch (m->jnt_type[j]) {
      case mjJNT_FREE: joint.kind = JointKind::kFree; break;
      case mjJNT_BALL: joint.kind = JointKind::kBall; break;
      case mjJNT_SLIDE: joint.kind = JointKind::kSlide; break;
      default: joint.kind = JointKind::kHinge; break;
    }
    joint.body = m->jnt_bodyid[j];
    joint.axis = Eigen::Vector3d(m->jnt_axis + 3 * j).normalized();
    joint.anchor = Eigen::Vector3d(m->jnt_pos + 3 * j);
    joint.has_anchor = joint.anchor != Eigen::Vector3d::Zero();
    const bool scalar = joint.kind == JointKind::kHinge || joint.kind == JointKind::kSlide;
    if (scalar) {
      joint.reference = m->qpos0[m->jnt_qposadr[j]];
      joint.limited = m->jnt_limited[j] != 0;
      if (joint.limited) {
        joint.lower = m->jnt_range[2 * j];
        joint.upper = m->jnt_range[2 * j + 1];
      }
    }
  }

  // Active joint equalities make their joint1 dependent.
  for (int e = 0; e < m->neq; ++e) {
    if (m->eq_type[e] != mjEQ_JOINT || !m->eq_active[e]) continue;
    JointCoupling c;
    c.name = NameOr(m, mjOBJ_EQUALITY, e, "equality" + std::to_string(e));
    c.dependent = m->eq_obj1id[e];
    c.independent = m->eq_obj2id[e];
    for (int k = 0; k < 5; ++k) c.polycoef[k] = m->eq_data[mjNEQDATA * e + k];
    KinematicJoint& dep = joints_[c.dependent];
    if (dep.coupling >= 0)
      HB_THROW("model '", source_, "': joint '", dep.name, "' is joint1 of two joint equalities ('",
               couplings_[dep.coupling].name, "' and '", c.name, "')");
    dep.coupling = static_cast<int>(couplings_.size());
    couplings_.push_back(c);
  }
  // Dependency order of the couplings (a dependent joint may drive another one).
  coupling_order_.clear();
  std::vector<int> state(couplings_.size(), 0);  // 0 new, 1 in progress, 2 done
  std::function<void(int)> visit = [&](int c) {
    if (state[c] == 2) return;
    if (state[c] == 1)
      HB_THROW("model '", source_, "': joint equalities form a cycle through '", couplings_[c].name, "'");
    state[c] = 1;
    const int ind = couplings_[c].independent;
    if (ind >= 0 && joints_[ind].coupling >= 0) visit(joints_[ind].coupling);
    state[c] = 2;
    coupling_order_.push_back(c);
  };
  for (size_t c = 0; c < couplings_.size(); ++c) visit(static_cast<int>(c));

  // Coordinates in joint order.
  coordinates_.clear();
  for (int j = 0; j < m->njnt; ++j) {
    KinematicJoint& joint = joints_[j];
    const int adr = m->jnt_qposadr[j];
    if (joint.kind == JointKind::kFree || joint.kind == JointKind::kBall) {
      joint.coordinate = num_coordinates();
      const bool free = joint.kind == JointKind::kFree;
      const mjtNum* quat = m->qpos0 + adr + (free ? 3 : 0);
      double aa[3];
      ceres::QuaternionToAngleAxis(quat, aa);
      const char* suffix[] = {"_tx", "_ty", "_tz", "_rx", "_ry", "_rz"};
      for (int k = free ? 0 : 3; k < 6; ++k) {
        Coordinate c;
        c.name = joint.name + suffix[k];
        c.joint = j;
        c.component = free ? k : k - 3;
        c.kind = !free   ? CoordinateKind::kBallRotation
                 : k < 3 ? CoordinateKind::kFreePosition
                         : CoordinateKind::kFreeRotation;
        c.unit = CoordinateKindUnit(c.kind);
        c.neutral = k < 3 ? m->qpos0[adr + k] : aa[k - 3];
        coordinates_.push_back(c);
      }
    } else if (joint.coupling < 0) {
      joint.coordinate = num_coordinates();
      Coordinate c;
      c.name = joint.name;
      c.joint = j;
      c.kind = joint.kind == JointKind::kHinge ? CoordinateKind::kHinge : CoordinateKind::kSlide;
      c.unit = CoordinateKindUnit(c.kind);
      c.limited = joint.limited;
      c.lower = joint.lower;
      c.upper = joint.upper;
      c.neutral = joint.reference;
      coordinates_.push_back(c);
    }
  }

  // Markers.
  markers_.clear();
  const std::vector<std::string> site_names = Names(m, mjOBJ_SITE, m->nsite);
  for (const MarkerMapEntry& entry : map.markers()) {
    KinematicMarker marker;
    marker.keypoint = entry.keypoint;
    if (!entry.body.empty()) {
      // A body origin (marker map "body:<name>"): position zero in that body.
      const int b = mj_name2id(m, mjOBJ_BODY, entry.body.c_str());
      if (b < 0)
        HB_THROW(Where(entry.mark, map.source()), ": keypoint '", entry.keypoint,
                 "' names a body that model '", source_, "' lacks: ",
                 UnknownNameMessage("body", entry.body, Names(m, mjOBJ_BODY, m->nbody)));
      marker.body_origin = true;
      marker.site = "body:" + entry.body;
      marker.body = b;
    } else {
      const int s = mj_name2id(m, mjOBJ_SITE, entry.site.c_str());
      if (s < 0)
        HB_THROW(Where(entry.mark, map.source()), ": keypoint '", entry.keypoint,
                 "' names a site that model '", source_, "' lacks: ",
                 UnknownNameMessage("site", entry.site, site_names));
      marker.site = entry.site;
      marker.body = m->site_bodyid[s];
      marker.pos = Eigen::Vector3d(m->site_pos + 3 * s);
    }
    // Site orientation does not matter for positions; offsets are in the body frame.
    std::set<int> deps;
    for (int b = marker.body; b > 0; b = bodies_[b].parent) {
      for (int j = bodies_[b].first_joint; j < bodies_[b].first_joint + bodies_[b].num_joints; ++j) {
        const KinematicJoint& joint = joints_[j];
        const int n = joint.kind == JointKind::kFree ? 6 : joint.kind == JointKind::kBall ? 3 : 1;
        if (joint.coordinate >= 0) {
          for (int k = 0; k < n; ++k) deps.insert(joint.coordinate + k);
        } else {
          // Follow the coupling chain to the independent coordinate.
          int jj = j;
          while (jj >= 0 && joints_[jj].coupling >= 0) jj = couplings_[joints_[jj].coupling].independent;
          if (jj >= 0) deps.insert(joints_[jj].coordinate);
        }
      }
    }
    marker.coordinates.assign(deps.begin(), deps.end());
    markers_.push_back(marker);
  }

  // Scale groups.
  scale_groups_.clear();
  const std::vector<std::string> body_names = Names(m, mjOBJ_BODY, m->nbody);
  for (const ScaleGroupSpec& spec : map.scale_groups()) {
    ScaleGroup group;
    group.name = spec.name;
    for (size_t i = 0; i < spec.bodies.size(); ++i) {
      const int b = mj_name2id(m, mjOBJ_BODY, spec.bodies[i].c_str());
      if (b <= 0)
        HB_THROW(Where(spec.body_marks[i], map.source()), ": scale group '", spec.name, "': ",
                 b == 0 ? std::string("the world body cannot be scaled")
                        : "model '" + source_ + "' lacks it: " +
                              UnknownNameMessage("body", spec.bodies[i], body_names));
      group.bodies.push_back(b);
      bodies_[b].scale_groups.push_back(num_scales());
    }
    scale_groups_.push_back(group);
  }
  BuildJacobianTerms();
  BuildJointMajorTerms();
  BuildScaleEntries();

  joint_unit_axis_.assign(joints_.size(), -1);
  for (size_t j = 0; j < joints_.size(); ++j) {
    const Eigen::Vector3d& a = joints_[j].axis;
    for (int k = 0; k < 3; ++k)
      if (std::abs(a(k)) == 1.0 && a((k + 1) % 3) == 0.0 && a((k + 2) % 3) == 0.0) joint_unit_axis_[j] = k;
  }
  body_pos_mask_.resize(bodies_.size());
  for (size_t b = 0; b < bodies_.size(); ++b) body_pos_mask_[b] = kinematics_internal::NonZeroMask(bodies_[b].pos);
  marker_pos_mask_.resize(markers_.size());
  for (size_t mk = 0; mk < markers_.size(); ++mk)
    marker_pos_mask_[mk] = kinematics_internal::NonZeroMask(markers_[mk].pos);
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

void KinematicModel::CheckInputs(const double* coordinates, int n, const Eigen::VectorXd& scales,
                                 const MarkerPoints& offsets, const std::string& frame) const {
  // The prefix is built only when there is an error (this runs on every call).
  auto who = [&] { return "model '" + source_ + "'" + frame; };
  if (n != num_coordinates())
    HB_THROW(who(), ": expected ", num_coordinates(), " coordinates (", Join(CoordinateNames(), ", "),
             "), got ", n);
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(coordinates[i]))
      HB_THROW(who(), ": coordinate ", i, " (", coordinates_[i].name, ") is ", coordinates[i],
               "; coordinates must be finite");
  if (scales.size() != 0) {
    if (scales.size() != num_scales()) {
      std::vector<std::string> names;
      for (const ScaleGroup& g : scale_groups_) names.push_back(g.name);
      HB_THROW(who(), ": expected ", num_scales(), " scales (", Join(names, ", "), "), got ",
               scales.size());
    }
    for (int g = 0; g < num_scales(); ++g)
      if (!std::isfinite(scales[g]) || scales[g] <= 0)
        HB_THROW(who(), ": scale of group '", scale_groups_[g].name, "' is ", scales[g],
                 "; scales must be finite and > 0");
  }
  if (offsets.size() != 0) {
    if (offsets.rows() != num_markers())
      HB_THROW(who(), ": expected ", num_markers(), " marker offsets (one 3D row per marker), got ",
               offsets.rows());
    for (int mk = 0; mk < num_markers(); ++mk)
      if (!offsets.row(mk).allFinite())
        HB_THROW(who(), ": offset of marker '", markers_[mk].keypoint, "' is not finite");
  }
}

MarkerPoints KinematicModel::Markers(const Eigen::VectorXd& coordinates,
                                     const Eigen::VectorXd& scales,
                                     const MarkerPoints& offsets) const {
  KinematicsResult result;
  Evaluate(coordinates, scales, offsets, false, &result);
  return result.markers;
}

void KinematicModel::Evaluate(const Eigen::VectorXd& coordinates, const Eigen::VectorXd& scales,
                              const MarkerPoints& offsets, bool with_jacobian,
                              KinematicsResult* result) const {
  Evaluate(coordinates, scales, offsets, with_jacobian ? JacobianForm::kDense : JacobianForm::kNone,
           result);
}

namespace {

// Offsets that are all zero are passed to the kernel as nullptr (x + 0 = x:
// the same values, without the offset terms).
const double* OffsetsOrNull(const MarkerPoints& offsets) {
  if (offsets.size() == 0) return nullptr;
  const double* o = offsets.data();
  for (Eigen::Index i = 0; i < offsets.size(); ++i)
    if (o[i] != 0.0) return o;
  return nullptr;
}

}  // namespace

void KinematicModel::Evaluate(const Eigen::VectorXd& coordinates, const Eigen::VectorXd& scales,
                              const MarkerPoints& offsets, JacobianForm form,
                              KinematicsResult* result) const {
  CheckInputs(coordinates.data(), static_cast<int>(coordinates.size()), scales, offsets, "");
  const Eigen::VectorXd unit = scales.size() == 0 ? UnitScales() : Eigen::VectorXd();
  const double* s = scales.size() == 0 ? unit.data() : scales.data();
  result->markers.resize(num_markers(), 3);
  Evaluate(coordinates.data(), s, OffsetsOrNull(offsets), result->markers.data(), &result->frames);
  if (form != JacobianForm::kNone) Jacobian(coordinates.data(), s, form, result);
}

MarkerPoints KinematicModel::MarkersBatch(
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& coordinates,
    const Eigen::VectorXd& scales, const MarkerPoints& offsets) const {
  const int frames = static_cast<int>(coordinates.rows());
  const int cols = static_cast<int>(coordinates.cols());
  for (int t = 0; t < frames; ++t)
    CheckInputs(coordinates.row(t).data(), cols, t == 0 ? scales : Eigen::VectorXd(),
                t == 0 ? offsets : MarkerPoints(), " frame " + std::to_string(t));
  const Eigen::VectorXd unit = scales.size() == 0 ? UnitScales() : Eigen::VectorXd();
  const double* s = scales.size() == 0 ? unit.data() : scales.data();
  const double* o = OffsetsOrNull(offsets);
  MarkerPoints out(static_cast<Eigen::Index>(frames) * num_markers(), 3);
  KinematicFrames<double> work;
  for (int t = 0; t < frames; ++t)
    Evaluate(coordinates.row(t).data(), s, o, out.data() + 3 * static_cast<size_t>(t) * num_markers(),
             &work);
  return out;
}

void KinematicModel::EvaluateBatch(
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& coordinates,
    const Eigen::VectorXd& scales, const MarkerPoints& offsets, bool with_jacobian,
    std::vector<KinematicsResult>* results) const {
  const int frames = static_cast<int>(coordinates.rows());
  const int cols = static_cast<int>(coordinates.cols());
  for (int t = 0; t < frames; ++t)
    CheckInputs(coordinates.row(t).data(), cols, t == 0 ? scales : Eigen::VectorXd(),
                t == 0 ? offsets : MarkerPoints(), " frame " + std::to_string(t));
  const Eigen::VectorXd unit = scales.size() == 0 ? UnitScales() : Eigen::VectorXd();
  const double* s = scales.size() == 0 ? unit.data() : scales.data();
  const double* o = OffsetsOrNull(offsets);
  results->resize(frames);
  for (int t = 0; t < frames; ++t) {
    KinematicsResult& r = (*results)[t];
    r.markers.resize(num_markers(), 3);
    Evaluate(coordinates.row(t).data(), s, o, r.markers.data(), &r.frames);
    if (with_jacobian) Jacobian(coordinates.row(t).data(), s, JacobianForm::kDense, &r);
  }
}

void KinematicModel::BuildJacobianTerms() {
  // Per marker, the joints on its path to the root (and the coordinate column
  // each drives) and the scaled vectors whose sum is its position: both are
  // static, so the Jacobian path walks flat lists.
  marker_joint_terms_.assign(markers_.size(), {});
  marker_scale_terms_.assign(markers_.size(), {});
  for (size_t mk = 0; mk < markers_.size(); ++mk) {
    const KinematicMarker& marker = markers_[mk];
    auto& jt = marker_joint_terms_[mk];
    auto& st = marker_scale_terms_[mk];
    if (!bodies_[marker.body].scale_groups.empty()) st.push_back({ScaleTerm::kSite, marker.body, marker.body});
    std::set<int> seen;  // columns already written by an earlier term of this marker
    for (int b = marker.body; b > 0; b = bodies_[b].parent) {
      const KinematicBody& body = bodies_[b];
      bool free = false;
      for (int j = body.first_joint; j < body.first_joint + body.num_joints; ++j) {
        const KinematicJoint& joint = joints_[j];
        free = free || joint.kind == JointKind::kFree;
        int column = joint.coordinate;
        if (column < 0) {
          int jj = j;
          while (jj >= 0 && joints_[jj].coupling >= 0) jj = couplings_[joints_[jj].coupling].independent;
          if (jj < 0) continue;  // constant joint: no column
          column = joints_[jj].coordinate;
        }
        const bool first = seen.insert(column).second;
        jt.push_back({j, column, joint.kind, first});
      }
      if (free) break;
      if (!body.scale_groups.empty() && body.num_joints > 0)
        st.push_back({ScaleTerm::kAnchorShift, b, b});
      if (body.parent > 0 && !bodies_[body.parent].scale_groups.empty())
        st.push_back({ScaleTerm::kBodyOffset, b, body.parent});
    }
  }
}

void KinematicModel::BuildJointMajorTerms() {
  // The same terms grouped by joint, so that the Jacobian path writes each
  // coordinate column top to bottom (contiguous in the column-major matrix).
  // `first` is recomputed in that (joint index) order.
  joint_terms_.assign(joints_.size(), {});
  joint_columns_.assign(joints_.size(), -1);
  std::vector<std::vector<int>> by_joint(joints_.size());
  for (size_t mk = 0; mk < markers_.size(); ++mk)
    for (const JointTerm& t : marker_joint_terms_[mk]) {
      by_joint[t.joint].push_back(static_cast<int>(mk));
      joint_columns_[t.joint] = t.column;
    }
  // Compact layout: marker blocks back to back, 3 values per dependency column.
  compact_offsets_.assign(markers_.size() + 1, 0);
  for (size_t mk = 0; mk < markers_.size(); ++mk)
    compact_offsets_[mk + 1] = compact_offsets_[mk] + 3 * static_cast<int>(markers_[mk].coordinates.size());
  const int ld = 3 * num_markers();
  std::set<std::pair<int, int>> seen;  // (marker, column)
  for (size_t j = 0; j < joints_.size(); ++j) {
    JointMarkerTerms& terms = joint_terms_[j];
    for (int pass = 0; pass < 2; ++pass)  // the writing terms, then the adding ones
      for (int mk : by_joint[j]) {
        const int column = joint_columns_[j];
        const bool first = seen.count({mk, column}) == 0;
        if (first != (pass == 0)) continue;
        const std::vector<int>& deps = markers_[mk].coordinates;
        const int index = static_cast<int>(std::lower_bound(deps.begin(), deps.end(), column) - deps.begin());
        HB_CHECK(index < static_cast<int>(deps.size()) && deps[index] == column);
        terms.marker_element.push_back(3 * mk);
        terms.dense.push_back(ld * column + 3 * mk);
        terms.compact.push_back(compact_offsets_[mk] + 3 * index);
        if (first) ++terms.num_first;
      }
    for (int mk : by_joint[j]) seen.insert({mk, joint_columns_[j]});
  }
}

void KinematicModel::BuildScaleEntries() {
  marker_scale_entries_.assign(markers_.size(), {});
  for (size_t mk = 0; mk < markers_.size(); ++mk) {
    std::vector<ScaleEntry>& entries = marker_scale_entries_[mk];
    for (const ScaleTerm& t : marker_scale_terms_[mk]) {
      // Terms whose vector is exactly zero in every pose add nothing.
      bool zero = false;
      switch (t.kind) {
        case ScaleTerm::kSite: zero = markers_[mk].pos == Eigen::Vector3d::Zero(); break;
        case ScaleTerm::kBodyOffset: zero = bodies_[t.body].pos == Eigen::Vector3d::Zero(); break;
        case ScaleTerm::kAnchorShift: {
          const KinematicBody& body = bodies_[t.body];
          zero = true;
          for (int j = body.first_joint; j < body.first_joint + body.num_joints; ++j)
            zero = zero && !joints_[j].has_anchor;
          break;
        }
      }
      if (zero) continue;
      const std::vector<int>& groups = bodies_[t.scale_body].scale_groups;
      for (int g : groups) entries.push_back({g, t.kind, t.body, groups.size() > 1 ? t.scale_body : -1});
    }
    std::stable_sort(entries.begin(), entries.end(),
                     [](const ScaleEntry& a, const ScaleEntry& b) { return a.group < b.group; });
  }
}

void KinematicModel::Jacobian(const double* coordinates, const double* scales, JacobianForm form,
                              KinematicsResult* r) const {
  const int nm = num_markers();
  const int ng = num_scales();
  const KinematicFrames<double>& f = r->frames;
  const int ld = 3 * nm;  // column-major leading dimension of the dense matrices
  const bool dense = form == JacobianForm::kDense;
  // Entries outside the dependency lists are zeroed only when the dense matrix
  // is (re)sized; the others are written on every call.
  double* jq_data;
  int stride;  // distance between the columns of one joint (free / ball joints)
  if (dense) {
    if (r->dmarkers_dcoordinates.rows() != ld || r->dmarkers_dcoordinates.cols() != num_coordinates())
      r->dmarkers_dcoordinates.setZero(ld, num_coordinates());
    jq_data = r->dmarkers_dcoordinates.data();
    stride = ld;
  } else {
    r->dmarkers_dcoordinates_compact.resize(compact_offsets_.back());
    r->compact_offsets = compact_offsets_;
    jq_data = r->dmarkers_dcoordinates_compact.data();
    stride = 3;
  }
  r->dmarkers_dscales.resize(ld, ng);
  r->dmarker_doffset.resize(nm);
  double* js_data = r->dmarkers_dscales.data();

  // d value / d (independent coordinate) of each scalar joint through its couplings.
  double dvalue[256];
  std::vector<double> dvalue_heap;
  double* dv = dvalue;
  if (num_joints() > 256) {
    dvalue_heap.resize(num_joints());
    dv = dvalue_heap.data();
  }
  for (int j = 0; j < num_joints(); ++j) dv[j] = 1.0;
  for (int c : coupling_order_) {
    const JointCoupling& k = couplings_[c];
    if (k.independent < 0) {
      dv[k.dependent] = 0.0;
      continue;
    }
    const double d = f.joint_value[k.independent] - joints_[k.independent].reference;
    const double* a = k.polycoef.data();
    dv[k.dependent] = (a[1] + d * (2 * a[2] + d * (3 * a[3] + d * 4 * a[4]))) * dv[k.independent];
  }

  // Coordinate columns, joint by joint, each term into its precomputed place.
  // The first term of a column for a marker writes it, later ones (couplings
  // onto the same coordinate) add; `i < num_first` is the same for a whole run
  // of terms, so the branch predicts well.
  const double* xs = r->markers.data();  // row-major [M x 3]
  for (int j = 0; j < num_joints(); ++j) {
    const JointMarkerTerms& terms = joint_terms_[j];
    const int n = static_cast<int>(terms.marker_element.size());
    if (n == 0) continue;
    const int* element = terms.marker_element.data();
    const int* dest = dense ? terms.dense.data() : terms.compact.data();
    const KinematicJoint& joint = joints_[j];
    const JointKind kind = joint.kind;
    if (kind == JointKind::kHinge) {
      const double a0 = dv[j] * f.joint_axis[j].x(), a1 = dv[j] * f.joint_axis[j].y(),
                   a2 = dv[j] * f.joint_axis[j].z();
      const double p0 = f.joint_anchor[j].x(), p1 = f.joint_anchor[j].y(), p2 = f.joint_anchor[j].z();
      for (int i = 0; i < n; ++i) {
        const double* x = xs + element[i];
        const double d0 = x[0] - p0, d1 = x[1] - p1, d2 = x[2] - p2;
        const double v0 = a1 * d2 - a2 * d1;
        const double v1 = a2 * d0 - a0 * d2;
        const double v2 = a0 * d1 - a1 * d0;
        double* out = jq_data + dest[i];
        if (i < terms.num_first) {
          out[0] = v0;
          out[1] = v1;
          out[2] = v2;
        } else {
          out[0] += v0;
          out[1] += v1;
          out[2] += v2;
        }
      }
    } else if (kind == JointKind::kSlide) {
      const Eigen::Vector3d a = dv[j] * f.joint_axis[j];
      for (int i = 0; i < n; ++i) {
        double* out = jq_data + dest[i];
        if (i < terms.num_first) {
          out[0] = a.x();
          out[1] = a.y();
          out[2] = a.z();
        } else {
          out[0] += a.x();
          out[1] += a.y();
          out[2] += a.z();
        }
      }
    } else {
      // d x / d r = -[x - anchor]x W, W the world angular velocity per unit
      // rotation-vector rate: columns W_k x (x - anchor). A free joint first
      // has its three translation columns (identity).
      const bool free = kind == JointKind::kFree;
      const Eigen::Vector3d r_vec(coordinates + joint.coordinate + (free ? 3 : 0));
      const Eigen::Matrix3d w = free ? LeftJacobianSO3(r_vec)
                                     : Eigen::Matrix3d(f.joint_frame[j] * LeftJacobianSO3(r_vec));
      const int shift = free ? 3 : 0;
      const Eigen::Vector3d& p = f.joint_anchor[j];
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d d = Eigen::Vector3d(xs + element[i]) - p;
        double* out = jq_data + dest[i];
        for (int k = 0; k < shift; ++k) {
          double* o = out + stride * k;
          o[0] = k == 0 ? 1.0 : 0.0;
          o[1] = k == 1 ? 1.0 : 0.0;
          o[2] = k == 2 ? 1.0 : 0.0;
        }
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3d v = w.col(k).cross(d);
          double* o = out + stride * (shift + k);
          o[0] = v.x();
          o[1] = v.y();
          o[2] = v.z();
        }
      }
    }
  }

  // Scales: positions are linear in each body scale, d x / d group = v *
  // (the other groups' scales of that body); each column summed in registers.
  for (int mk = 0; mk < nm; ++mk) {
    const KinematicMarker& marker = markers_[mk];
    const Eigen::Matrix3d& rb = f.bodies[marker.body].rotation;
    r->dmarker_doffset[mk] = rb;
    const std::vector<ScaleEntry>& entries = marker_scale_entries_[mk];
    size_t e = 0;
    double* js = js_data + 3 * mk;
    for (int g = 0; g < ng; ++g, js += ld) {
      double a0 = 0.0, a1 = 0.0, a2 = 0.0;
      for (; e < entries.size() && entries[e].group == g; ++e) {
        const ScaleEntry& t = entries[e];
        Eigen::Vector3d v;
        switch (t.kind) {
          case ScaleTerm::kSite: v = rb * marker.pos; break;
          case ScaleTerm::kAnchorShift: v = f.anchor_shift[t.body]; break;
          default: v = f.body_offset[t.body]; break;
        }
        if (t.scale_body >= 0) {
          double factor = 1.0;
          for (int h : bodies_[t.scale_body].scale_groups)
            if (h != g) factor *= scales[h];
          v *= factor;
        }
        a0 += v.x();
        a1 += v.y();
        a2 += v.z();
      }
      js[0] = a0;
      js[1] = a1;
      js[2] = a2;
    }
  }
}

}  // namespace hb
