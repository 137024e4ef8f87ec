// The end-to-end objective (paper F.4) against a hand computation.
#include "methods/reprojection_objective.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

#include "core/error.h"
#include "core/marker_map.h"
#include "tests/methods/ring_scene.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

KinematicModel LoadArmHand() {
  const KeypointSet& keypoints = KeypointSet::ArmHand28();
  std::vector<std::string> names;
  for (int j = 0; j < keypoints.size(); ++j) names.push_back(keypoints.Name(j));
  ScaleGroupSpec hand;
  hand.name = "hand";
  hand.bodies = {"carpus", "hand"};
  return KinematicModel::Load(testing::SourcePath("models/arm_hand_right.xml"),
                              MarkerMap::FromLists(names, names, {hand}, "arm_hand_28"));
}

class ReprojectionObjectiveTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fit_.coordinates = CoordinateTrajectory(2, model_.num_coordinates());
    fit_.coordinates.row(0) = model_.NeutralCoordinates().transpose();
    fit_.coordinates.row(1) = model_.NeutralCoordinates().transpose();
    fit_.coordinates(1, model_.CoordinateIndex("elbow_flexion")) = 1.0;
    fit_.scales = Eigen::VectorXd::Constant(1, 1.1);
    fit_.offsets = model_.ZeroOffsets();
    fit_.offsets(0, 0) = 0.01;  // sternum moved 1 cm along its body's x
    fit_.frame_status = {PointStatus::kValid, PointStatus::kValid};
    const MarkerPoints m0 =
        model_.Markers(fit_.coordinates.row(0).transpose(), fit_.scales, fit_.offsets);
    const MarkerPoints m1 =
        model_.Markers(fit_.coordinates.row(1).transpose(), fit_.scales, fit_.offsets);
    rig_ = testing::RingRig(m0.colwise().mean().transpose());
    observations_ = Observations2D(2, 8, KeypointSet::ArmHand28(), 30);
    // Frame 0, camera 0, sternum: 0.5 px off (quadratic zone), confidence 0.8.
    const Eigen::Vector2d p0 = rig_[0].Project(m0.row(0).transpose());
    observations_.Set(0, 0, 0, p0.x() + 0.3, p0.y() - 0.4, 0.8);
    // Frame 1, camera 2, thumb_tip: (3, 4) px off, error 5 (linear zone), 0.5.
    const Eigen::Vector2d p1 = rig_[2].Project(m1.row(11).transpose());
    observations_.Set(1, 2, 11, p1.x() + 3, p1.y() + 4, 0.5);
  }

  KinematicModel model_ = LoadArmHand();
  ModelFit fit_;
  Rig rig_;
  Observations2D observations_;
};

TEST_F(ReprojectionObjectiveTest, HandComputation) {
  const ReprojectionObjectiveValue v =
      EvaluateReprojectionObjective(observations_, rig_, model_, fit_, {});
  // g(0.5) = 0.125, g(5) = 1 * (5 - 0.5) = 4.5; T J C = 2 * 28 * 8.
  const double reprojection = (0.8 * 0.125 + 0.5 * 4.5) / (2 * 28 * 8);
  const double offsets = 0.01 * 0.01 / (3 * 28);
  EXPECT_NEAR(v.reprojection, reprojection, 1e-9 * reprojection);
  EXPECT_NEAR(v.offsets, offsets, 1e-15);
  EXPECT_NEAR(v.total, reprojection + 1e3 * offsets, 1e-9 * v.total);
  EXPECT_EQ(v.num_detections, 2);
}

