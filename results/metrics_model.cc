#include "results/metrics.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "core/angles.h"
#include "core/error.h"
#include "results/metrics_internal.h"

namespace hb {

// The helpers the metric files share.
using namespace metrics_internal;  // NOLINT(build/namespaces)

// ---------------------------------------------------------------------------
// Joint angles and scales
// ---------------------------------------------------------------------------

namespace {

// Frame count of a [T][Q] row-major array; throws when it does not divide.
int FramesOf(const std::vector<double>& values, size_t num_names, const char* what) {
  if (num_names == 0) {
    if (!values.empty())
      HB_THROW("JointAngleRmse: ", what, " has ", values.size(),
               " joint angles but no joint names");
    return 0;
  }
  if (values.size() % num_names != 0)
    HB_THROW("JointAngleRmse: ", what, " has ", values.size(), " joint angles for ", num_names,
             " joint names; expected frames x ", num_names);
  return static_cast<int>(values.size() / num_names);
}

std::string PrefixGroup(const std::string& joint) { return joint.substr(0, joint.find('_')); }

// Throws unless `kinds` is empty (unknown) or has one kind per name.
void CheckKinds(const std::vector<CoordinateKind>& kinds, size_t num_names, const char* what) {
  if (!kinds.empty() && kinds.size() != num_names)
    HB_THROW("JointAngleRmse: ", what, " has ", kinds.size(), " joint kinds for ", num_names,
             " joint names; expected one per name, or none when unknown");
}

// The fallback for data without kinds: free and ball joint coordinates are
// named <joint>_tx _ty _tz _rx _ry _rz (core/kinematics.h).
bool HasPoseSuffix(const std::string& name) {
  static const char* kSuffixes[] = {"_tx", "_ty", "_tz", "_rx", "_ry", "_rz"};
  for (const char* suffix : kSuffixes)
    if (name.size() > 3 && name.compare(name.size() - 3, 3, suffix) == 0) return true;
  return false;
}

// Which ground-truth coordinates are joint angles, and the note saying why.
struct CoordinateSelection {
  std::vector<size_t> selected;       // ground-truth indices, in order
  std::vector<std::string> excluded;  // ground-truth names, in order
  std::string note;
};

CoordinateSelection SelectJointAngles(const Reconstruction& reconstruction,
                                      const GroundTruth& ground_truth) {
  const std::vector<std::string>& gt_names = ground_truth.joint_names;
  std::map<std::string, CoordinateKind> est_kind;
  for (size_t q = 0; q < reconstruction.joint_kinds.size(); ++q)
    est_kind[reconstruction.joint_names[q]] = reconstruction.joint_kinds[q];
  // Coordinates the method marks unobserved (held at neutral, not a result).
  std::set<std::string> unobserved;
  if (reconstruction.joint_determinacy.size() == reconstruction.joint_names.size())
    for (size_t q = 0; q < reconstruction.joint_names.size(); ++q)
      if (reconstruction.joint_determinacy[q] == Determinacy::kUnobserved)
        unobserved.insert(reconstruction.joint_names[q]);
  std::vector<std::string> excluded_unobserved;

  CoordinateSelection out;
  int from_truth = 0, from_estimate = 0, by_suffix = 0;
  std::map<CoordinateKind, int> excluded_by_kind;
  std::vector<std::string> excluded_by_suffix;
  for (size_t q = 0; q < gt_names.size(); ++q) {
    const auto est = est_kind.find(gt_names[q]);
    bool joint_angle;
    if (!ground_truth.joint_kinds.empty()) {
      const CoordinateKind kind = ground_truth.joint_kinds[q];
      if (est != est_kind.end() && est->second != kind)
        HB_THROW("JointAngleRmse: coordinate '", gt_names[q], "' is ", CoordinateKindName(kind),
                 " in the ground truth but ", CoordinateKindName(est->second),
                 " in the reconstruction");
      ++from_truth;
      joint_angle = kind == CoordinateKind::kHinge;
      if (!joint_angle) ++excluded_by_kind[kind];
    } else if (est != est_kind.end()) {
      ++from_estimate;
      joint_angle = est->second == CoordinateKind::kHinge;
      if (!joint_angle) ++excluded_by_kind[est->second];
    } else {
      ++by_suffix;
      joint_angle = !HasPoseSuffix(gt_names[q]);
      if (!joint_angle) excluded_by_suffix.push_back(gt_names[q]);
    }
    if (joint_angle && unobserved.count(gt_names[q])) {
      joint_angle = false;
      excluded_unobserved.push_back(gt_names[q]);
    }
    if (joint_angle) {
      out.selected.push_back(q);
    } else {
      out.excluded.push_back(gt_names[q]);
    }
  }

  // "joint angles: 28 of 34 coordinates, hinge by kind (from the ground
  // truth); excluded 6: free_position 3, free_rotation 3".
  std::vector<std::string> sources;
  const bool mixed = (from_truth > 0) + (from_estimate > 0) + (by_suffix > 0) > 1;
  auto source = [&](int n, const std::string& what) {
    if (n > 0) sources.push_back(mixed ? StrCat(what, " for ", n) : what);
  };
  source(from_truth, "hinge by kind (from the ground truth)");
  source(from_estimate, "hinge by kind (from the reconstruction)");
  source(by_suffix, "kinds unknown: by name suffix");
  std::vector<std::string> reasons;
  for (const auto& [kind, n] : excluded_by_kind)
    reasons.push_back(StrCat(CoordinateKindName(kind), " ", n));
  if (!excluded_by_suffix.empty())
    reasons.push_back(StrCat("named *_tx/_ty/_tz/_rx/_ry/_rz (free or ball joint pose) ",
                             excluded_by_suffix.size(), " (", Join(excluded_by_suffix, ", "), ")"));
  if (!excluded_unobserved.empty())
    reasons.push_back(StrCat("unobserved by the method's keypoints ", excluded_unobserved.size(),
                             " (", Join(excluded_unobserved, ", "), ")"));
  out.note =
      StrCat("joint angles: ", out.selected.size(), " of ", gt_names.size(), " coordinates, ",
             sources.empty() ? std::string("none") : Join(sources, ", "), "; excluded ",
             out.excluded.size(), reasons.empty() ? std::string() : ": " + Join(reasons, ", "));
  return out;
}

bool InGroup(const JointGroup& group, const std::string& joint) {
  for (const std::string& j : group.joints)
    if (j == joint) return true;
  for (const std::string& p : group.prefixes)
    if (joint.compare(0, p.size(), p) == 0) return true;
  return false;
}

// Groups: explicit, or one per name prefix of the selected joints, in their
// order.
std::vector<JointGroup> EffectiveGroups(const std::vector<JointGroup>& groups,
                                        const std::vector<std::string>& selected_names) {
  std::vector<JointGroup> effective = groups;
  if (effective.empty()) {
    for (const std::string& name : selected_names) {
      const std::string prefix = PrefixGroup(name);
      auto it = std::find_if(effective.begin(), effective.end(),
                             [&](const JointGroup& g) { return g.name == prefix; });
      if (it == effective.end()) effective.push_back({prefix, {prefix + "_"}, {name}});
      else it->joints.push_back(name);
    }
  }
  return effective;
}

}  // namespace

JointAngleResult JointAngleRmse(const Reconstruction& reconstruction,
                                const GroundTruth& ground_truth,
                                const std::vector<JointGroup>& groups) {
  const std::vector<std::string>& gt_names = ground_truth.joint_names;
  const std::vector<std::string>& est_names = reconstruction.joint_names;
  const int num_frames = FramesOf(ground_truth.joint_angles, gt_names.size(), "ground truth");
  const int est_frames =
      FramesOf(reconstruction.joint_angles, est_names.size(), "the reconstruction");
  if (!est_names.empty() && est_frames != num_frames)
    HB_THROW("JointAngleRmse: the reconstruction has ", est_frames,
             " frames of joint angles but the ground truth has ", num_frames);
  CheckKinds(ground_truth.joint_kinds, gt_names.size(), "the ground truth");
  CheckKinds(reconstruction.joint_kinds, est_names.size(), "the reconstruction");

  std::map<std::string, int> est_index;
  for (size_t q = 0; q < est_names.size(); ++q) est_index[est_names[q]] = static_cast<int>(q);

  JointAngleResult result;
  // Only joint angles are candidates (see the header).
  const CoordinateSelection selection = SelectJointAngles(reconstruction, ground_truth);
  std::vector<std::string> selected_names;
  for (size_t q : selection.selected) selected_names.push_back(gt_names[q]);
  result.excluded_coordinates = selection.excluded;
  result.selection = selection.note;
  for (size_t q = 0; q < est_names.size(); ++q) {
    const bool joint_angle = reconstruction.joint_kinds.empty()
                                 ? !HasPoseSuffix(est_names[q])
                                 : reconstruction.joint_kinds[q] == CoordinateKind::kHinge;
    if (joint_angle && std::find(gt_names.begin(), gt_names.end(), est_names[q]) == gt_names.end())
      result.unmatched_joints.push_back(est_names[q]);
  }

  const std::vector<JointGroup> effective = EffectiveGroups(groups, selected_names);
  std::vector<double> group_sq(effective.size(), 0.0);
  for (const JointGroup& g : effective) {
    JointGroupError ge;
    ge.name = g.name;
    for (const std::string& name : selected_names)
      if (InGroup(g, name)) ge.joints.push_back(name);
    result.groups.push_back(std::move(ge));
  }

  double total_sq = 0;
  for (size_t q : selection.selected) {
    const auto found = est_index.find(gt_names[q]);
    std::vector<size_t> member_of;
    for (size_t g = 0; g < effective.size(); ++g)
      if (InGroup(effective[g], gt_names[q])) member_of.push_back(g);
    for (int t = 0; t < num_frames; ++t) {
      const double truth = ground_truth.JointAngle(t, static_cast<int>(q));
      const double estimate =
          found == est_index.end()
              ? kNaN
              : reconstruction.joint_angles[static_cast<size_t>(t) * est_names.size() +
                                            found->second];
      PointReason reason = PointReason::kMissingDetection;  // placeholder until set below
      bool usable = true;
      if (!std::isfinite(truth)) {
        usable = false;
        reason = PointReason::kNoGroundTruth;
      } else if (!std::isfinite(estimate)) {
        usable = false;
        reason = PointReason::kMissingReconstruction;
      }
      // Wrapped to [-pi, pi] so that 359 deg vs 1 deg is a 2 deg error.
      const double diff = usable ? std::remainder(estimate - truth, 2 * kPi) : 0;
      if (usable) {
        result.counts.AddUsed();
        total_sq += diff * diff;
      } else {
        result.counts.AddExcluded(reason);
      }
      for (size_t g : member_of) {
        if (usable) {
          result.groups[g].counts.AddUsed();
          group_sq[g] += diff * diff;
        } else {
          result.groups[g].counts.AddExcluded(reason);
        }
      }
    }
  }
  auto rmse_deg = [&](double sq, const PointCounts& c) {
    return c.used > 0 ? RadToDeg(std::sqrt(sq / static_cast<double>(c.used))) : kNaN;
  };
  result.status = StatusOf(result.counts);
  result.rmse_deg = rmse_deg(total_sq, result.counts);
  for (size_t g = 0; g < result.groups.size(); ++g) {
    result.groups[g].status = StatusOf(result.groups[g].counts);
    result.groups[g].rmse_deg = rmse_deg(group_sq[g], result.groups[g].counts);
  }
  return result;
}

ScaleErrorResult ScaleError(const Reconstruction& reconstruction,
                            const GroundTruth& ground_truth) {
  if (ground_truth.scale_group_names.size() != ground_truth.scales.size())
    HB_THROW("ScaleError: the ground truth has ", ground_truth.scale_group_names.size(),
             " scale group names but ", ground_truth.scales.size(), " scales");
  if (reconstruction.scale_group_names.size() != reconstruction.scales.size())
    HB_THROW("ScaleError: the reconstruction has ", reconstruction.scale_group_names.size(),
             " scale group names but ", reconstruction.scales.size(), " scales");
  ScaleErrorResult result;
  result.names = ground_truth.scale_group_names;
  double abs_sum = 0;
  for (size_t i = 0; i < result.names.size(); ++i) {
    const double truth = ground_truth.scales[i];
    const auto& est_names = reconstruction.scale_group_names;
    const auto it = std::find(est_names.begin(), est_names.end(), result.names[i]);
    const double estimate =
        it == est_names.end() ? kNaN : reconstruction.scales[it - est_names.begin()];
    const bool unobserved =
        it != est_names.end() && reconstruction.scale_determinacy.size() == est_names.size() &&
        reconstruction.scale_determinacy[it - est_names.begin()] == Determinacy::kUnobserved;
    if (!(std::isfinite(truth) && truth > 0)) {
      result.counts.AddExcluded(PointReason::kNoGroundTruth);
      result.error_percent.push_back(kNaN);
    } else if (unobserved) {
      result.counts.AddExcluded(PointReason::kUnobserved);
      result.error_percent.push_back(kNaN);
    } else if (!std::isfinite(estimate)) {
      result.counts.AddExcluded(PointReason::kMissingReconstruction);
      result.error_percent.push_back(kNaN);
    } else {
      const double e = 100 * (estimate / truth - 1);
      result.counts.AddUsed();
      result.error_percent.push_back(e);
      abs_sum += std::abs(e);
    }
  }
  result.status = StatusOf(result.counts);
  result.mean_abs_error_percent =
      result.counts.used > 0 ? abs_sum / static_cast<double>(result.counts.used) : kNaN;
  return result;
}

}  // namespace hb
