#include "core/keypoint_set.h"

#include <algorithm>
#include <map>
#include <set>

#include "core/error.h"
#include "core/options.h"

namespace hb {

KeypointSet::KeypointSet(std::string name, std::vector<std::string> names,
                         std::vector<std::pair<int, int>> edges, std::vector<int> hand_indices)
    : name_(std::move(name)),
      names_(std::move(names)),
      edges_(std::move(edges)),
      hand_indices_(std::move(hand_indices)) {
  const std::string who = "keypoint set '" + name_ + "'";
  if (names_.empty()) HB_THROW(who, ": needs at least one keypoint");
  std::set<std::string> seen;
  for (size_t i = 0; i < names_.size(); ++i) {
    if (names_[i].empty()) HB_THROW(who, ": keypoint ", i, " has an empty name");
    if (!seen.insert(names_[i]).second)
      HB_THROW(who, ": keypoint name '", names_[i], "' appears twice");
  }
  const int n = size();
  for (const auto& [a, b] : edges_) {
    if (a < 0 || a >= n || b < 0 || b >= n)
      HB_THROW(who, ": edge (", a, ", ", b, ") refers to a keypoint outside 0..", n - 1);
    if (a == b) HB_THROW(who, ": edge (", a, ", ", b, ") joins a keypoint to itself");
  }
  for (int h : hand_indices_)
    if (h < 0 || h >= n) HB_THROW(who, ": hand keypoint index ", h, " outside 0..", n - 1);
  if (hand_indices_.empty())
    for (int i = 0; i < n; ++i) hand_indices_.push_back(i);
}

KeypointSet KeypointSet::FromNames(std::string name, std::vector<std::string> names,
                                   const std::vector<std::pair<std::string, std::string>>& edges,
                                   const std::vector<std::string>& hand_names) {
  // Validate names first so that the lookups below name the set.
  KeypointSet probe(name, names, {});
  std::vector<std::pair<int, int>> idx;
  for (const auto& [a, b] : edges) {
    if (probe.Find(a) < 0 || probe.Find(b) < 0)
      HB_THROW("keypoint set '", name, "': edge (", a, ", ", b,
               ") names a keypoint that is not in the set. Known: ", Join(names, ", "));
    idx.emplace_back(probe.Find(a), probe.Find(b));
  }
  std::vector<int> hand;
  for (const std::string& h : hand_names) {
    if (probe.Find(h) < 0)
      HB_THROW("keypoint set '", name, "': hand keypoint '", h, "' is not in the set");
    hand.push_back(probe.Find(h));
  }
  return KeypointSet(std::move(name), std::move(names), std::move(idx), std::move(hand));
}

namespace {

const char* const kArmNames[] = {"sternum",      "clavicle",     "shoulder",   "elbow_lateral",
                                 "elbow_medial", "wrist_radial", "wrist_ulnar"};

std::vector<std::string> HandNames() {
  std::vector<std::string> names = {"wrist", "thumb_cmc", "thumb_mcp", "thumb_ip", "thumb_tip"};
  for (const char* digit : {"index", "middle", "ring", "little"})
    for (const char* joint : {"mcp", "pip", "dip", "tip"})
      names.push_back(std::string(digit) + "_" + joint);
  return names;
}

// Hand edges in COCO-WholeBody order, offset by the index of "wrist".
std::vector<std::pair<int, int>> HandEdges(int w) {
  std::vector<std::pair<int, int>> e;
  for (int digit = 0; digit < 5; ++digit) {
    const int base = w + 1 + 4 * digit;
    e.emplace_back(w, base);
    for (int k = 0; k < 3; ++k) e.emplace_back(base + k, base + k + 1);
  }
  return e;
}

KeypointSet MakeArmHand28() {
  std::vector<std::string> names(std::begin(kArmNames), std::end(kArmNames));
  const std::vector<std::string> hand = HandNames();
  names.insert(names.end(), hand.begin(), hand.end());
  std::vector<std::pair<int, int>> edges = {{0, 1}, {1, 2}, {2, 3}, {2, 4},
                                            {3, 5}, {4, 6}, {5, 7}, {6, 7}};
  for (const auto& e : HandEdges(7)) edges.push_back(e);
  std::vector<int> hand_idx;
  for (int i = 7; i < 28; ++i) hand_idx.push_back(i);
  return KeypointSet("arm_hand_28", names, edges, hand_idx);
}

KeypointSet MakeHand21() { return KeypointSet("hand_21", HandNames(), HandEdges(0)); }

// The 17 COCO body keypoints in MMPose's order and names.
std::vector<std::string> CocoBodyNames() {
  return {"nose",          "left_eye",       "right_eye",  "left_ear",    "right_ear",
          "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist",
          "right_wrist",   "left_hip",       "right_hip",  "left_knee",   "right_knee",
          "left_ankle",    "right_ankle"};
}

// face-0 .. face-67, as MMPose names the 68 face points of both whole-body sets.
std::vector<std::string> FaceNames() {
  std::vector<std::string> names;
  for (int i = 0; i < 68; ++i) names.push_back("face-" + std::to_string(i));
  return names;
}

// One hand of a whole-body set in MMPose's names, in hand_21 order:
// <side>_hand_root, <side>_thumb1..4, then forefinger, middle_finger,
// ring_finger and pinky_finger 1..4.
std::vector<std::string> WholeBodyHandNames(const std::string& side) {
  std::vector<std::string> names = {side + "_hand_root"};
  for (const char* digit : {"thumb", "forefinger", "middle_finger", "ring_finger", "pinky_finger"})
    for (int k = 1; k <= 4; ++k) names.push_back(side + "_" + digit + std::to_string(k));
  return names;
}

using NamePairs = std::vector<std::pair<std::string, std::string>>;

// Arms, legs, head and feet links shared by both whole-body sets.
NamePairs LimbEdges() {
  NamePairs e = {{"left_ankle", "left_knee"},     {"left_knee", "left_hip"},
                 {"right_ankle", "right_knee"},   {"right_knee", "right_hip"},
                 {"left_shoulder", "left_elbow"}, {"right_shoulder", "right_elbow"},
                 {"left_elbow", "left_wrist"},    {"right_elbow", "right_wrist"},
                 {"left_eye", "right_eye"},       {"nose", "left_eye"},
                 {"nose", "right_eye"},           {"left_eye", "left_ear"},
                 {"right_eye", "right_ear"},      {"left_ear", "left_shoulder"},
                 {"right_ear", "right_shoulder"}};
  for (const std::string side : {"left", "right"}) {
    for (const char* foot : {"_big_toe", "_small_toe", "_heel"})
      e.emplace_back(side + "_ankle", side + foot);
    // The body's wrist to the hand's root, then the hand's own tree.
    const std::vector<std::string> hand = WholeBodyHandNames(side);
    e.emplace_back(side + "_wrist", hand[0]);
    for (const auto& [a, b] : HandEdges(0)) e.emplace_back(hand[a], hand[b]);
  }
  return e;
}

std::vector<std::string> BothHands() {
  std::vector<std::string> hands = WholeBodyHandNames("left");
  const std::vector<std::string> right = WholeBodyHandNames("right");
  hands.insert(hands.end(), right.begin(), right.end());
  return hands;
}

// COCO-WholeBody (MMPose coco_wholebody): 17 body, 6 feet, 68 face, 21 left
// hand (index 91 = left_hand_root), 21 right hand (112 = right_hand_root).
KeypointSet MakeCocoWholeBody133() {
  std::vector<std::string> names = CocoBodyNames();
  for (const char* f : {"left_big_toe", "left_small_toe", "left_heel", "right_big_toe",
                        "right_small_toe", "right_heel"})
    names.push_back(f);
  const std::vector<std::string> face = FaceNames(), hands = BothHands();
  names.insert(names.end(), face.begin(), face.end());
  names.insert(names.end(), hands.begin(), hands.end());
  NamePairs edges = LimbEdges();
  const NamePairs torso = {{"left_hip", "right_hip"},
                           {"left_shoulder", "left_hip"},
                           {"right_shoulder", "right_hip"},
                           {"left_shoulder", "right_shoulder"}};
  edges.insert(edges.end(), torso.begin(), torso.end());
  return KeypointSet::FromNames("coco_wholebody_133", names, edges, hands);
}

// Halpe full body (MMPose halpe): the 17 COCO body points, head, neck, hip,
// 6 feet (left/right alternating), 68 face, 21 left hand (94), 21 right hand
// (115). MMPose calls the hand roots left_wrist/right_wrist, the names of
// body points 9/10; they are left_hand_root/right_hand_root here, as in
// COCO-WholeBody, because names must be unique.
KeypointSet MakeHalpe136() {
  std::vector<std::string> names = CocoBodyNames();
  for (const char* f : {"head", "neck", "hip", "left_big_toe", "right_big_toe", "left_small_toe",
                        "right_small_toe", "left_heel", "right_heel"})
    names.push_back(f);
  const std::vector<std::string> face = FaceNames(), hands = BothHands();
  names.insert(names.end(), face.begin(), face.end());
  names.insert(names.end(), hands.begin(), hands.end());
  NamePairs edges = LimbEdges();
  const NamePairs torso = {{"left_hip", "hip"},       {"right_hip", "hip"},
                           {"head", "neck"},          {"neck", "hip"},
                           {"neck", "left_shoulder"}, {"neck", "right_shoulder"}};
  edges.insert(edges.end(), torso.begin(), torso.end());
  return KeypointSet::FromNames("halpe_136", names, edges, hands);
}

struct BuiltinEntry {
  const char* name;
  const char* summary;
  KeypointSet (*make)();
};

KeypointSet CopyArmHand28() { return KeypointSet::ArmHand28(); }

const std::vector<BuiltinEntry>& BuiltinTable() {
  static const std::vector<BuiltinEntry> table = {
      {"arm_hand_28", "7 arm markers (MoVi subset), then the 21 hand points of hand_21",
       &CopyArmHand28},
      {"hand_21", "wrist, thumb_cmc..thumb_tip, then index, middle, ring, little mcp..tip",
       &MakeHand21},
      {"coco_wholebody_133",
       "COCO-WholeBody: 17 body, 6 feet, 68 face, 21 left hand, 21 right hand (MMPose names)",
       &MakeCocoWholeBody133},
      {"halpe_136",
       "Halpe: 17 body, head, neck, hip, 6 feet, 68 face, 21 left hand, 21 right hand "
       "(MMPose names)",
       &MakeHalpe136},
  };
  return table;
}

}  // namespace

const KeypointSet& KeypointSet::ArmHand28() {
  static const KeypointSet* set = new KeypointSet(MakeArmHand28());
  return *set;
}

const KeypointSet& KeypointSet::Builtin(const std::string& name) {
  static const auto* sets = [] {
    auto* m = new std::map<std::string, KeypointSet>;
    for (const BuiltinEntry& e : BuiltinTable()) m->emplace(e.name, e.make());
    return m;
  }();
  if (name == "arm_hand_28") return ArmHand28();
  const auto it = sets->find(name);
  if (it == sets->end())
    HB_THROW(UnknownNameMessage("built-in keypoint set", name, BuiltinNames()));
  return it->second;
}

std::string KeypointSet::DescribeBuiltins() {
  std::string out;
  for (const BuiltinEntry& e : BuiltinTable())
    out += StrCat("  ", e.name, " (", Builtin(e.name).size(), " keypoints) - ", e.summary, "\n");
  return out;
}

std::vector<std::pair<std::string, std::string>> KeypointSet::HandAliases(
    const std::string& builtin, const std::string& side) {
  if (builtin != "coco_wholebody_133" && builtin != "halpe_136")
    HB_THROW("keypoint set '", builtin,
             "' has no whole-body hands to alias (coco_wholebody_133, halpe_136 do)");
  if (side != "left" && side != "right") HB_THROW("hand side '", side, "': left or right");
  const std::vector<std::string> from = WholeBodyHandNames(side), to = HandNames();
  std::vector<std::pair<std::string, std::string>> out;
  for (size_t i = 0; i < from.size(); ++i) out.emplace_back(from[i], to[i]);
  return out;
}

namespace {

std::vector<std::string> NameList(const ConfigNode& node, const std::string& key) {
  if (!node.IsSequence())
    HB_THROW(node.Where(), ": key '", key, "': expected a list of keypoint names, got ",
             ConfigNode::KindName(node.kind()));
  std::vector<std::string> out;
  for (const ConfigNode& item : node.items()) out.push_back(ParseString(item, key));
  return out;
}

}  // namespace

KeypointSet KeypointSet::FromConfig(const ConfigNode& node) {
  if (node.IsScalar()) {
    try {
      return Builtin(node.scalar());
    } catch (const Error& e) {
      HB_THROW(node.Where(), ": ", e.what());
    }
  }
  if (!node.IsMap())
    HB_THROW(node.Where(),
             ": a keypoint set is a built-in name or a map with name, keypoints, "
             "edges, hand; got ",
             ConfigNode::KindName(node.kind()));
  const std::vector<std::string> known = {"name", "keypoints", "edges", "hand"};
  for (const ConfigNode::Entry& e : node.entries())
    if (std::find(known.begin(), known.end(), e.key) == known.end())
      ThrowUnknownKey(e.key_mark.ToString(), "keypoint set", e.key, known);
  const ConfigNode* name = node.Find("name");
  const ConfigNode* keypoints = node.Find("keypoints");
  if (!name) HB_THROW(node.Where(), ": keypoint set needs a 'name'");
  if (!keypoints) HB_THROW(node.Where(), ": keypoint set needs 'keypoints' (a list of names)");
  const std::string set_name = ParseString(*name, "name");
  std::vector<std::string> names = NameList(*keypoints, "keypoints");
  std::vector<std::pair<std::string, std::string>> edges;
  if (const ConfigNode* e = node.Find("edges")) {
    if (!e->IsSequence())
      HB_THROW(e->Where(), ": key 'edges': expected a list of [a, b] pairs, got ",
               ConfigNode::KindName(e->kind()));
    for (const ConfigNode& pair : e->items()) {
      if (!pair.IsSequence() || pair.items().size() != 2)
        HB_THROW(pair.Where(), ": key 'edges': each edge is a pair [a, b] of keypoint names");
      edges.emplace_back(ParseString(pair.items()[0], "edges"),
                         ParseString(pair.items()[1], "edges"));
    }
  }
  std::vector<std::string> hand;
  if (const ConfigNode* h = node.Find("hand")) hand = NameList(*h, "hand");
  try {
    return FromNames(set_name, std::move(names), edges, hand);
  } catch (const Error& e) {
    HB_THROW(node.Where(), ": ", e.what());
  }
}

std::vector<std::string> KeypointSet::BuiltinNames() {
  std::vector<std::string> names;
  for (const BuiltinEntry& e : BuiltinTable()) names.push_back(e.name);
  return names;
}

int KeypointSet::Find(const std::string& name) const {
  for (int i = 0; i < size(); ++i)
    if (names_[i] == name) return i;
  return -1;
}

int KeypointSet::IndexOf(const std::string& name) const {
  const int i = Find(name);
  if (i < 0) HB_THROW(UnknownNameMessage("keypoint in set '" + name_ + "'", name, names_));
  return i;
}

}  // namespace hb