TEST_F(ReprojectionObjectiveTest, HuberThresholdAndConfidenceFilter) {
  ReprojectionObjectiveOptions options;
  options.huber_px = 10;  // both errors in the quadratic zone: g(5) = 12.5
  options.offset_weight = 0;
  options.min_confidence = 0.6;  // drops the 0.5 detection
  const ReprojectionObjectiveValue v =
      EvaluateReprojectionObjective(observations_, rig_, model_, fit_, options);
  EXPECT_NEAR(v.reprojection, 0.8 * 0.125 / (2 * 28 * 8), 1e-12);
  EXPECT_EQ(v.num_detections, 1);
  EXPECT_EQ(v.total, v.reprojection);
  options.min_confidence = 0;
  EXPECT_NEAR(EvaluateReprojectionObjective(observations_, rig_, model_, fit_, options).reprojection,
              (0.8 * 0.125 + 0.5 * 12.5) / (2 * 28 * 8), 1e-11);
}

TEST_F(ReprojectionObjectiveTest, FailedFramesAreSkipped) {
  fit_.frame_status[1] = PointStatus::kFailed;
  fit_.coordinates.row(1).setConstant(std::numeric_limits<double>::quiet_NaN());
  const ReprojectionObjectiveValue v =
      EvaluateReprojectionObjective(observations_, rig_, model_, fit_, {});
  EXPECT_NEAR(v.reprojection, 0.8 * 0.125 / (2 * 28 * 8), 1e-12);
  EXPECT_EQ(v.num_detections, 1);
}

TEST_F(ReprojectionObjectiveTest, BehindTheCameraContributesNothing) {
  // Move the whole model 5 m behind camera 0 (along minus its optical axis).
  const Eigen::Vector3d back = -5 * rig_[0].cam_from_world().R().row(2).transpose();
  for (int t = 0; t < 2; ++t)
    for (int k = 0; k < 3; ++k) fit_.coordinates(t, k) += back[k];
  const ReprojectionObjectiveValue v =
      EvaluateReprojectionObjective(observations_, rig_, model_, fit_, {});
  EXPECT_TRUE(std::isfinite(v.total));
  EXPECT_EQ(v.num_detections, 2);
  // The sternum term (camera 0) is 0: the value is the thumb term alone.
  EXPECT_GT(v.reprojection, 0);
  Observations2D thumb_only = observations_;
  thumb_only.SetMissing(0, 0, 0);
  EXPECT_EQ(EvaluateReprojectionObjective(thumb_only, rig_, model_, fit_, {}).reprojection,
            v.reprojection);
}

TEST_F(ReprojectionObjectiveTest, BadInput) {
  ModelFit wrong = fit_;
  wrong.coordinates = CoordinateTrajectory::Zero(3, model_.num_coordinates());
  try {
    EvaluateReprojectionObjective(observations_, rig_, model_, wrong, {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("expected 2 frames"));
  }
  ReprojectionObjectiveOptions options;
  options.huber_px = 0;
  try {
    EvaluateReprojectionObjective(observations_, rig_, model_, fit_, options);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("huber_px > 0"));
  }
  EXPECT_THROW(EvaluateReprojectionObjective(observations_, testing::RingRig(Eigen::Vector3d::Zero(), 4),
                                             model_, fit_, {}),
               Error);
}

