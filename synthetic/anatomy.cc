#include "synthetic/anatomy.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <Eigen/Geometry>

#include "core/angles.h"
#include "core/error.h"
#include "core/kinematics.h"
#include "core/random.h"

namespace hb {
namespace {


std::string JointName(const mjModel* m, int j) {
  const char* n = mj_id2name(m, mjOBJ_JOINT, j);
  return n ? std::string(n) : StrCat("joint", j);
}

std::string EqualityName(const mjModel* m, int e) {
  const char* n = mj_id2name(m, mjOBJ_EQUALITY, e);
  return n ? std::string(n) : StrCat("equality", e);
}

// A unit vector perpendicular to `a` at angle `phi` on the circle of such
// vectors (the basis is fixed by `a` alone, so the draw is reproducible).
Eigen::Vector3d Perpendicular(const Eigen::Vector3d& a, double phi) {
  const Eigen::Vector3d helper =
      std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = a.cross(helper).normalized();
  const Eigen::Vector3d e2 = a.cross(e1);
  return std::cos(phi) * e1 + std::sin(phi) * e2;
}

}  // namespace

void AnatomyOptions::Check() const { Fields().Check(*this); }

const OptionFields<AnatomyOptions>& AnatomyOptions::Fields() {
  using O = AnatomyOptions;
  static const auto* f =
      &(*new OptionFields<O>("AnatomyOptions"))
           .Add("enabled", &O::enabled, "", "generate with a varied copy of the model")
           .Add("axis_tilt_sd_deg", &O::axis_tilt_sd_deg, "deg", "sd of each hinge axis tilt",
                Rule::Range(0, 30))
           .Add("joint_centre_sd_m", &O::joint_centre_sd_m, "m",
                "sd of each component of a hinge anchor's displacement", Rule::Range(0, 0.05))
           .Add("coupling_ratio_sd", &O::coupling_ratio_sd, "",
                "sd of the log factor on joint-coupling slopes", Rule::Range(0, 1))
           .Add("joints", &O::joints, "",
                "which hinges vary: hand (those moving hand keypoints only) or all",
                Rule::OneOf({"hand", "all"}));
  return *f;
}

SubjectAnatomy SampleAnatomy(const mjModel* m, const AnatomyOptions& options, uint64_t seed,
                             int index, const std::set<std::string>& hand_joints) {
  options.Check();
  if (index < 0) HB_THROW("SampleAnatomy: subject index ", index, " is negative");
  SubjectAnatomy out;
  if (!options.enabled) return out;
  const uint64_t subject_seed = DeriveSeed(DeriveSeed(seed, "anatomy"), static_cast<uint64_t>(index));
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] != mjJNT_HINGE) continue;
    if (options.joints == "hand" && !hand_joints.count(JointName(m, j))) continue;
    HingeVariation h;
    h.joint = JointName(m, j);
    h.id = j;
    const Eigen::Vector3d axis = Eigen::Vector3d(m->jnt_axis + 3 * j).normalized();
    {
      Rng rng(DeriveSeed(subject_seed, "tilt:" + h.joint));
      const double z = std::clamp(rng.Normal(), -3.0, 3.0);
      const double phi = rng.Uniform(0, 2 * M_PI);
      const double tau = DegToRad(options.axis_tilt_sd_deg) * z;
      h.axis = (std::cos(tau) * axis + std::sin(tau) * Perpendicular(axis, phi)).normalized();
      h.tilt_deg = RadToDeg(std::abs(tau));
    }
    {
      Rng rng(DeriveSeed(subject_seed, "anchor:" + h.joint));
      for (int k = 0; k < 3; ++k)
        h.anchor_shift_m[k] = options.joint_centre_sd_m * std::clamp(rng.Normal(), -3.0, 3.0);
    }
    out.hinges.push_back(std::move(h));
  }
  for (int e = 0; e < m->neq; ++e) {
    if (m->eq_type[e] != mjEQ_JOINT || !m->eq_active[e] || m->eq_obj2id[e] < 0) continue;
    if (m->jnt_type[m->eq_obj1id[e]] != mjJNT_HINGE) continue;
    if (options.joints == "hand" && !hand_joints.count(JointName(m, m->eq_obj1id[e]))) continue;
    CouplingVariation c;
    c.equality = EqualityName(m, e);
    c.id = e;
    Rng rng(DeriveSeed(subject_seed, "coupling:" + c.equality));
    c.slope_factor = PortableExp(options.coupling_ratio_sd * std::clamp(rng.Normal(), -3.0, 3.0));
    out.couplings.push_back(c);
  }
  return out;
}

std::set<std::string> HandJointNames(const KinematicModel& model,
                                     const std::vector<int>& hand_markers) {
  const std::set<int> hand(hand_markers.begin(), hand_markers.end());
  // A joint moves the markers on its body and the body's descendants.
  const auto& bodies = model.bodies();
  auto below = [&](int body, int ancestor) {
    for (int b = body; b >= 0; b = bodies[b].parent)
      if (b == ancestor) return true;
    return false;
  };
  std::set<std::string> out;
  for (const KinematicJoint& joint : model.joints()) {
    bool moves_hand = false, moves_other = false;
    for (int i = 0; i < model.num_markers(); ++i) {
      if (!below(model.markers()[i].body, joint.body)) continue;
      (hand.count(i) ? moves_hand : moves_other) = true;
    }
    if (moves_hand && !moves_other) out.insert(joint.name);
  }
  return out;
}

mjModel* ApplyAnatomy(const mjModel* model, const SubjectAnatomy& anatomy) {
  mjModel* m = mj_copyModel(nullptr, model);
  if (!m) HB_THROW("ApplyAnatomy: MuJoCo could not copy the model");
  try {
    for (const HingeVariation& h : anatomy.hinges) {
      const int j = h.id;
      if (j < 0 || j >= m->njnt || JointName(m, j) != h.joint)
        HB_THROW("ApplyAnatomy: the model has no joint '", h.joint, "' at index ", j);
      if (m->jnt_type[j] != mjJNT_HINGE) HB_THROW("ApplyAnatomy: joint '", h.joint, "' is not a hinge");
      if (!h.axis.allFinite() || std::abs(h.axis.norm() - 1) > 1e-9)
        HB_THROW("ApplyAnatomy: joint '", h.joint, "': the axis is not a unit vector");
      if (!h.anchor_shift_m.allFinite())
        HB_THROW("ApplyAnatomy: joint '", h.joint, "': the anchor shift is not finite");
      for (int k = 0; k < 3; ++k) {
        m->jnt_axis[3 * j + k] = h.axis[k];
        m->jnt_pos[3 * j + k] += h.anchor_shift_m[k];
      }
    }
    for (const CouplingVariation& c : anatomy.couplings) {
      const int e = c.id;
      if (e < 0 || e >= m->neq || EqualityName(m, e) != c.equality)
        HB_THROW("ApplyAnatomy: the model has no equality '", c.equality, "' at index ", e);
      if (m->eq_type[e] != mjEQ_JOINT)
        HB_THROW("ApplyAnatomy: equality '", c.equality, "' is not a joint equality");
      if (!(c.slope_factor > 0) || !std::isfinite(c.slope_factor))
        HB_THROW("ApplyAnatomy: equality '", c.equality, "': slope factor ",
                 FormatDouble(c.slope_factor), " is not a positive number");
      for (int k = 1; k <= 4; ++k) m->eq_data[mjNEQDATA * e + k] *= c.slope_factor;
    }
  } catch (...) {
    mj_deleteModel(m);
    throw;
  }
  return m;
}

}  // namespace hb
