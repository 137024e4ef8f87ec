#include "methods/robust_triangulation.h"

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

// Mean 3D error over every point, metres.
double MeanError(const Reconstruction& r, const Points3D& truth) {
  double sum = 0;
  for (int t = 0; t < truth.num_frames(); ++t)
    for (int j = 0; j < truth.num_points(); ++j)
      sum += (r.keypoints_in_world.at(t, j) - truth.at(t, j)).norm();
  return sum / (truth.num_frames() * truth.num_points());
}

Reconstruction RunRobust(const Scene& s, RobustTriangulationOptions options = {}) {
  const RobustTriangulationMethod method(options);
  MethodInput input;
  input.observations = &s.observations;
  input.rig = &s.rig;
  return method.Reconstruct(input);
}

Reconstruction RunDlt(const Scene& s) {
  const DltMethod method{DltOptions{}};
  MethodInput input;
  input.observations = &s.observations;
  input.rig = &s.rig;
  return method.Reconstruct(input);
}


// Moves camera c's detections of every point by (du, dv) pixels.
void Corrupt(Scene* s, int c, double du, double dv) {
  for (int t = 0; t < s->observations.num_frames(); ++t)
    for (int j = 0; j < s->observations.num_keypoints(); ++j) {
      Detection2D& d = s->observations.at(t, c, j);
      d.u += du;
      d.v += dv;
    }
}

TEST(RobustTriangulation, ExactWithoutNoise) {
  const Scene s = MakeScene({0, 0, 0}, 3);
  const Reconstruction r = RunRobust(s);
  for (PointStatus st : r.point_status) EXPECT_EQ(st, PointStatus::kValid);
  // 1e-9 m: mrcal's iterative OPENCV8 unprojection is exact to ~1e-12 rad.
  EXPECT_LT(MaxError(r, s.truth), 1e-9);
  // Every camera agrees (weight 1), so the confidence is the detections' 0.9.
  for (double c : r.point_confidence) EXPECT_NEAR(c, 0.9, 1e-9);
  EXPECT_TRUE(r.summary.converged);
  EXPECT_GT(r.summary.iterations, 0);
}

TEST(RobustTriangulation, ExactWithTheWorldOriginFarAway) {
  const Scene s = MakeScene({-1000, 1200, 1000}, 2);
  const Reconstruction r = RunRobust(s);
  for (PointStatus st : r.point_status) EXPECT_EQ(st, PointStatus::kValid);
  // 1e-8 m: coordinates of 1e3 m carry ~1e-13 m rounding per operation.
  EXPECT_LT(MaxError(r, s.truth), 1e-8);
}

TEST(RobustTriangulation, OneCameraIsOutlier) {
  // One of 8 cameras off by (60, -50) px = 78 px on every point; the others exact
  // up to 0.5 px noise.
  Scene s = MakeScene({0, 0, 0}, 3, 0.5, 7);
  const Scene clean = s;
  Corrupt(&s, 5, 60, -50);
  const double robust_clean = MeanError(RunRobust(clean), s.truth);
  const double robust = MeanError(RunRobust(s), s.truth);
  const double dlt = MeanError(RunDlt(s), s.truth);
  // The corrupted camera barely moves the robust result (< 0.2 mm here, far
  // under "a few mm") while it moves the DLT by ~1 cm.
  EXPECT_LT(robust - robust_clean, 2e-4);
  EXPECT_LT(robust, 1e-3);
  EXPECT_GT(dlt, 5e-3);
  EXPECT_GT(dlt, 10 * robust);
  // The 3D confidence loses about the outlier's share: 0.9 * 7/8.
  const Reconstruction r = RunRobust(s);
  for (double c : r.point_confidence) EXPECT_NEAR(c, 0.9 * 7 / 8, 0.03);
}

TEST(RobustTriangulation, SmallSigmaRejectsBetterThanThePapers) {
  // A 30 px outlier moves the pairwise points by ~1-2 cm: sigma = 0.15 m
  // keeps most of its weight, sigma = 0.02 m removes it (docs/architecture.md s.10).
  Scene s = MakeScene({0, 0, 0}, 4, 0.5, 8);
  Corrupt(&s, 2, 25, 18);
  RobustTriangulationOptions paper;
  paper.sigma_m = 0.15;
  const double err_paper = MeanError(RunRobust(s, paper), s.truth);
  const double err_default = MeanError(RunRobust(s), s.truth);
  EXPECT_LT(err_default, 0.7 * err_paper);
}

