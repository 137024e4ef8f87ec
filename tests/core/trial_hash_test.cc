#include "core/trial_hash.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "core/random.h"

namespace hb {
namespace {

// The encoding is fixed by bytes, not by the machine: the hasher's values
// equal FNV-1a 64 (HashName) of the documented little-endian byte strings.
TEST(StableHasher, EncodesIntegersDoublesAndStringsLittleEndian) {
  StableHasher u;
  u.AddU64(0x0102030405060708ull);
  EXPECT_EQ(u.value(), HashName(std::string("\x08\x07\x06\x05\x04\x03\x02\x01", 8)));

  StableHasher d;
  d.AddDouble(1.0);  // binary64 0x3ff0000000000000
  EXPECT_EQ(d.value(), HashName(std::string("\x00\x00\x00\x00\x00\x00\xf0\x3f", 8)));

  StableHasher s;
  s.AddString("ab");
  EXPECT_EQ(s.value(), HashName(std::string("\x02\x00\x00\x00\x00\x00\x00\x00"
                                            "ab",
                                            10)));
}

TEST(StableHasher, CountsValuesNotBitPatternsOfZeroAndNan) {
  StableHasher plus, minus;
  plus.AddDouble(0.0);
  minus.AddDouble(-0.0);
  EXPECT_EQ(plus.value(), minus.value());
  StableHasher nan1, nan2, one;
  nan1.AddDouble(std::numeric_limits<double>::quiet_NaN());
  nan2.AddDouble(-std::nan("123"));
  one.AddDouble(1.0);
  EXPECT_EQ(nan1.value(), nan2.value());
  EXPECT_NE(nan1.value(), one.value());
  // Lengths are part of the encoding: ["ab"] is not ["a", "b"].
  StableHasher a, b;
  a.AddStrings({"ab"});
  b.AddStrings({"a", "b"});
  EXPECT_NE(a.value(), b.value());
}

Trial SmallTrial() {
  Trial t;
  t.id = "s01_A_1";
  t.subject = "s01";
  t.task = "A";
  t.rig = Rig({Camera("cam0", 640, 480, LensModel::FromName("LENSMODEL_PINHOLE"),
                      {500, 500, 319.5, 239.5},
                      RigidTransform(Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d(0, 0, 2)))});
  t.keypoints = KeypointSet::ArmHand28();
  GroundTruth gt;
  gt.keypoints_in_world = Points3D(2, t.keypoints.size());
  for (size_t i = 0; i < gt.keypoints_in_world.data().size(); ++i)
    gt.keypoints_in_world.mutable_data()[i] = 0.001 * static_cast<double>(i);
  gt.joint_names = {"elbow_flexion"};
  gt.joint_angles = {0.5, 0.6};
  gt.scale_group_names = {"hand"};
  gt.scales = {1.02};
  gt.marker_offsets_m.assign(3 * t.keypoints.size(), 0.0);
  gt.occluded.assign(2 * 1 * t.keypoints.size(), 0);
  t.ground_truth = gt;
  return t;
}

TEST(TrialDataHash, CoversTheDataAndNotTheNamesOrDetections) {
  const Trial base = SmallTrial();
  const std::string h = TrialDataHashHex(base, 30);
  ASSERT_EQ(h.size(), 16u);
  EXPECT_EQ(h, TrialDataHashHex(SmallTrial(), 30));

  // Not hashed: id, subject, task, detections, video paths.
  Trial renamed = base;
  renamed.id = "other";
  renamed.subject = "s09";
  renamed.observations.emplace("det", Observations2D(2, 1, base.keypoints, 30));
  renamed.video_paths = {"/somewhere/cam0.mp4"};
  EXPECT_EQ(TrialDataHashHex(renamed, 30), h);

  // Hashed: the frame rate, every part of the rig, the keypoint names and
  // every ground-truth array, at full precision.
  EXPECT_NE(TrialDataHashHex(base, 60), h);
  Trial moved = base;
  moved.rig[0].set_cam_from_world(
      RigidTransform(Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d(0, 0, std::nextafter(2.0, 3.0))));
  EXPECT_NE(TrialDataHashHex(moved, 30), h);
  Trial points = base;
  points.ground_truth->keypoints_in_world.mutable_data()[7] += 1e-12;
  EXPECT_NE(TrialDataHashHex(points, 30), h);
  Trial angles = base;
  angles.ground_truth->joint_angles[1] = 0.61;
  EXPECT_NE(TrialDataHashHex(angles, 30), h);
  Trial scales = base;
  scales.ground_truth->scales[0] = 1.03;
  EXPECT_NE(TrialDataHashHex(scales, 30), h);
  Trial occluded = base;
  occluded.ground_truth->occluded[3] = 1;
  EXPECT_NE(TrialDataHashHex(occluded, 30), h);
  Trial offsets = base;
  offsets.ground_truth->marker_offsets_m[5] = 0.002;
  EXPECT_NE(TrialDataHashHex(offsets, 30), h);
  Trial keypoints = base;
  keypoints.keypoints = KeypointSet::Builtin("hand_21");
  EXPECT_NE(TrialDataHashHex(keypoints, 30), h);
  Trial without = base;
  without.ground_truth.reset();
  EXPECT_NE(TrialDataHashHex(without, 30), h);
}

}  // namespace
}  // namespace hb
