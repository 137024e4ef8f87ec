#include "methods/dlt.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstring>
#include <random>

#include "core/error.h"
#include "core/registry.h"
#include "tests/methods/ring_scene.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

using testing::ExpectNaNIffNotValid;
using testing::LookAtCamera;
using testing::MakeScene;
using testing::MaxError;
using testing::RingRig;
using testing::Scene;

Reconstruction RunDlt(const Scene& s, DltOptions options = {}) {
  const DltMethod method(options);
  MethodInput input;
  input.observations = &s.observations;
  input.rig = &s.rig;
  return method.Reconstruct(input);
}


TEST(Dlt, ExactWithoutNoise) {
  const Scene s = MakeScene({0, 0, 0}, 4);
  const Reconstruction r = RunDlt(s);
  ASSERT_EQ(r.point_status.size(), 4u * 28);
  for (PointStatus st : r.point_status) EXPECT_EQ(st, PointStatus::kValid);
  // 1e-9 m: mrcal's iterative OPENCV8 unprojection is exact to ~1e-12 rad.
  EXPECT_LT(MaxError(r, s.truth), 1e-9);
  for (double c : r.point_confidence) EXPECT_NEAR(c, 0.9, 1e-12);
  EXPECT_THAT(r.summary.message, HasSubstr("valid 112"));
  EXPECT_GE(r.summary.seconds, 0);
}

TEST(Dlt, ExactWithTheWorldOriginFarAway) {
  const Scene s = MakeScene({1000, 1500, -800}, 3);
  const Reconstruction r = RunDlt(s);
  for (PointStatus st : r.point_status) EXPECT_EQ(st, PointStatus::kValid);
  // 1e-8 m: coordinates of 1e3 m carry ~1e-13 m rounding per operation.
  EXPECT_LT(MaxError(r, s.truth), 1e-8);
}

TEST(Dlt, OneCorruptedCameraMovesIt) {
  Scene s = MakeScene({0, 0, 0}, 2);
  for (int t = 0; t < 2; ++t)
    for (int j = 0; j < 28; ++j) {
      Detection2D& d = s.observations.at(t, 2, j);
      d.u += 60;
      d.v -= 50;
    }
  const Reconstruction r = RunDlt(s);
  double sum = 0;
  for (int t = 0; t < 2; ++t)
    for (int j = 0; j < 28; ++j) sum += (r.keypoints_in_world.at(t, j) - s.truth.at(t, j)).norm();
  // 78 px at 1.7 m and f = 1500 px shift that camera's ray by ~9 cm; the
  // all-camera least squares spreads about 1/8 of it into the point.
  EXPECT_GT(sum / 56, 5e-3);
}

TEST(Dlt, MissingDataGetsAStatusNeverSilentNaN) {
  Scene s = MakeScene({0, 0, 0}, 3);
  // Frame 0: every detection missing.
  for (int c = 0; c < 8; ++c)
    for (int j = 0; j < 28; ++j) s.observations.SetMissing(0, c, j);
  // Frame 1: keypoint 5 seen by camera 0 only; keypoint 6 by cameras 0 and 4.
  for (int c = 1; c < 8; ++c) s.observations.SetMissing(1, c, 5);
  for (int c = 1; c < 8; ++c)
    if (c != 4) s.observations.SetMissing(1, c, 6);
  // Camera 7 has no detections at all.
  for (int t = 0; t < 3; ++t)
    for (int j = 0; j < 28; ++j) s.observations.SetMissing(t, 7, j);
  const Reconstruction r = RunDlt(s);
  for (int j = 0; j < 28; ++j) EXPECT_EQ(r.status(0, j), PointStatus::kTooFewViews);
  EXPECT_EQ(r.status(1, 5), PointStatus::kTooFewViews);
  EXPECT_EQ(r.status(1, 6), PointStatus::kValid);
  EXPECT_LT((r.keypoints_in_world.at(1, 6) - s.truth.at(1, 6)).norm(), 1e-9);
  for (int j = 0; j < 28; ++j) EXPECT_EQ(r.status(2, j), PointStatus::kValid);
  ExpectNaNIffNotValid(r);
  EXPECT_EQ(r.point_confidence[5 + 28], 0.0);
  EXPECT_THAT(r.summary.message, HasSubstr("too_few_views 29"));
}

TEST(Dlt, MinConfidenceAndMinCamerasDropViews) {
  Scene s = MakeScene({0, 0, 0}, 1);
  // Keypoint 0 is seen confidently by two cameras only.
  for (int c = 2; c < 8; ++c) s.observations.at(0, c, 0).confidence = 0.2;
  DltOptions options;
  options.views.min_confidence = 0.5;
  Reconstruction r = RunDlt(s, options);
  EXPECT_EQ(r.status(0, 0), PointStatus::kValid);
  options.views.min_cameras = 3;
  r = RunDlt(s, options);
  EXPECT_EQ(r.status(0, 0), PointStatus::kTooFewViews);
  EXPECT_EQ(r.status(0, 1), PointStatus::kValid);
}

