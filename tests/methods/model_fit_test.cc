// Tests of methods/model_fit.h (the lead's shared ModelFit and its
// conversion): marker matching by name, statuses, NaN only with a status,
// size checks.

#include "methods/model_fit.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/marker_map.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

const KinematicModel& ArmModel() {
  static const KinematicModel* model = [] {
    const KeypointSet& k = KeypointSet::ArmHand28();
    std::vector<ScaleGroupSpec> groups(1);
    groups[0].name = "humerus";
    groups[0].bodies = {"humerus"};
    return new KinematicModel(KinematicModel::Load(
        testing::SourcePath("models/arm_hand_right.xml"),
        MarkerMap::FromLists(k.names(), k.names(), groups, "arm_hand_28")));
  }();
  return *model;
}

ModelFit ThreeFrames() {
  const KinematicModel& model = ArmModel();
  ModelFit fit;
  fit.coordinates = CoordinateTrajectory(3, model.num_coordinates());
  for (int t = 0; t < 3; ++t) {
    Eigen::VectorXd q = model.NeutralCoordinates();
    q[model.CoordinateIndex("elbow_flexion")] = 0.3 * (t + 1);
    fit.coordinates.row(t) = q.transpose();
  }
  fit.coordinates.row(2).setConstant(std::nan(""));
  fit.scales = Eigen::VectorXd::Constant(1, 1.1);
  fit.offsets = model.ZeroOffsets();
  fit.offsets(model.MarkerIndex("wrist"), 0) = 0.002;
  fit.frame_status = {PointStatus::kValid, PointStatus::kInterpolated, PointStatus::kFailed};
  fit.summary.iterations = 7;
  fit.summary.message = "ok";
  return fit;
}

TEST(MarkerIndexForKeypoints, MatchesByName) {
  const KeypointSet set("mixed", {"wrist", "nose", "sternum"}, {});
  const std::vector<int> index = MarkerIndexForKeypoints(ArmModel(), set);
  EXPECT_EQ(index, (std::vector<int>{ArmModel().MarkerIndex("wrist"), -1,
                                     ArmModel().MarkerIndex("sternum")}));
}

TEST(ModelFitToReconstruction, StatusesPointsAndNoMarker) {
  const KinematicModel& model = ArmModel();
  const KeypointSet set("mixed", {"wrist", "nose", "sternum"}, {});
  const ModelFit fit = ThreeFrames();
  const Reconstruction r = ModelFitToReconstruction(model, set, fit);
  ASSERT_EQ(r.keypoints_in_world.num_frames(), 3);
  ASSERT_EQ(r.keypoints_in_world.num_points(), 3);
  const MarkerPoints x0 =
      model.Markers(fit.coordinates.row(0).transpose(), fit.scales, fit.offsets);
  EXPECT_EQ(r.keypoints_in_world.at(0, 0), x0.row(model.MarkerIndex("wrist")).transpose());
  EXPECT_EQ(r.status(0, 0), PointStatus::kValid);
  EXPECT_EQ(r.status(1, 2), PointStatus::kInterpolated);
  EXPECT_TRUE(r.keypoints_in_world.at(1, 2).allFinite());
  for (int t = 0; t < 3; ++t) {
    EXPECT_EQ(r.status(t, 1), PointStatus::kNoMarker);
    EXPECT_FALSE(r.keypoints_in_world.at(t, 1).allFinite());
  }
  EXPECT_EQ(r.status(2, 0), PointStatus::kFailed);
  EXPECT_FALSE(r.keypoints_in_world.at(2, 0).allFinite());
  // Joint angles: NaN for the failed frame only.
  const int Q = model.num_coordinates();
  ASSERT_EQ(r.joint_angles.size(), static_cast<size_t>(3 * Q));
  EXPECT_EQ(r.joint_angles[Q + model.CoordinateIndex("elbow_flexion")], 0.6);
  EXPECT_TRUE(std::isnan(r.joint_angles[2 * Q]));
  EXPECT_EQ(r.joint_names, model.CoordinateNames());
  // Kinds travel with the names, one per coordinate, as the model has them.
  ASSERT_EQ(r.joint_kinds.size(), r.joint_names.size());
  for (int q = 0; q < Q; ++q) EXPECT_EQ(r.joint_kinds[q], model.coordinates()[q].kind) << q;
  EXPECT_EQ(r.joint_kinds[0], CoordinateKind::kFreePosition);
  EXPECT_EQ(r.joint_kinds[model.CoordinateIndex("elbow_flexion")], CoordinateKind::kHinge);
  EXPECT_EQ(r.scale_group_names, std::vector<std::string>{"humerus"});
  EXPECT_EQ(r.scales, std::vector<double>{1.1});
  // Offsets per keypoint: the marker's, NaN without a marker.
  EXPECT_EQ(r.marker_offsets_m[0], 0.002);
  EXPECT_TRUE(std::isnan(r.marker_offsets_m[3]));
  EXPECT_EQ(r.marker_offsets_m[6], 0);
  EXPECT_EQ(r.summary.iterations, 7);
  EXPECT_EQ(r.summary.message, "ok");
}

TEST(ModelFitToReconstruction, RejectsMismatchedSizes) {
  const KinematicModel& model = ArmModel();
  const KeypointSet& set = KeypointSet::ArmHand28();
  ModelFit fit = ThreeFrames();
  fit.scales = Eigen::VectorXd::Ones(3);
  EXPECT_THAT([&] { ModelFitToReconstruction(model, set, fit); },
              ::testing::ThrowsMessage<Error>(HasSubstr("3 scales")));
  fit = ThreeFrames();
  fit.frame_status.pop_back();
  EXPECT_THAT([&] { ModelFitToReconstruction(model, set, fit); },
              ::testing::ThrowsMessage<Error>(HasSubstr("2 frame statuses for 3 frames")));
  fit = ThreeFrames();
  fit.coordinates = CoordinateTrajectory(3, 4);
  EXPECT_THAT([&] { ModelFitToReconstruction(model, set, fit); },
              ::testing::ThrowsMessage<Error>(HasSubstr("4 coordinates per frame")));
  fit = ThreeFrames();
  fit.offsets = MarkerPoints::Zero(2, 3);
  EXPECT_THAT([&] { ModelFitToReconstruction(model, set, fit); },
              ::testing::ThrowsMessage<Error>(HasSubstr("2 marker offsets")));
}

}  // namespace
}  // namespace hb
