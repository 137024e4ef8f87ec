#include "synthetic/motions.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>

#include "core/angles.h"
#include "core/error.h"
#include "core/random.h"

namespace hb {
namespace {


const char* const kRootSuffixes[6] = {"_tx", "_ty", "_tz", "_rx", "_ry", "_rz"};

std::string JointName(const mjModel* m, int j) {
  const char* n = mj_id2name(m, mjOBJ_JOINT, j);
  return n ? std::string(n) : "joint" + std::to_string(j);
}

// Dependent joints: joint1 of an active joint equality.
std::vector<bool> DependentJoints(const mjModel* m) {
  std::vector<bool> dep(m->njnt, false);
  for (int e = 0; e < m->neq; ++e)
    if (m->eq_type[e] == mjEQ_JOINT && m->eq_active[e]) dep[m->eq_obj1id[e]] = true;
  return dep;
}

// A hand shape: flexion (MCP, PIP, DIP) and MCP abduction per finger, and the
// five thumb angles, degrees. See docs/synthetic.md "Motions" for the table.
struct Finger {
  double mcp, pip, dip, abduction;
};
struct Thumb {
  double cmc_flexion, cmc_abduction, mcp_flexion, mcp_abduction, ip_flexion;
};
struct HandShape {
  Finger index, middle, ring, little;
  Thumb thumb;
};

void AddShape(const HandShape& h, std::map<std::string, double>* pose) {
  auto& p = *pose;
  const std::pair<const char*, const Finger*> fingers[4] = {
      {"index", &h.index}, {"middle", &h.middle}, {"ring", &h.ring}, {"little", &h.little}};
  for (const auto& [name, f] : fingers) {
    const std::string n = name;
    p[n + "_mcp_flexion"] = DegToRad(f->mcp);
    p[n + "_pip_flexion"] = DegToRad(f->pip);
    p[n + "_dip_flexion"] = DegToRad(f->dip);
    p[n + "_mcp_abduction"] = DegToRad(f->abduction);
  }
  p["thumb_cmc_flexion"] = DegToRad(h.thumb.cmc_flexion);
  p["thumb_cmc_abduction"] = DegToRad(h.thumb.cmc_abduction);
  p["thumb_mcp_flexion"] = DegToRad(h.thumb.mcp_flexion);
  p["thumb_mcp_abduction"] = DegToRad(h.thumb.mcp_abduction);
  p["thumb_ip_flexion"] = DegToRad(h.thumb.ip_flexion);
}

// Finger presets (MCP, PIP, DIP flexion, MCP abduction), degrees.
constexpr Finger kRelaxed{20, 25, 10, 0};
constexpr Finger kStraight{2, 3, 2, 0};  // a few degrees off the 0 limits of PIP
constexpr Finger kFist{85, 95, 60, 0};

// Hand shapes. The thumb angles of B, D, F and O were chosen with a grid
// search on the shipped model's forward kinematics so that the thumb tip lands
// where the letter puts it (docs/synthetic.md gives the resulting distances,
// tests/synthetic/motions_test.cc checks them).
HandShape Shape(const std::string& letter) {
  if (letter == "rest") return {kRelaxed, kRelaxed, kRelaxed, kRelaxed, {5, 0, 10, 0, 10}};
  // A: fist, thumb extended alongside the radial side of the index.
  if (letter == "A") return {kFist, kFist, kFist, kFist, {0, 20, 10, 0, 10}};
  // B: flat fingers together (slight adduction), thumb flexed across the palm
  // as far as the model's thumb ranges allow (near the limits of all five).
  if (letter == "B")
    return {{2, 3, 2, -2}, {2, 3, 2, 0}, {2, 3, 2, -2}, {2, 3, 2, -3}, {-18, 38, -8, 13, 75}};
  // D: index extended; middle, ring, little curled onto the thumb tip.
  if (letter == "D")
    return {kStraight, {60, 75, 35, 0}, {65, 80, 40, 0}, {70, 80, 40, 0}, {10, 10, 45, 14, 35}};
  // F: index and thumb tips touching, the other fingers extended and spread.
  if (letter == "F")
    return {{45, 60, 30, 0}, {2, 3, 2, 0}, {2, 3, 2, 8}, {2, 3, 2, 12}, {15, 15, 5, 10, 10}};
  // L: index extended, thumb abducted away from it, others in a fist.
  if (letter == "L") return {kStraight, kFist, kFist, kFist, {-18, -27, 0, 0, 2}};
  // O: all fingers curved, thumb tip meeting the index and middle tips.
  if (letter == "O")
    return {{50, 55, 30, 0}, {50, 55, 30, 0}, {50, 55, 30, 0}, {50, 55, 30, 0}, {25, 15, 15, 5, 0}};
  // Open hand for reaching and for the static calibration pose.
  if (letter == "open")
    return {{2, 3, 2, 8}, {2, 3, 2, 0}, {2, 3, 2, 8}, {2, 3, 2, 12}, {-15, -20, 0, 0, 5}};
  // Cylindrical grasp of a ~6 cm object.
  if (letter == "grasp")
    return {{55, 60, 35, 0}, {55, 60, 35, 0}, {55, 60, 35, 0}, {55, 60, 35, 0}, {20, 15, 20, 5, 20}};
  HB_CHECK(false, "no hand shape ", letter);
  return {};
}

// Arm postures, degrees. The armrest posture: upper arm near vertical and
// slightly abducted (plane of elevation 0 = frontal plane), no axial rotation,
// so that the 90-deg-flexed forearm points straight ahead, horizontally.
std::map<std::string, double> Arm(double plane, double elevation, double rotation, double elbow,
                                  double pronation, double deviation, double flexion) {
  return {{"shoulder_elevation_plane", DegToRad(plane)}, {"shoulder_elevation", DegToRad(elevation)},
          {"shoulder_rotation", DegToRad(rotation)},     {"elbow_flexion", DegToRad(elbow)},
          {"pronation", DegToRad(pronation)},            {"wrist_deviation", DegToRad(deviation)},
          {"wrist_flexion", DegToRad(flexion)}};
}

// Forearm positions of the letter tasks (pronation coordinate, degrees):
// 0 = mid-prone (thumb up); the model's range is -80 .. 80 (AAOS).
constexpr double kSupinated = -70;
constexpr double kMidProne = 0;
constexpr double kPronated = 70;

std::map<std::string, double> Merge(std::map<std::string, double> a,
                                    const std::map<std::string, double>& b) {
  for (const auto& [k, v] : b) a[k] = v;
  return a;
}

std::map<std::string, double> PoseWith(const std::string& shape,
                                       const std::map<std::string, double>& arm) {
  std::map<std::string, double> pose = arm;
  AddShape(Shape(shape), &pose);
  return pose;
}

bool IsRootCoordinate(const std::string& name, const std::string& root, int* component) {
  if (root.empty() || name.size() != root.size() + 3 || name.compare(0, root.size(), root) != 0)
    return false;
  for (int c = 0; c < 6; ++c)
    if (name.compare(root.size(), 3, kRootSuffixes[c]) == 0) {
      *component = c;
      return true;
    }
  return false;
}

std::string Deg(double rad) { return FormatDouble(std::round(rad / kRadiansPerDegree * 1e4) / 1e4); }

}  // namespace

JointLimits JointLimits::FromModel(const mjModel* m) {
  JointLimits out;
  const std::vector<bool> dep = DependentJoints(m);
  for (int j = 0; j < m->njnt; ++j) {
    const std::string name = JointName(m, j);
    switch (m->jnt_type[j]) {
      case mjJNT_FREE:
        if (out.root_joint.empty())
          out.root_joint = name;
        else
          out.unsupported.push_back(name);
        break;
      case mjJNT_BALL:
        out.unsupported.push_back(name);
        break;
      case mjJNT_HINGE:
      case mjJNT_SLIDE: {
        if (dep[j]) {
          out.dependent.insert(name);
          break;
        }
        JointRange r;
        r.angular = m->jnt_type[j] == mjJNT_HINGE;
        r.limited = m->jnt_limited[j] != 0;
        if (r.limited) {
          r.lower = m->jnt_range[2 * j];
          r.upper = m->jnt_range[2 * j + 1];
        }
        out.ranges[name] = r;
        break;
      }
    }
  }
  return out;
}

std::vector<std::string> ModelCoordinateNames(const mjModel* m) {
  std::vector<std::string> names;
  const std::vector<bool> dep = DependentJoints(m);
  for (int j = 0; j < m->njnt; ++j) {
    const std::string name = JointName(m, j);
    if (m->jnt_type[j] == mjJNT_FREE) {
      for (const char* s : kRootSuffixes) names.push_back(name + s);
    } else if (m->jnt_type[j] == mjJNT_BALL) {
      for (int c = 3; c < 6; ++c) names.push_back(name + kRootSuffixes[c]);
    } else if (!dep[j]) {
      names.push_back(name);
    }
  }
  return names;
}

std::vector<double> QposFromCoordinates(const mjModel* m, const std::vector<std::string>& names,
                                        const std::vector<double>& values, int num_frames) {
  const size_t Q = names.size();
  if (num_frames < 0 || values.size() != static_cast<size_t>(num_frames) * Q)
    HB_THROW("QposFromCoordinates: ", values.size(), " values for ", num_frames, " frames x ", Q,
             " coordinates");
  // Where each named coordinate goes: (joint, component).
  const std::vector<bool> dep = DependentJoints(m);
  std::map<std::string, std::pair<int, int>> slots;
  for (int j = 0; j < m->njnt; ++j) {
    const std::string name = JointName(m, j);
    if (m->jnt_type[j] == mjJNT_FREE) {
      for (int c = 0; c < 6; ++c) slots[name + kRootSuffixes[c]] = {j, c};
    } else if (m->jnt_type[j] == mjJNT_BALL) {
      for (int c = 3; c < 6; ++c) slots[name + kRootSuffixes[c]] = {j, c};
    } else if (!dep[j]) {
      slots[name] = {j, 0};
    }
  }
  std::vector<std::pair<int, int>> where(Q);
  for (size_t q = 0; q < Q; ++q) {
    auto it = slots.find(names[q]);
    if (it == slots.end()) {
      std::vector<std::string> known;
      for (const auto& [k, v] : slots) known.push_back(k);
      HB_THROW(UnknownNameMessage("coordinate", names[q], known),
               " (dependent joints have no coordinate)");
    }
    where[q] = it->second;
  }
  const int nq = m->nq;
  std::vector<double> qpos(static_cast<size_t>(num_frames) * nq);
  for (int t = 0; t < num_frames; ++t) {
    double* qp = &qpos[static_cast<size_t>(t) * nq];
    std::copy(m->qpos0, m->qpos0 + nq, qp);
    // Rotation vectors of free/ball joints, gathered then converted.
    std::map<int, Eigen::Vector3d> rotvec;
    for (size_t q = 0; q < Q; ++q) {
      const double v = values[static_cast<size_t>(t) * Q + q];
      const auto [j, c] = where[q];
      const int adr = m->jnt_qposadr[j];
      if (m->jnt_type[j] == mjJNT_FREE && c < 3) {
        qp[adr + c] = v;
      } else if (m->jnt_type[j] == mjJNT_FREE || m->jnt_type[j] == mjJNT_BALL) {
        auto it = rotvec.find(j);
        if (it == rotvec.end()) it = rotvec.emplace(j, Eigen::Vector3d::Zero()).first;
        it->second[c - 3] = v;
      } else {
        qp[adr] = v;
      }
    }
    for (const auto& [j, r] : rotvec) {
      const double angle = r.norm();
      const Eigen::Quaterniond quat =
          angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, r / angle))
                    : Eigen::Quaterniond::Identity();
      const int adr = m->jnt_qposadr[j] + (m->jnt_type[j] == mjJNT_FREE ? 3 : 0);
      qp[adr] = quat.w();
      qp[adr + 1] = quat.x();
      qp[adr + 2] = quat.y();
      qp[adr + 3] = quat.z();
    }
    // Dependent joints, repeated so that chains of couplings settle.
    for (int pass = 0; pass < std::max(1, m->neq); ++pass) {
      for (int e = 0; e < m->neq; ++e) {
        if (m->eq_type[e] != mjEQ_JOINT || !m->eq_active[e]) continue;
        const int j1 = m->eq_obj1id[e], j2 = m->eq_obj2id[e];
        const mjtNum* a = m->eq_data + static_cast<size_t>(e) * mjNEQDATA;
        const int a1 = m->jnt_qposadr[j1];
        double value = a[0];
        if (j2 >= 0) {
          const int a2 = m->jnt_qposadr[j2];
          const double d = qp[a2] - m->qpos0[a2];
          value += d * (a[1] + d * (a[2] + d * (a[3] + d * a[4])));
        }
        qp[a1] = m->qpos0[a1] + value;
      }
    }
  }
  return qpos;
}

