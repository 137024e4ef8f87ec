#include "core/keypoint_set.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

TEST(KeypointSet, ArmHand28MatchesThePaperLayout) {
  const KeypointSet& k = KeypointSet::ArmHand28();
  ASSERT_EQ(k.size(), 28);
  // 7 MoVi arm points first, then the 21 hand points in COCO-WholeBody order.
  EXPECT_EQ(k.Name(0), "sternum");
  EXPECT_EQ(k.Name(6), "wrist_ulnar");
  EXPECT_EQ(k.Name(7), "wrist");
  EXPECT_EQ(k.Name(8), "thumb_cmc");
  EXPECT_EQ(k.Name(11), "thumb_tip");
  EXPECT_EQ(k.Name(12), "index_mcp");
  EXPECT_EQ(k.Name(27), "little_tip");
  ASSERT_EQ(k.hand_indices().size(), 21u);
  EXPECT_EQ(k.hand_indices().front(), 7);
  // Skeleton is a connected tree-like graph: every keypoint touches an edge.
  std::vector<int> degree(28, 0);
  for (auto [a, b] : k.edges()) {
    ++degree[a];
    ++degree[b];
  }
  for (int i = 0; i < 28; ++i) EXPECT_GT(degree[i], 0) << k.Name(i);
  EXPECT_EQ(k.IndexOf("middle_pip"), 17);
}

TEST(KeypointSet, UnknownNamesListAlternatives) {
  try {
    KeypointSet::ArmHand28().IndexOf("index_tipp");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("Did you mean 'index_tip'?"));
  }
  EXPECT_THROW(KeypointSet::Builtin("coco_133"), Error);
  EXPECT_EQ(KeypointSet::Builtin("hand_21").size(), 21);
}

TEST(KeypointSet, RejectsInvalidDefinitions) {
  EXPECT_THROW(KeypointSet("s", {}, {}), Error);
  EXPECT_THROW(KeypointSet("s", {"a", "a"}, {}), Error);
  EXPECT_THROW(KeypointSet("s", {"a", "b"}, {{0, 2}}), Error);
  EXPECT_THROW(KeypointSet("s", {"a", "b"}, {{1, 1}}), Error);
  EXPECT_THROW(KeypointSet::FromNames("s", {"a", "b"}, {{"a", "c"}}), Error);
}

ConfigNode Scalar(const std::string& s, int line) {
  return ConfigNode::Scalar(s, SourceMark{"kp.yaml", line, 1});
}

ConfigNode List(const std::vector<std::string>& names, int line) {
  ConfigNode seq = ConfigNode::Sequence(SourceMark{"kp.yaml", line, 1});
  for (const std::string& n : names) seq.Append(Scalar(n, line));
  return seq;
}

TEST(KeypointSet, FromConfigBuildsUserSets) {
  ConfigNode node = ConfigNode::Map(SourceMark{"kp.yaml", 1, 1});
  node.Set("name", Scalar("body3", 1), {"kp.yaml", 1, 1});
  node.Set("keypoints", List({"hip", "knee", "ankle"}, 2), {"kp.yaml", 2, 1});
  ConfigNode edges = ConfigNode::Sequence();
  edges.Append(List({"hip", "knee"}, 3));
  edges.Append(List({"knee", "ankle"}, 3));
  node.Set("edges", edges, {"kp.yaml", 3, 1});
  const KeypointSet k = KeypointSet::FromConfig(node);
  EXPECT_EQ(k.name(), "body3");
  EXPECT_EQ(k.size(), 3);
  EXPECT_EQ(k.edges(), (std::vector<std::pair<int, int>>{{0, 1}, {1, 2}}));
  EXPECT_EQ(KeypointSet::FromConfig(Scalar("arm_hand_28", 1)), KeypointSet::ArmHand28());
}