TEST(RobustTriangulation, AdaptiveSpreadKeepsGoodCamerasUnderLargeNoise) {
  // At 24 px of noise the pairwise points scatter by centimetres: a fixed
  // sigma_m = 0.02 m down-weights good cameras at random and loses accuracy
  // against the all-camera DLT; the adaptive spread (the default) widens
  // sigma with the scatter and stays close to it (within 10%; measured: 7%).
  const Scene s = MakeScene({0.1, 0.2, 1.0}, 20, 24.0, 11);
  const double dlt = MeanError(RunDlt(s), s.truth);
  RobustTriangulationOptions fixed;
  fixed.sigma_spread_factor = 0;
  const double err_fixed = MeanError(RunRobust(s, fixed), s.truth);
  const double err_adaptive = MeanError(RunRobust(s), s.truth);
  EXPECT_GT(err_fixed, 1.15 * dlt) << "fixed " << err_fixed << " dlt " << dlt;
  EXPECT_LT(err_adaptive, 1.1 * dlt) << "adaptive " << err_adaptive << " dlt " << dlt;
  EXPECT_LT(err_adaptive, 0.95 * err_fixed);
}

TEST(RobustTriangulation, NoisyErrorCloseToDltWithoutOutliers) {
  // Without outliers the down-weighting must cost little: at 2 px noise the
  // mean error stays within 15% of the all-camera DLT's.
  const Scene s = MakeScene({0.1, 0.2, 1.0}, 20, 2.0, 9);
  const double dlt = MeanError(RunDlt(s), s.truth);
  const double robust = MeanError(RunRobust(s), s.truth);
  EXPECT_GT(dlt, 3e-4);  // the noise is there
  EXPECT_LT(robust, 1.15 * dlt);
}

TEST(RobustTriangulation, WorksOnAnyKeypointSet) {
  // A 5-point "body" set spread over 1.8 m, cameras 4 m away.
  const KeypointSet body("body_5", {"head", "neck", "pelvis", "left_knee", "right_ankle"},
                         {{0, 1}, {1, 2}, {2, 3}, {2, 4}});
  Scene s;
  std::vector<Camera> cameras;
  for (int i = 0; i < 6; ++i) {
    const double a = 2 * M_PI * i / 6 + 0.2;
    cameras.push_back(LookAtCamera("c" + std::to_string(i),
                                   {4 * std::cos(a), 4 * std::sin(a), 1.5}, {0, 0, 0.9},
                                   i % 2 == 0));
  }
  s.rig = Rig(cameras);
  const std::vector<Eigen::Vector3d> pts = {
      {0, 0, 1.7}, {0, 0, 1.5}, {0, 0, 1.0}, {0.1, 0.05, 0.5}, {-0.1, -0.1, 0.05}};
  s.truth = Points3D(1, 5);
  s.observations = Observations2D(1, 6, body, 30);
  for (int j = 0; j < 5; ++j) {
    s.truth.at(0, j) = pts[j];
    for (int c = 0; c < 6; ++c) {
      const Eigen::Vector2d q = s.rig[c].Project(pts[j]);
      s.observations.Set(0, c, j, q[0], q[1], 0.7);
    }
  }
  const Reconstruction r = RunRobust(s);
  for (PointStatus st : r.point_status) EXPECT_EQ(st, PointStatus::kValid);
  EXPECT_LT(MaxError(r, s.truth), 1e-9);
}

TEST(RobustTriangulation, MissingDataGetsAStatusNeverSilentNaN) {
  Scene s = MakeScene({0, 0, 0}, 3);
  for (int c = 0; c < 8; ++c)
    for (int j = 0; j < 28; ++j) s.observations.SetMissing(0, c, j);  // all-NaN frame
  for (int c = 1; c < 8; ++c) s.observations.SetMissing(1, c, 9);     // single view
  for (int t = 0; t < 3; ++t)
    for (int j = 0; j < 28; ++j) s.observations.SetMissing(t, 0, j);  // a camera sees nothing
  const Reconstruction r = RunRobust(s);
  for (int j = 0; j < 28; ++j) EXPECT_EQ(r.status(0, j), PointStatus::kTooFewViews);
  EXPECT_EQ(r.status(1, 9), PointStatus::kTooFewViews);
  EXPECT_EQ(r.status(1, 10), PointStatus::kValid);
  for (int j = 0; j < 28; ++j) EXPECT_EQ(r.status(2, j), PointStatus::kValid);
  EXPECT_LT((r.keypoints_in_world.at(2, 3) - s.truth.at(2, 3)).norm(), 1e-9);
  ExpectNaNIffNotValid(r);
}