void MotionOptions::Check() const { Fields().Check(*this); }

const OptionFields<MotionOptions>& MotionOptions::Fields() {
  using O = MotionOptions;
  static const auto* f =
      &(*new OptionFields<O>("MotionOptions"))
           .Add("task", &O::task, "", "motion task", Rule::OneOf(MotionTaskNames()))
           .Add("duration_s", &O::duration_s, "s", "trial length", Rule::Positive())
           .Add("fps_hz", &O::fps_hz, "Hz", "frame rate", Rule::Positive())
           .Add("tremor_amplitude_deg", &O::tremor_amplitude_deg, "deg",
                "peak physiological tremor (8-12 Hz) per joint angle; 0 = none",
                Rule::Range(0, 5))
           .Add("pose_variability_deg", &O::pose_variability_deg, "deg",
                "sd of the per-trial perturbation of each key-pose angle", Rule::Range(0, 20))
           .Add("timing_variability", &O::timing_variability, "",
                "sd of key-time jitter as a fraction of the shorter adjacent segment",
                Rule::Range(0, 0.3))
           .Add("limit_margin_deg", &O::limit_margin_deg, "deg",
                "samples are clamped into [lower + margin, upper - margin]", Rule::Range(0, 10))
           .Add("seed", &O::seed, "", "seed of the variability and tremor");
  return *f;
}