TEST(KeypointSet, FromConfigErrorsNameFileAndLine) {
  ConfigNode node = ConfigNode::Map(SourceMark{"kp.yaml", 1, 1});
  node.Set("name", Scalar("s", 1), {"kp.yaml", 1, 1});
  node.Set("keypoints", List({"a", "b"}, 2), {"kp.yaml", 2, 1});
  node.Set("edgez", List({"a"}, 3), {"kp.yaml", 3, 1});
  try {
    KeypointSet::FromConfig(node);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("kp.yaml:3: unknown key 'edgez'"));
    EXPECT_THAT(e.what(), HasSubstr("Did you mean 'edges'?"));
  }
  node.Erase("edgez");
  node.Set("keypoints", List({"a", "a"}, 2), {"kp.yaml", 2, 1});
  try {
    KeypointSet::FromConfig(node);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("kp.yaml:1"));
    EXPECT_THAT(e.what(), HasSubstr("'a' appears twice"));
  }
  try {
    KeypointSet::FromConfig(Scalar("arm_hand_82", 7));
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("kp.yaml:7"));
    EXPECT_THAT(e.what(), HasSubstr("arm_hand_28"));
  }
}

TEST(KeypointSet, CocoWholeBody133InMmposeOrder) {
  const KeypointSet& k = KeypointSet::Builtin("coco_wholebody_133");
  ASSERT_EQ(k.size(), 133);
  EXPECT_EQ(k.name(), "coco_wholebody_133");
  // 17 body, 6 feet, 68 face, 21 left hand, 21 right hand.
  EXPECT_EQ(k.Name(0), "nose");
  EXPECT_EQ(k.Name(9), "left_wrist");
  EXPECT_EQ(k.Name(10), "right_wrist");
  EXPECT_EQ(k.Name(16), "right_ankle");
  EXPECT_EQ(k.Name(17), "left_big_toe");
  EXPECT_EQ(k.Name(20), "right_big_toe");
  EXPECT_EQ(k.Name(22), "right_heel");
  EXPECT_EQ(k.Name(23), "face-0");
  EXPECT_EQ(k.Name(90), "face-67");
  EXPECT_EQ(k.Name(91), "left_hand_root");
  EXPECT_EQ(k.Name(92), "left_thumb1");
  EXPECT_EQ(k.Name(96), "left_forefinger1");
  EXPECT_EQ(k.Name(100), "left_middle_finger1");
  EXPECT_EQ(k.Name(104), "left_ring_finger1");
  EXPECT_EQ(k.Name(111), "left_pinky_finger4");
  EXPECT_EQ(k.Name(112), "right_hand_root");
  EXPECT_EQ(k.Name(132), "right_pinky_finger4");
  ASSERT_EQ(k.hand_indices().size(), 42u);
  EXPECT_EQ(k.hand_indices().front(), 91);
  EXPECT_EQ(k.hand_indices().back(), 132);
}

TEST(KeypointSet, Halpe136InMmposeOrder) {
  const KeypointSet& k = KeypointSet::Builtin("halpe_136");
  ASSERT_EQ(k.size(), 136);
  EXPECT_EQ(k.Name(16), "right_ankle");
  EXPECT_EQ(k.Name(17), "head");
  EXPECT_EQ(k.Name(18), "neck");
  EXPECT_EQ(k.Name(19), "hip");
  EXPECT_EQ(k.Name(20), "left_big_toe");
  EXPECT_EQ(k.Name(21), "right_big_toe");
  EXPECT_EQ(k.Name(24), "left_heel");
  EXPECT_EQ(k.Name(25), "right_heel");
  EXPECT_EQ(k.Name(26), "face-0");
  EXPECT_EQ(k.Name(93), "face-67");
  // MMPose names 94 and 115 left_wrist/right_wrist, as body points 9/10.
  EXPECT_EQ(k.Name(9), "left_wrist");
  EXPECT_EQ(k.Name(94), "left_hand_root");
  EXPECT_EQ(k.Name(95), "left_thumb1");
  EXPECT_EQ(k.Name(115), "right_hand_root");
  EXPECT_EQ(k.Name(135), "right_pinky_finger4");
  ASSERT_EQ(k.hand_indices().size(), 42u);
  EXPECT_EQ(k.hand_indices().front(), 94);
}

