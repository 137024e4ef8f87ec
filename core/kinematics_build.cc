// Building a KinematicModel from an mjModel and a marker map (KinematicModel::Build
// and its stages) and the static term lists of the Jacobian path. The forward
// kinematics is in core/kinematics_impl.h and core/kinematics_evaluate.cc, the
// Jacobian in core/kinematics_jacobian.cc.
#include "core/kinematics.h"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>

#include <ceres/rotation.h>

#include <algorithm>
#include <functional>
#include <set>

#include "core/error.h"
#include "core/marker_map.h"

namespace hb {

namespace {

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

void KinematicModel::Build(const MarkerMap& map) {
  const mjModel* m = mj_model_.get();
  name_ = (m->names != nullptr && m->names[0] != '\0') ? std::string(m->names) : "model";
  BuildBodiesAndJoints(m);
  BuildCouplings(m);
  BuildCoordinates(m);
  BuildMarkers(m, map);
  BuildScaleGroups(m, map);
  BuildJacobianTerms();
  BuildJointMajorTerms();
  BuildScaleEntries();
  BuildShortcuts();
}

void KinematicModel::BuildBodiesAndJoints(const mjModel_* m) {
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
}

void KinematicModel::BuildCouplings(const mjModel_* m) {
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
}

void KinematicModel::BuildCoordinates(const mjModel_* m) {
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
}

void KinematicModel::BuildMarkers(const mjModel_* m, const MarkerMap& map) {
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
    marker.coordinates = MarkerCoordinates(marker.body);
    markers_.push_back(marker);
  }
}

std::vector<int> KinematicModel::MarkerCoordinates(int body) const {
  std::set<int> deps;
  for (int b = body; b > 0; b = bodies_[b].parent) {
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
  return std::vector<int>(deps.begin(), deps.end());
}

void KinematicModel::BuildScaleGroups(const mjModel_* m, const MarkerMap& map) {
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
}

void KinematicModel::BuildShortcuts() {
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

}  // namespace hb