std::vector<std::string> MotionTaskNames() {
  return {"A", "B", "D", "F", "L", "O", "calibration", "reach_grasp"};
}

std::map<std::string, double> RestPose() {
  return PoseWith("rest", Arm(0, 12, 0, 90, kSupinated, 0, 0));
}

std::vector<KeyPose> TaskKeyPoses(const std::string& task, double duration_s) {
  const std::vector<std::string> known = MotionTaskNames();
  if (std::find(known.begin(), known.end(), task) == known.end())
    HB_THROW(UnknownNameMessage("motion task", task, known));
  const double T = duration_s;
  std::vector<KeyPose> keys;
  auto add = [&](double fraction, std::map<std::string, double> values) {
    keys.push_back({fraction * T, std::move(values)});
  };
  if (task == "calibration") {
    // One static pose for the whole trial (only tremor moves).
    add(0, PoseWith("open", Arm(0, 12, 0, 90, kMidProne, 0, 0)));
    return keys;
  }
  if (task == "reach_grasp") {
    const auto rest = PoseWith("rest", Arm(0, 12, 0, 90, kMidProne, 0, 0));
    const auto reach_open = PoseWith("open", Arm(60, 45, 0, 45, kMidProne, 0, -15));
    const auto reach_grasp = PoseWith("grasp", Arm(60, 45, 0, 45, kMidProne, 0, -10));
    const auto moved = PoseWith("grasp", Arm(80, 40, 15, 70, 20, 5, -5));
    const auto released = PoseWith("open", Arm(80, 40, 15, 70, 20, 5, -5));
    add(0.00, rest);
    add(0.10, rest);
    add(0.30, reach_open);
    add(0.38, reach_grasp);
    add(0.45, reach_grasp);
    add(0.62, moved);
    add(0.68, released);
    add(0.72, released);
    add(0.90, rest);
    add(1.00, rest);
    return keys;
  }
  // Letters: rest (supinated) -> shape -> hold -> mid-prone -> hold -> pronated -> hold.
  const auto rest = RestPose();
  const auto shaped = PoseWith(task, Arm(0, 12, 0, 90, kSupinated, 0, 0));
  const auto mid = Merge(shaped, {{"pronation", DegToRad(kMidProne)}});
  const auto pronated = Merge(shaped, {{"pronation", DegToRad(kPronated)}});
  add(0.00, rest);
  add(0.05, rest);
  add(0.20, shaped);
  add(0.30, shaped);
  add(0.45, mid);
  add(0.55, mid);
  add(0.70, pronated);
  add(1.00, pronated);
  return keys;
}

