#pragma once

// Ordered, named keypoints with skeleton edges (docs/architecture.md s.4). The built-in
// set is the paper's 28 arm+hand points: 7 arm points of the MoVi subset, then
// the 21 hand points in COCO-WholeBody / MMPose order. Any other set (body
// keypoints, other hand layouts) works for triangulation and metrics.

#include <string>
#include <utility>
#include <vector>

#include "core/config.h"

namespace hb {

class KeypointSet {
 public:
  KeypointSet() = default;
  // Validates: names non-empty and unique; edges index existing keypoints and
  // are not self-loops; hand_indices (the keypoints that hand metrics use) are
  // valid. Throws hb::Error naming the set and the offending entry.
  KeypointSet(std::string name, std::vector<std::string> names,
              std::vector<std::pair<int, int>> edges, std::vector<int> hand_indices = {});
  // Same with edges given by keypoint names.
  static KeypointSet FromNames(std::string name, std::vector<std::string> names,
                               const std::vector<std::pair<std::string, std::string>>& edges,
                               const std::vector<std::string>& hand_names = {});

  // A user-defined set from a config map (YAML in experiments):
  //   name: movi_body            # required
  //   keypoints: [nose, neck, ...] # required, unique names
  //   edges: [[nose, neck], ...]   # optional, pairs of keypoint names
  //   hand: [wrist, ...]           # optional, keypoints that hand metrics use
  // or a scalar naming a built-in set ("arm_hand_28"). Errors carry file:line.
  static KeypointSet FromConfig(const ConfigNode& node);

  // The built-in 28-point arm+hand set, named "arm_hand_28".
  static const KeypointSet& ArmHand28();
  // Built-in sets by name; throws listing them:
  //   arm_hand_28         this project's 28 arm+hand points (above)
  //   hand_21             the 21 hand points of arm_hand_28 alone
  //   coco_wholebody_133  COCO-WholeBody in MMPose's order and names: 17 body,
  //                       6 feet, face-0..face-67, left hand from index 91
  //                       (left_hand_root), right hand from 112
  //   halpe_136           Halpe in MMPose's order and names: 17 body, head,
  //                       neck, hip, 6 feet, face-0..face-67, left hand from
  //                       94, right hand from 115; MMPose's duplicate hand-root
  //                       names left_wrist/right_wrist are left_hand_root /
  //                       right_hand_root here
  // The whole-body sets' hand_indices are their 42 hand points.
  static const KeypointSet& Builtin(const std::string& name);
  static std::vector<std::string> BuiltinNames();
  // One line per built-in set: "  name (N keypoints) - summary\n".
  static std::string DescribeBuiltins();
  // The 21 keypoints of one hand ("left" or "right") of a whole-body
  // built-in (coco_wholebody_133, halpe_136) with the hand_21 name each
  // stands for, in hand_21 order: {"right_hand_root", "wrist"},
  // {"right_thumb1", "thumb_cmc"}, ... {"right_pinky_finger4", "little_tip"}.
  // Throws for other sets or sides.
  static std::vector<std::pair<std::string, std::string>> HandAliases(const std::string& builtin,
                                                                      const std::string& side);

  const std::string& name() const { return name_; }
  int size() const { return static_cast<int>(names_.size()); }
  const std::vector<std::string>& names() const { return names_; }
  const std::string& Name(int index) const { return names_.at(index); }
  const std::vector<std::pair<int, int>>& edges() const { return edges_; }
  // Keypoints that "hand" metrics use (the paper computes its metrics on the
  // 21 hand points only). All keypoints when the set declares none.
  const std::vector<int>& hand_indices() const { return hand_indices_; }
  // Index of a keypoint by name; throws with the known names.
  int IndexOf(const std::string& name) const;
  // -1 when absent.
  int Find(const std::string& name) const;
  bool operator==(const KeypointSet& other) const {
    return name_ == other.name_ && names_ == other.names_ && edges_ == other.edges_;
  }

 private:
  std::string name_;
  std::vector<std::string> names_;
  std::vector<std::pair<int, int>> edges_;
  std::vector<int> hand_indices_;
};

}  // namespace hb