TEST(KeypointSet, WholeBodySkeletonsReachEveryBodyAndHandPoint) {
  for (const std::string name : {"coco_wholebody_133", "halpe_136"}) {
    SCOPED_TRACE(name);
    const KeypointSet& k = KeypointSet::Builtin(name);
    std::vector<int> degree(k.size(), 0);
    for (auto [a, b] : k.edges()) {
      ++degree[a];
      ++degree[b];
    }
    for (int i = 0; i < k.size(); ++i) {
      if (k.Name(i).rfind("face-", 0) == 0) continue;
      EXPECT_GT(degree[i], 0) << k.Name(i);
    }
    // The body wrist joins the hand root.
    bool joined = false;
    for (auto [a, b] : k.edges())
      joined = joined || (a == k.IndexOf("right_wrist") && b == k.IndexOf("right_hand_root"));
    EXPECT_TRUE(joined);
  }
}

TEST(KeypointSet, HandAliasesMapOneWholeBodyHandToHand21Names) {
  const auto right = KeypointSet::HandAliases("coco_wholebody_133", "right");
  ASSERT_EQ(right.size(), 21u);
  const std::vector<std::string>& hand21 = KeypointSet::Builtin("hand_21").names();
  for (size_t i = 0; i < 21; ++i) EXPECT_EQ(right[i].second, hand21[i]);
  EXPECT_EQ(right[0], (std::pair<std::string, std::string>{"right_hand_root", "wrist"}));
  EXPECT_EQ(right[1], (std::pair<std::string, std::string>{"right_thumb1", "thumb_cmc"}));
  EXPECT_EQ(right[4], (std::pair<std::string, std::string>{"right_thumb4", "thumb_tip"}));
  EXPECT_EQ(right[5], (std::pair<std::string, std::string>{"right_forefinger1", "index_mcp"}));
  EXPECT_EQ(right[20], (std::pair<std::string, std::string>{"right_pinky_finger4", "little_tip"}));
  // Every alias is a keypoint of the set, at the hand's block.
  const KeypointSet& halpe = KeypointSet::Builtin("halpe_136");
  const auto left = KeypointSet::HandAliases("halpe_136", "left");
  for (size_t i = 0; i < 21; ++i) EXPECT_EQ(halpe.IndexOf(left[i].first), 94 + static_cast<int>(i));
  EXPECT_THROW(KeypointSet::HandAliases("arm_hand_28", "right"), Error);
  EXPECT_THROW(KeypointSet::HandAliases("halpe_136", "both"), Error);
}

TEST(KeypointSet, BuiltinsAreListedWithTheirSizes) {
  EXPECT_EQ(
      KeypointSet::BuiltinNames(),
      (std::vector<std::string>{"arm_hand_28", "hand_21", "coco_wholebody_133", "halpe_136"}));
  const std::string text = KeypointSet::DescribeBuiltins();
  EXPECT_THAT(text, HasSubstr("arm_hand_28 (28 keypoints)"));
  EXPECT_THAT(text, HasSubstr("hand_21 (21 keypoints)"));
  EXPECT_THAT(text, HasSubstr("coco_wholebody_133 (133 keypoints)"));
  EXPECT_THAT(text, HasSubstr("halpe_136 (136 keypoints)"));
  EXPECT_EQ(KeypointSet::FromConfig(Scalar("halpe_136", 1)).size(), 136);
  EXPECT_EQ(&KeypointSet::Builtin("arm_hand_28"), &KeypointSet::ArmHand28());
}

}  // namespace
}  // namespace hb