double MinimumJerk(double tau) {
  tau = std::clamp(tau, 0.0, 1.0);
  return tau * tau * tau * (10 + tau * (-15 + 6 * tau));
}

double MinimumJerkVelocity(double tau) {
  if (tau <= 0 || tau >= 1) return 0;
  const double u = tau * (1 - tau);
  return 30 * u * u;
}

int Motion::CoordinateIndex(const std::string& name) const {
  for (size_t q = 0; q < coordinate_names.size(); ++q)
    if (coordinate_names[q] == name) return static_cast<int>(q);
  HB_THROW(UnknownNameMessage("coordinate", name, coordinate_names));
}

namespace {

// What each coordinate is to the sampler: the root (follows the thorax pose)
// or a joint of the limits.
struct CoordinateClasses {
  enum class Kind { kRoot, kJoint };
  std::vector<Kind> kind;              // [Q]
  std::vector<int> root_component;     // [Q] 0..5 (tx ty tz rx ry rz) for the root, else -1
  std::map<std::string, int> index;    // coordinate name -> q
  bool AngularJoint(int q, const std::vector<std::string>& names, const JointLimits& limits) const {
    return kind[q] == Kind::kJoint && limits.ranges.at(names[q]).angular;
  }
};

// Classifies the coordinates; throws for a name listed twice, a dependent
// joint or a name the limits do not know.
CoordinateClasses ClassifyCoordinates(const std::vector<std::string>& names,
                                      const JointLimits& limits, const std::string& what) {
  using Kind = CoordinateClasses::Kind;
  const int Q = static_cast<int>(names.size());
  CoordinateClasses classes;
  classes.kind.resize(Q);
  classes.root_component.assign(Q, -1);
  for (int q = 0; q < Q; ++q) {
    if (!classes.index.emplace(names[q], q).second)
      HB_THROW(what, ": coordinate '", names[q], "' listed twice");
    int c = -1;
    if (IsRootCoordinate(names[q], limits.root_joint, &c)) {
      classes.kind[q] = Kind::kRoot;
      classes.root_component[q] = c;
    } else if (limits.ranges.count(names[q])) {
      classes.kind[q] = Kind::kJoint;
    } else if (limits.dependent.count(names[q])) {
      HB_THROW(what, ": coordinate '", names[q],
               "' is a dependent joint (set by its joint equality); it has no coordinate");
    } else {
      std::vector<std::string> known;
      for (const auto& [k, r] : limits.ranges) known.push_back(k);
      if (!limits.root_joint.empty())
        for (const char* s : kRootSuffixes) known.push_back(limits.root_joint + s);
      HB_THROW(what, ": ", UnknownNameMessage("coordinate", names[q], known));
    }
  }
  return classes;
}

// Key times strictly increasing, within [0, duration].
void CheckKeyTimes(const std::vector<KeyPose>& key_poses, double duration_s,
                   const std::string& what) {
  for (size_t k = 0; k < key_poses.size(); ++k) {
    const double t = key_poses[k].time_s;
    if (!(t >= 0 && t <= duration_s))
      HB_THROW(what, ": key pose ", k, " at t = ", t, " s is outside [0, duration_s = ",
               duration_s, "]");
    if (k > 0 && !(t > key_poses[k - 1].time_s))
      HB_THROW(what, ": key pose ", k, " at t = ", t,
               " s does not come after key pose ", k - 1, " at t = ", key_poses[k - 1].time_s,
               " s (times must increase strictly)");
  }
}

// The raw key values [K][Q] and, per key and coordinate, whether the key
// changes the value (always at key 0).
struct RawKeys {
  std::vector<std::vector<double>> values;
  std::vector<std::vector<bool>> changed;
};

// A key pose's value of `name` (coordinate q), checked: not the root, finite,
// within the joint's range.
void CheckKeyValue(const std::string& name, double v, int k, const KeyPose& key,
                   const CoordinateClasses& classes, int q, const JointLimits& limits,
                   const std::string& what) {
  if (classes.kind[q] == CoordinateClasses::Kind::kRoot)
    HB_THROW(what, ": key pose ", k, " sets the root coordinate '", name,
             "'; the root follows the thorax pose");
  if (!std::isfinite(v))
    HB_THROW(what, ": key pose ", k, " (t = ", key.time_s, " s): ", name, " = ", v,
             " is not finite");
  const JointRange& r = limits.ranges.at(name);
  if (r.limited && (v < r.lower || v > r.upper)) {
    const bool below = v < r.lower;
    const bool ang = r.angular;
    HB_THROW(what, ": key pose ", k, " (t = ", key.time_s, " s): ", name, " = ",
             ang ? Deg(v) : FormatDouble(v), ang ? " deg" : " m", " is ",
             below ? "below its lower" : "above its upper", " limit ",
             ang ? Deg(below ? r.lower : r.upper) : FormatDouble(below ? r.lower : r.upper),
             ang ? " deg" : " m", " (joint range ", ang ? Deg(r.lower) : FormatDouble(r.lower),
             " .. ", ang ? Deg(r.upper) : FormatDouble(r.upper), ")");
  }
}

// Raw key values: the rest pose (the root at the thorax pose), then each key
// carries the previous.
RawKeys RawKeyValues(const std::vector<KeyPose>& key_poses, const std::vector<std::string>& names,
                     const CoordinateClasses& classes, const JointLimits& limits,
                     const ThoraxPose& thorax, bool strict, const std::string& what) {
  const int Q = static_cast<int>(names.size());
  const int K = static_cast<int>(key_poses.size());
  Eigen::Vector3d root_rotvec = Eigen::Vector3d::Zero();
  {
    const Eigen::AngleAxisd aa(thorax.world_from_thorax.normalized());
    root_rotvec = aa.axis() * aa.angle();
  }
  std::vector<double> current(Q, 0.0);
  for (int q = 0; q < Q; ++q) {
    if (classes.kind[q] == CoordinateClasses::Kind::kRoot) {
      const int c = classes.root_component[q];
      current[q] = c < 3 ? thorax.position_m[c] : root_rotvec[c - 3];
    }
  }
  // Coordinates the keys do not set start at the library's rest pose.
  for (const auto& [name, v] : RestPose()) {
    auto it = classes.index.find(name);
    if (it != classes.index.end()) current[it->second] = v;
  }
  RawKeys raw;
  raw.values.resize(K);
  raw.changed.assign(K, std::vector<bool>(Q, false));
  for (int k = 0; k < K; ++k) {
    for (const auto& [name, v] : key_poses[k].values) {
      auto it = classes.index.find(name);
      if (it == classes.index.end()) {
        if (!strict) continue;
        HB_THROW(what, ": key pose ", k, " (t = ", key_poses[k].time_s, " s) sets '", name,
                 "', which is not among the coordinates (", Join(names, ", "), ")");
      }
      const int q = it->second;
      CheckKeyValue(name, v, k, key_poses[k], classes, q, limits, what);
      if (k == 0 || v != current[q]) raw.changed[k][q] = true;
      current[q] = v;
    }
    raw.values[k] = current;
  }
  return raw;
}

// Per-trial variability: a coordinate gets fresh noise at the key poses
// where its raw value changes, so holds stay holds and a hand shape keeps
// its perturbation while the forearm turns. Streams are per coordinate
// name, so adding a coordinate does not change the others' numbers.
std::vector<std::vector<double>> PerturbedKeyValues(const MotionOptions& options,
                                                    const RawKeys& raw,
                                                    const std::vector<std::string>& names,
                                                    const CoordinateClasses& classes,
                                                    const JointLimits& limits) {
  const int Q = static_cast<int>(names.size());
  const int K = static_cast<int>(raw.values.size());
  const uint64_t pose_seed = DeriveSeed(options.seed, "motion_pose");
  std::vector<std::vector<double>> keyv = raw.values;
  const double pose_sd = DegToRad(options.pose_variability_deg);
  for (int q = 0; q < Q; ++q) {
    if (!classes.AngularJoint(q, names, limits)) continue;
    Rng rng(DeriveSeed(pose_seed, names[q]));
    double delta = 0;
    for (int k = 0; k < K; ++k) {
      if (raw.changed[k][q] || k == 0) delta = pose_sd > 0 ? rng.Normal(0, pose_sd) : 0;
      keyv[k][q] = raw.values[k][q] + delta;
    }
  }
  return keyv;
}

// Key-time jitter, bounded so that the order of the keys is kept.
std::vector<double> JitteredKeyTimes(const MotionOptions& options,
                                     const std::vector<KeyPose>& key_poses) {
  const int K = static_cast<int>(key_poses.size());
  std::vector<double> key_t(K);
  for (int k = 0; k < K; ++k) key_t[k] = key_poses[k].time_s;
  if (options.timing_variability > 0) {
    Rng rng(DeriveSeed(options.seed, "motion_timing"));
    std::vector<double> jittered = key_t;
    for (int k = 0; k < K; ++k) {
      const double jitter = rng.Normal();
      if (key_t[k] <= 0 || key_t[k] >= options.duration_s) continue;  // ends stay fixed
      double gap = options.duration_s;
      if (k > 0) gap = std::min(gap, key_t[k] - key_t[k - 1]);
      if (k + 1 < K) gap = std::min(gap, key_t[k + 1] - key_t[k]);
      gap = std::min({gap, key_t[k], options.duration_s - key_t[k]});
      jittered[k] = key_t[k] + std::clamp(options.timing_variability * gap * jitter, -0.4 * gap,
                                          0.4 * gap);
    }
    key_t = jittered;
  }
  return key_t;
}

// Tremor: per angular joint coordinate, three sinusoids of 8-12 Hz with
// random phases and weights summing to 1, times an amplitude in
// [0.5, 1] x tremor_amplitude: |tremor| <= tremor_amplitude.
struct Tremor {
  double amplitude = 0;
  double freq[3] = {0, 0, 0}, phase[3] = {0, 0, 0}, weight[3] = {0, 0, 0};
};

std::vector<Tremor> DrawTremor(const MotionOptions& options, const std::vector<std::string>& names,
                               const CoordinateClasses& classes, const JointLimits& limits) {
  const int Q = static_cast<int>(names.size());
  std::vector<Tremor> tremor(Q);
  const uint64_t tremor_seed = DeriveSeed(options.seed, "motion_tremor");
  for (int q = 0; q < Q; ++q) {
    if (!classes.AngularJoint(q, names, limits)) continue;
    Rng rng(DeriveSeed(tremor_seed, names[q]));
    Tremor& tr = tremor[q];
    tr.amplitude = DegToRad(options.tremor_amplitude_deg) * rng.Uniform(0.5, 1.0);
    double wsum = 0;
    for (int i = 0; i < 3; ++i) {
      tr.freq[i] = rng.Uniform(8, 12);
      tr.phase[i] = rng.Uniform(0, 2 * M_PI);
      tr.weight[i] = rng.Uniform(0.2, 1.0);
      wsum += tr.weight[i];
    }
    for (double& w : tr.weight) w /= wsum;
  }
  return tremor;
}

// Clamp band per coordinate (the joint range less the limit margin); a
// warning for each raw key value inside the margin.
void ClampBands(const MotionOptions& options, const RawKeys& raw,
                const std::vector<std::string>& names, const CoordinateClasses& classes,
                const JointLimits& limits, const std::string& what, std::vector<double>* lo_out,
                std::vector<double>* hi_out, std::vector<std::string>* warnings) {
  const int Q = static_cast<int>(names.size());
  const int K = static_cast<int>(raw.values.size());
  std::vector<double>& lo = *lo_out;
  std::vector<double>& hi = *hi_out;
  lo.assign(Q, -Rule::kInf);
  hi.assign(Q, Rule::kInf);
  for (int q = 0; q < Q; ++q) {
    if (classes.kind[q] != CoordinateClasses::Kind::kJoint) continue;
    const JointRange& r = limits.ranges.at(names[q]);
    if (!r.limited) continue;
    const double margin = r.angular ? DegToRad(options.limit_margin_deg) : 0;
    lo[q] = r.lower + margin;
    hi[q] = r.upper - margin;
    if (lo[q] > hi[q]) lo[q] = hi[q] = 0.5 * (r.lower + r.upper);
    for (int k = 0; k < K; ++k) {
      const double v = raw.values[k][q];
      if (v < lo[q] - 1e-12 || v > hi[q] + 1e-12) {
        warnings->push_back(StrCat(what, ": key pose ", k, ": ", names[q], " = ", Deg(v),
                                   " deg lies within the limit margin (",
                                   options.limit_margin_deg, " deg) and is clamped"));
      }
    }
  }
}

// The frames: minimum-jerk interpolation between the (perturbed) keys at the
// (jittered) key times, plus tremor, clamped; static_frame where the keys
// around the frame are equal. Fills timestamps_s, values and static_frame.
void SampleFrames(const MotionOptions& options, const std::vector<std::vector<double>>& keyv,
                  const std::vector<double>& key_t, const std::vector<Tremor>& tremor,
                  const std::vector<double>& lo, const std::vector<double>& hi,
                  const std::string& what, Motion* motion) {
  const int Q = static_cast<int>(tremor.size());
  const int K = static_cast<int>(keyv.size());
  const double frames = options.duration_s * options.fps_hz;
  if (!(frames >= 0.5 && frames < 1e8))
    HB_THROW(what, ": duration_s * fps_hz = ", frames,
             " frames; a trial needs at least 1 and at most 1e8 frames");
  const int T = static_cast<int>(std::llround(frames));
  motion->timestamps_s.resize(T);
  motion->values.resize(static_cast<size_t>(T) * Q);
  motion->static_frame.assign(T, 0);
  auto equal_keys = [&](int a, int b) { return keyv[a] == keyv[b]; };
  int seg = 0;
  for (int t = 0; t < T; ++t) {
    const double time = t / options.fps_hz;
    motion->timestamps_s[t] = time;
    while (seg + 1 < K && time >= key_t[seg + 1]) ++seg;
    double* row = &motion->values[static_cast<size_t>(t) * Q];
    if (time < key_t[0] || seg + 1 >= K) {
      const int k = time < key_t[0] ? 0 : K - 1;
      for (int q = 0; q < Q; ++q) row[q] = keyv[k][q];
      motion->static_frame[t] = 1;
    } else {
      const double s = MinimumJerk((time - key_t[seg]) / (key_t[seg + 1] - key_t[seg]));
      for (int q = 0; q < Q; ++q)
        row[q] = keyv[seg][q] + (keyv[seg + 1][q] - keyv[seg][q]) * s;
      motion->static_frame[t] = equal_keys(seg, seg + 1) ? 1 : 0;
    }
    for (int q = 0; q < Q; ++q) {
      const Tremor& tr = tremor[q];
      if (tr.amplitude > 0) {
        double v = 0;
        for (int i = 0; i < 3; ++i)
          v += tr.weight[i] * std::sin(2 * M_PI * tr.freq[i] * time + tr.phase[i]);
        row[q] += tr.amplitude * v;
      }
      row[q] = std::clamp(row[q], lo[q], hi[q]);
    }
  }
}

// The sampler shared by the library tasks and user key poses. `strict`:
// every name in the key poses must be a coordinate (user key poses); library
// tasks ignore joints the model does not have.
Motion Sample(const MotionOptions& options, const std::vector<KeyPose>& key_poses,
              const std::vector<std::string>& names, const JointLimits& limits,
              const ThoraxPose& thorax, bool strict, const std::string& what) {
  options.Check();
  if (key_poses.empty()) HB_THROW(what, ": no key poses");
  const CoordinateClasses classes = ClassifyCoordinates(names, limits, what);
  CheckKeyTimes(key_poses, options.duration_s, what);
  const RawKeys raw = RawKeyValues(key_poses, names, classes, limits, thorax, strict, what);

  Motion motion;
  motion.task = options.task;
  motion.fps_hz = options.fps_hz;
  motion.coordinate_names = names;
  const std::vector<std::vector<double>> keyv =
      PerturbedKeyValues(options, raw, names, classes, limits);
  const std::vector<double> key_t = JitteredKeyTimes(options, key_poses);
  motion.key_times_s = key_t;
  const std::vector<Tremor> tremor = DrawTremor(options, names, classes, limits);
  std::vector<double> lo, hi;
  ClampBands(options, raw, names, classes, limits, what, &lo, &hi, &motion.warnings);
  SampleFrames(options, keyv, key_t, tremor, lo, hi, what, &motion);
  return motion;
}

}  // namespace

Motion GenerateMotion(const MotionOptions& options, const std::vector<std::string>& names,
                      const JointLimits& limits, const ThoraxPose& thorax) {
  options.Check();
  return Sample(options, TaskKeyPoses(options.task, options.duration_s), names, limits, thorax,
                /*strict=*/false, "Motion task '" + options.task + "'");
}

Motion GenerateMotionFromKeyPoses(const MotionOptions& options,
                                  const std::vector<KeyPose>& key_poses,
                                  const std::vector<std::string>& names,
                                  const JointLimits& limits, const ThoraxPose& thorax) {
  MotionOptions o = options;
  // task is only recorded here: a user motion may have any name.
  const std::string task = o.task;
  o.task = MotionTaskNames().front();
  Motion m = Sample(o, key_poses, names, limits, thorax, /*strict=*/true,
                    "Key-pose motion '" + task + "'");
  m.task = task;
  return m;
}

}  // namespace hb