TEST(Dlt, PointBehindACameraIsBehindCamera) {
  const Eigen::Vector3d p(0, 0, 0);
  Scene s;
  s.rig = Rig({LookAtCamera("a", {2, 0, 0}, p, false), LookAtCamera("b", {0, 2, 0.3}, p, true),
               LookAtCamera("c", {0, -1.5, 0}, {0, -5, 0}, false)});
  KeypointSet one("one", {"p"}, {});
  s.observations = Observations2D(1, 3, one, 30);
  for (int c = 0; c < 3; ++c) {
    // mrcal projects a point behind a pinhole camera onto its mirror pixel.
    const Eigen::Vector2d q = s.rig[c].Project(p);
    s.observations.Set(0, c, 0, q[0], q[1], 1);
  }
  const Reconstruction r = RunDlt(s);
  EXPECT_EQ(r.status(0, 0), PointStatus::kBehindCamera);
  ExpectNaNIffNotValid(r);
}

TEST(Dlt, ParallelRaysAreDegenerate) {
  Scene s;
  s.rig = Rig({LookAtCamera("left", {0, 0, 0}, {0, 10, 0}, false),
               LookAtCamera("right", {0.1, 0, 0}, {0.1, 10, 0}, false)});
  KeypointSet two("two", {"far", "near"}, {});
  s.observations = Observations2D(1, 2, two, 30);
  for (int c = 0; c < 2; ++c) {
    // 10 m away with a 0.1 m baseline: 0.57 degrees; 2 m away: 2.9 degrees.
    const Eigen::Vector2d far = s.rig[c].Project({0.05, 10, 0});
    const Eigen::Vector2d near = s.rig[c].Project({0.05, 2, 0});
    s.observations.Set(0, c, 0, far[0], far[1], 1);
    s.observations.Set(0, c, 1, near[0], near[1], 1);
  }
  Reconstruction r = RunDlt(s);
  EXPECT_EQ(r.status(0, 0), PointStatus::kDegenerate);
  EXPECT_EQ(r.status(0, 1), PointStatus::kValid);
  ExpectNaNIffNotValid(r);
  DltOptions loose;
  loose.views.min_ray_angle_deg = 0.3;
  r = RunDlt(s, loose);
  EXPECT_EQ(r.status(0, 0), PointStatus::kValid);
}

TEST(Dlt, ThreadCountDoesNotChangeResults) {
  const Scene s = MakeScene({0.2, 0.1, 0.9}, 37, 2.0, 5);
  DltOptions one;
  one.num_threads = 1;
  DltOptions four;
  four.num_threads = 4;
  const Reconstruction a = RunDlt(s, one);
  const Reconstruction b = RunDlt(s, four);
  testing::ExpectBitIdentical(a, b);
  // And the noise is really there (the comparison is not of exact zeros).
  EXPECT_GT(MaxError(a, s.truth), 1e-4);
}

TEST(Dlt, BadInputThrowsWithAMessage) {
  Scene s = MakeScene({0, 0, 0}, 1);
  const DltMethod method{DltOptions{}};
  MethodInput input;
  input.rig = &s.rig;
  EXPECT_THROW(method.Reconstruct(input), Error);  // no observations
  input.observations = &s.observations;

  const Rig one({s.rig[0]});
  input.rig = &one;
  try {
    method.Reconstruct(input);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("dlt: the rig has 1 camera(s)"));
    EXPECT_THAT(e.what(), HasSubstr("at least 2"));
  }

  const Rig three({s.rig[0], s.rig[1], s.rig[2]});
  input.rig = &three;
  try {
    method.Reconstruct(input);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("the rig has 3 cameras but the observations have 8"));
  }

  input.rig = &s.rig;
  s.observations.at(0, 3, 12).confidence = 1.5;
  try {
    method.Reconstruct(input);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("camera 3"));
    EXPECT_THAT(e.what(), HasSubstr("1.5 is outside [0, 1]"));
  }
}

TEST(DltOptions, RegistryBuildsAndChecksThem) {
  MethodRegistry registry("method");
  RegisterPlugin<DltMethod, DltOptions>(&registry, "dlt", "all-camera weighted DLT");
  ConfigNode node = ConfigNode::Map();
  node.Set("plugin", ConfigNode::Scalar("dlt"));
  node.Set("min_cameras", ConfigNode::Scalar("3"));
  node.Set("num_threads", ConfigNode::Scalar("2"));
  const std::unique_ptr<Method> m = registry.Create("dlt", node);
  const auto* dlt = dynamic_cast<const DltMethod*>(m.get());
  ASSERT_NE(dlt, nullptr);
  EXPECT_EQ(dlt->options().views.min_cameras, 3);
  EXPECT_EQ(dlt->options().num_threads, 2);

  node.Set("min_cameras", ConfigNode::Scalar("1"));
  try {
    registry.Create("dlt", node);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "DltOptions::min_cameras = 1. Violated constraint: min_cameras >= 2");
  }
  DltOptions bad;
  bad.views.min_confidence = 1.2;
  EXPECT_THROW(bad.Check(), Error);
  bad = DltOptions();
  bad.num_threads = -1;
  EXPECT_THROW(bad.Check(), Error);
  bad = DltOptions();
  bad.views.min_ray_angle_deg = 0;
  EXPECT_THROW(bad.Check(), Error);

  std::vector<std::string> names;
  for (const FieldInfo& f : registry.Get("dlt").options) names.push_back(f.name);
  EXPECT_THAT(names, ::testing::ElementsAre("min_confidence", "min_cameras",
                                            "min_ray_angle_deg", "num_threads"));
}

}  // namespace
}  // namespace hb