// One check of the objective's options, for the objective and both trajectory fits.
TEST(ReprojectionObjectiveOptions, CheckNamesTheFieldAndTheRule) {
  EXPECT_NO_THROW(ReprojectionObjectiveOptions().Check());
  const auto message = [](const ReprojectionObjectiveOptions& o) {
    try {
      o.Check();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  ReprojectionObjectiveOptions o;
  o.huber_px = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(message(o), HasSubstr("ReprojectionObjectiveOptions::huber_px = nan. Violated constraint: huber_px > 0"));
  o = {};
  o.offset_weight = -1;
  EXPECT_THAT(message(o), HasSubstr("offset_weight = -1. Violated constraint: offset_weight >= 0"));
  o = {};
  o.min_confidence = 1.5;
  EXPECT_THAT(message(o), HasSubstr("min_confidence = 1.5. Violated constraint: 0 <= min_confidence <= 1"));
}

TEST_F(ReprojectionObjectiveTest, ErrorsOfTheDetectionsInTheObjective) {
  // The two detections of the fixture, in (frame, camera, keypoint) order.
  std::vector<double> e = ReprojectionErrorsPx(observations_, rig_, model_, fit_, {});
  ASSERT_EQ(e.size(), 2u);
  EXPECT_NEAR(e[0], 0.5, 1e-9);
  EXPECT_NEAR(e[1], 5.0, 1e-9);
  ReprojectionObjectiveOptions options;
  options.min_confidence = 0.6;
  e = ReprojectionErrorsPx(observations_, rig_, model_, fit_, options);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NEAR(e[0], 0.5, 1e-9);
  fit_.frame_status[0] = PointStatus::kFailed;
  e = ReprojectionErrorsPx(observations_, rig_, model_, fit_, {});
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NEAR(e[0], 5.0, 1e-9);
}

// The gate sets missing exactly the detections whose error under the fit
// exceeds it (here the 5 px one), and keeps every other entry as it was.
TEST_F(ReprojectionObjectiveTest, GateLeavesOutTheDetectionsTheFitContradicts) {
  int64_t used = 0, dropped = 0;
  const Observations2D gated =
      GateDetectionsByReprojection(observations_, rig_, model_, fit_, {}, 4.9, &used, &dropped);
  EXPECT_EQ(used, 2);
  EXPECT_EQ(dropped, 1);
  EXPECT_EQ(gated.at(1, 2, 11).confidence, 0);
  EXPECT_EQ(gated.at(1, 2, 11).u, observations_.at(1, 2, 11).u);  // the pixel is kept, only unused
  EXPECT_EQ(gated.at(0, 0, 0).confidence, 0.8);
  for (int t = 0; t < 2; ++t)
    for (int c = 0; c < 8; ++c)
      for (int j = 0; j < observations_.num_keypoints(); ++j) {
        if (t == 1 && c == 2 && j == 11) continue;
        const Detection2D& a = gated.at(t, c, j);
        const Detection2D& b = observations_.at(t, c, j);
        EXPECT_TRUE((a.u == b.u || (a.u != a.u && b.u != b.u)) && a.confidence == b.confidence) << t << c << j;
      }
  // Above both errors: nothing is dropped; the evaluation of the gated
  // observations leaves the dropped one out of the objective.
  GateDetectionsByReprojection(observations_, rig_, model_, fit_, {}, 5.1, &used, &dropped);
  EXPECT_EQ(dropped, 0);
  EXPECT_EQ(EvaluateReprojectionObjective(gated, rig_, model_, fit_, {}).num_detections, 1);
  EXPECT_THROW(GateDetectionsByReprojection(observations_, rig_, model_, fit_, {}, 0, nullptr, nullptr), Error);
}

TEST(AdaptiveHuberPx, MedianTimesFactorWithAFloor) {
  EXPECT_DOUBLE_EQ(AdaptiveHuberPx({4, 1, 2}, 3, 1), 6);        // median 2
  EXPECT_DOUBLE_EQ(AdaptiveHuberPx({4, 1, 2, 3}, 2, 1), 5);     // median 2.5
  EXPECT_DOUBLE_EQ(AdaptiveHuberPx({0.1, 0.2, 0.3}, 3, 1), 1);  // floor
  EXPECT_DOUBLE_EQ(AdaptiveHuberPx({}, 3, 1.5), 1.5);           // no data: the floor
  // An outlier moves the mean, not the median.
  EXPECT_DOUBLE_EQ(AdaptiveHuberPx({1, 2, 3, 1000, 2}, 3, 1), 6);
  try {
    AdaptiveHuberPx({1, 2}, 0, 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("median_factor = 0"));
  }
  EXPECT_THROW(AdaptiveHuberPx({1, 2}, 3, 0), Error);
}

}  // namespace
}  // namespace hb