TEST(RobustTriangulation, ParallelRaysAndBehindCameraGetTheirStatus) {
  Scene s;
  s.rig = Rig({LookAtCamera("left", {0, 0, 0}, {0, 10, 0}, false),
               LookAtCamera("right", {0.1, 0, 0}, {0.1, 10, 0}, false),
               LookAtCamera("back", {0, 12, 0}, {0, 20, 0}, false)});
  KeypointSet three("three", {"far", "behind", "outvoted"}, {});
  s.observations = Observations2D(1, 3, three, 30);
  const Eigen::Vector3d far(0.05, 10, 0);
  const Eigen::Vector3d near(0.05, 2, 0.3);
  // "far": 10 m away with a 0.1 m baseline, rays 0.57 degrees apart.
  for (int c = 0; c < 2; ++c) {
    const Eigen::Vector2d q = s.rig[c].Project(far);
    s.observations.Set(0, c, 0, q[0], q[1], 1);
  }
  // "behind": seen by "left" and by "back", which looks away from it (mrcal
  // projects it onto the mirror pixel): the only pair has it behind a camera.
  for (int c : {0, 2}) {
    const Eigen::Vector2d q = s.rig[c].Project(near);
    s.observations.Set(0, c, 1, q[0], q[1], 1);
  }
  // "outvoted": the same point seen by all three. The pairs with "back" are
  // behind it and drop out, so "back" gets camera weight 0 and the point is
  // triangulated from the two cameras in front of it.
  for (int c = 0; c < 3; ++c) {
    const Eigen::Vector2d q = s.rig[c].Project(near);
    s.observations.Set(0, c, 2, q[0], q[1], 1);
  }
  const Reconstruction r = RunRobust(s);
  EXPECT_EQ(r.status(0, 0), PointStatus::kDegenerate);
  EXPECT_EQ(r.status(0, 1), PointStatus::kBehindCamera);
  ASSERT_EQ(r.status(0, 2), PointStatus::kValid);
  EXPECT_LT((r.keypoints_in_world.at(0, 2) - near).norm(), 1e-9);
  EXPECT_NEAR(r.point_confidence[2], 2.0 / 3.0, 1e-9);  // two of three cameras kept
  ExpectNaNIffNotValid(r);
}

TEST(RobustTriangulation, ThreadCountDoesNotChangeResults) {
  Scene s = MakeScene({0.2, 0.1, 0.9}, 37, 2.0, 5);
  Corrupt(&s, 6, 40, 0);
  RobustTriangulationOptions one;
  one.num_threads = 1;
  RobustTriangulationOptions four;
  four.num_threads = 4;
  const Reconstruction a = RunRobust(s, one);
  const Reconstruction b = RunRobust(s, four);
  testing::ExpectBitIdentical(a, b);
  EXPECT_EQ(a.summary.iterations, b.summary.iterations);
  EXPECT_GT(MaxError(a, s.truth), 1e-4);  // not a comparison of exact zeros
}

TEST(RobustTriangulation, BadInputThrowsWithAMessage) {
  Scene s = MakeScene({0, 0, 0}, 1);
  const RobustTriangulationMethod method{RobustTriangulationOptions{}};
  MethodInput input;
  input.observations = &s.observations;
  const Rig one({s.rig[0]});
  input.rig = &one;
  try {
    method.Reconstruct(input);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("robust_triangulation: the rig has 1 camera(s)"));
  }
  const Rig seven({s.rig[0], s.rig[1], s.rig[2], s.rig[3], s.rig[4], s.rig[5], s.rig[6]});
  input.rig = &seven;
  try {
    method.Reconstruct(input);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("the rig has 7 cameras but the observations have 8"));
  }
  input.rig = &s.rig;
  s.observations.at(0, 1, 4).confidence = -0.1;
  try {
    method.Reconstruct(input);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("robust_triangulation: observations: frame 0, camera 1"));
    EXPECT_THAT(e.what(), HasSubstr("outside [0, 1]"));
  }
  input.observations = nullptr;
  EXPECT_THROW(method.Reconstruct(input), Error);
}

TEST(RobustTriangulationOptions, RegistryBuildsAndChecksThem) {
  MethodRegistry registry("method");
  RegisterPlugin<RobustTriangulationMethod, RobustTriangulationOptions>(
      &registry, "robust_triangulation", "pairwise-median robust triangulation");
  ConfigNode node = ConfigNode::Map();
  node.Set("sigma_m", ConfigNode::Scalar("0.05"));
  node.Set("min_confidence", ConfigNode::Scalar("0.3"));
  const std::unique_ptr<Method> m = registry.Create("robust_triangulation", node);
  const auto* robust = dynamic_cast<const RobustTriangulationMethod*>(m.get());
  ASSERT_NE(robust, nullptr);
  EXPECT_EQ(robust->options().sigma_m, 0.05);
  EXPECT_EQ(robust->options().views.min_confidence, 0.3);
  node.Set("sigma_m", ConfigNode::Scalar("-1"));
  try {
    registry.Create("robust_triangulation", node);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "RobustTriangulationOptions::sigma_m = -1. Violated constraint: sigma_m > 0");
  }
  ConfigNode typo = ConfigNode::Map();
  typo.Set("sigma", ConfigNode::Scalar("0.05"));
  try {
    registry.Create("robust_triangulation", typo);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("'sigma'"));
    EXPECT_THAT(e.what(), HasSubstr("sigma_m"));
  }
  RobustTriangulationOptions bad;
  bad.views.min_cameras = 1;
  EXPECT_THROW(bad.Check(), Error);
  std::vector<std::string> names;
  for (const FieldInfo& f : registry.Get("robust_triangulation").options) names.push_back(f.name);
  EXPECT_THAT(names, ::testing::ElementsAre("sigma_m", "sigma_spread_factor", "min_confidence",
                                            "min_cameras", "min_ray_angle_deg", "num_threads"));
}

}  // namespace
}  // namespace hb
