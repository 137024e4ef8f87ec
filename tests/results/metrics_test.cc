#include "results/metrics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "core/angles.h"
#include "core/error.h"
#include "tests/results/four_cameras.h"

namespace hb {
namespace {

using ::testing::HasSubstr;


// PINHOLE camera with power-of-two focal length and integer centre, so that a
// point with dyadic coordinates projects to an exactly representable pixel and
// placed pixel errors (3, 7, 12 px) come back exactly.
Camera ExactPinhole(const std::string& name, const Eigen::Vector3d& t_cam_from_world,
                    double f = 512, int width = 640, int height = 480) {
  return Camera(name, width, height, LensModel::FromName("PINHOLE"), {f, f, 320, 240},
                RigidTransform(Eigen::Vector3d::Zero(), t_cam_from_world));
}


// Two OPENCV8 cameras with distortion and a PINHOLE one, around (0, 0, 2).
Rig GeneralRig() {
  const Eigen::Vector3d target(0, 0, 2);
  std::vector<Camera> cams;
  cams.emplace_back("left", 1280, 1024, LensModel::FromName("OPENCV8"),
                    std::vector<double>{1100, 1105, 640.3, 511.7, -0.12, 0.05, 0.001,
                                        -0.0005, 0.01, 0.002, -0.001, 0.0005},
                    testing::LookAtYUp({-0.8, -0.1, 0.3}, target));
  cams.emplace_back("right", 1280, 1024, LensModel::FromName("OPENCV8"),
                    std::vector<double>{950, 948, 630.0, 520.2, 0.08, -0.02, -0.001, 0.0007,
                                        0.003, 0.0, 0.001, 0.0},
                    testing::LookAtYUp({0.9, 0.05, 0.4}, target));
  cams.emplace_back("front", 640, 480, LensModel::FromName("PINHOLE"),
                    std::vector<double>{600, 600, 319.5, 239.5},
                    testing::LookAtYUp({0, 0, 0}, target));
  return Rig(std::move(cams));
}

KeypointSet Tiny(int n) {
  std::vector<std::string> names;
  for (int i = 0; i < n; ++i) names.push_back("k" + std::to_string(i));
  return KeypointSet("tiny", names, {});
}

Reconstruction FromPoints(const Points3D& points) {
  Reconstruction r;
  r.keypoints_in_world = points;
  r.point_status.assign(static_cast<size_t>(points.num_frames()) * points.num_points(),
                        PointStatus::kValid);
  return r;
}

// Random points near (0, 0, 2), seeded.
Points3D RandomPoints(int frames, int points, uint32_t seed, double spread_m = 0.1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-spread_m, spread_m);
  Points3D p(frames, points);
  for (int t = 0; t < frames; ++t)
    for (int j = 0; j < points; ++j) p.at(t, j) = Eigen::Vector3d(u(rng), u(rng), 2 + u(rng));
  return p;
}

// Detections equal to the exact projections (noise-free), confidence 0.9.
Observations2D Project(const Rig& rig, const Points3D& points, const KeypointSet& set) {
  Observations2D obs(points.num_frames(), static_cast<int>(rig.size()), set, 30);
  for (int t = 0; t < points.num_frames(); ++t)
    for (size_t c = 0; c < rig.size(); ++c)
      for (int j = 0; j < points.num_points(); ++j) {
        const Eigen::Vector2d q = rig[c].Project(points.at(t, j));
        obs.Set(t, static_cast<int>(c), j, q.x(), q.y(), 0.9);
      }
  return obs;
}

void ExpectBalanced(const PointCounts& c) {
  EXPECT_EQ(c.considered, c.used + c.ExcludedTotal()) << c.ToString();
  EXPECT_LE(c.FailedTotal(), c.used) << c.ToString();
}

// One frame, 2 exact pinhole cameras, 3 keypoints at dyadic positions whose
// detections sit at placed pixel errors: camera 0 {3, 7, 12} px along u,
// camera 1 {5 (a 3-4-5 offset), 10, 20} px.
struct PlacedErrors {
  Rig rig;
  KeypointSet set = Tiny(3);
  Points3D points{1, 3};
  Observations2D obs;
  PlacedErrors(std::vector<double> confidences = {0.9, 0.9, 0.9}) {
    rig = Rig({ExactPinhole("c0", {0, 0, 0}), ExactPinhole("c1", {-0.5, 0, 0})});
    points.at(0, 0) = Eigen::Vector3d(0.25, 0.125, 2);
    points.at(0, 1) = Eigen::Vector3d(-0.25, 0.0625, 2);
    points.at(0, 2) = Eigen::Vector3d(0.5, -0.25, 4);
    obs = Observations2D(1, 2, set, 30);
    const std::vector<std::vector<Eigen::Vector2d>> offsets = {
        {{3, 0}, {7, 0}, {0, -12}}, {{3, 4}, {-10, 0}, {0, 20}}};
    for (int c = 0; c < 2; ++c)
      for (int j = 0; j < 3; ++j) {
        const Eigen::Vector2d q = rig[c].Project(points.at(0, j)) + offsets[c][j];
        obs.Set(0, c, j, q.x(), q.y(), confidences[j]);
      }
  }
};

TEST(GeometricConsistency, PlacedErrorsStrictAndInclusive) {
  PlacedErrors s;
  // The setup must really produce the exact errors the test reasons about.
  const Eigen::Vector2d q = s.rig[1].Project(s.points.at(0, 0));
  ASSERT_EQ((q - Eigen::Vector2d(s.obs.at(0, 1, 0).u, s.obs.at(0, 1, 0).v)).norm(), 5.0);

  const GeometricConsistencyResult strict =
      GeometricConsistency(s.rig, s.obs, FromPoints(s.points));
  EXPECT_EQ(strict.status, MetricStatus::kOk);
  EXPECT_EQ(strict.counts.used, 6);
  ExpectBalanced(strict.counts);
  // Errors {3, 5, 7, 10, 12, 20}: strict < counts {3} below 5 and {3, 5, 7} below 10.
  EXPECT_DOUBLE_EQ(strict.gc5, 1.0 / 6);
  EXPECT_DOUBLE_EQ(strict.gc10, 3.0 / 6);
  ASSERT_EQ(strict.values.size(), 2u);
  EXPECT_DOUBLE_EQ(strict.values[0], strict.gc5);
  EXPECT_DOUBLE_EQ(strict.values[1], strict.gc10);
  EXPECT_DOUBLE_EQ(strict.At(12), 4.0 / 6);
  EXPECT_DOUBLE_EQ(strict.At(12.0001), 5.0 / 6);
  ASSERT_EQ(strict.per_camera.size(), 2u);
  EXPECT_DOUBLE_EQ(strict.per_camera[0].values[0], 1.0 / 3);  // {3} < 5
  EXPECT_DOUBLE_EQ(strict.per_camera[1].values[1], 1.0 / 3);  // {5} < 10

  GeometricConsistencyOptions inclusive;
  inclusive.distance_inclusive = true;
  const GeometricConsistencyResult incl =
      GeometricConsistency(s.rig, s.obs, FromPoints(s.points), inclusive);
  EXPECT_DOUBLE_EQ(incl.gc5, 2.0 / 6);
  EXPECT_DOUBLE_EQ(incl.gc10, 4.0 / 6);
}

TEST(GeometricConsistency, CurveFromZeroToThirty) {
  PlacedErrors s;
  const GeometricConsistencyResult r = GeometricConsistency(s.rig, s.obs, FromPoints(s.points));
  ASSERT_EQ(r.curve_thresholds_px.size(), 31u);
  EXPECT_EQ(r.curve_thresholds_px.front(), 0);
  EXPECT_EQ(r.curve_thresholds_px.back(), 30);
  ASSERT_EQ(r.curve.size(), 31u);
  EXPECT_EQ(r.curve[0], 0);
  EXPECT_DOUBLE_EQ(r.curve[4], 1.0 / 6);   // d = 4: {3}
  EXPECT_DOUBLE_EQ(r.curve[8], 3.0 / 6);   // d = 8: {3, 5, 7}
  EXPECT_DOUBLE_EQ(r.curve[20], 5.0 / 6);  // d = 20, strict: 20 is not below
  EXPECT_EQ(r.curve[21], 1);
  for (size_t k = 1; k < r.curve.size(); ++k) EXPECT_GE(r.curve[k], r.curve[k - 1]);
}

TEST(GeometricConsistency, ConfidenceGreaterVersusGreaterOrEqual) {
  // Confidences 0.5, 0.51, 0.49 on keypoints with errors {3, 7, 12} (cam 0)
  // and {5, 10, 20} (cam 1).
  PlacedErrors s({0.5, 0.51, 0.49});
  const GeometricConsistencyResult gt = GeometricConsistency(s.rig, s.obs, FromPoints(s.points));
  // w > 0.5 keeps only keypoint 1 (errors 7 and 10).
  EXPECT_EQ(gt.counts.used, 2);
  EXPECT_EQ(gt.counts.Excluded(PointReason::kLowConfidence), 4);
  ExpectBalanced(gt.counts);
  EXPECT_DOUBLE_EQ(gt.gc5, 0);
  EXPECT_DOUBLE_EQ(gt.gc10, 0.5);

  GeometricConsistencyOptions ge;
  ge.confidence_inclusive = true;
  const GeometricConsistencyResult r = GeometricConsistency(s.rig, s.obs, FromPoints(s.points), ge);
  // w >= 0.5 adds keypoint 0 (errors 3 and 5): {3, 5, 7, 10}.
  EXPECT_EQ(r.counts.used, 4);
  EXPECT_EQ(r.counts.Excluded(PointReason::kLowConfidence), 2);
  EXPECT_DOUBLE_EQ(r.gc5, 0.25);
  EXPECT_DOUBLE_EQ(r.gc10, 0.75);
}

TEST(GeometricConsistency, AuthorsCodeGridReadsTenAtTenPointZeroFive) {
  // Errors of 10.03 px: not below 10, but below the authors' grid point 10.05.
  Rig rig({ExactPinhole("c0", {0, 0, 0})});
  KeypointSet set = Tiny(2);
  Points3D p(1, 2);
  p.at(0, 0) = Eigen::Vector3d(0, 0, 2);
  p.at(0, 1) = Eigen::Vector3d(0.25, 0, 2);
  Observations2D obs(1, 1, set, 30);
  for (int j = 0; j < 2; ++j) {
    const Eigen::Vector2d q = rig[0].Project(p.at(0, j));
    obs.Set(0, 0, j, q.x() + 10.03, q.y(), j == 0 ? 0.5 : 0.9);
  }
  const GeometricConsistencyResult paper = GeometricConsistency(rig, obs, FromPoints(p));
  EXPECT_EQ(paper.counts.used, 1);  // confidence 0.5 is not > 0.5
  EXPECT_EQ(paper.gc10, 0);

  const GeometricConsistencyOptions authors = GeometricConsistencyOptions::AuthorsCode();
  const GeometricConsistencyResult r = GeometricConsistency(rig, obs, FromPoints(p), authors);
  EXPECT_EQ(r.counts.used, 2);  // >= keeps 0.5
  EXPECT_DOUBLE_EQ(r.effective_thresholds_px[1], 10 * 200.0 / 199.0);
  EXPECT_EQ(r.gc10, 1);
  // linspace(0, 200, 200) restricted to [0, 30]: k = 0..29.
  ASSERT_EQ(r.curve_thresholds_px.size(), 30u);
  EXPECT_DOUBLE_EQ(r.curve_thresholds_px[1], 200.0 / 199.0);
}

TEST(GeometricConsistency, MissingReconstructionIsAFailureAndCounted) {
  PlacedErrors s;
  Reconstruction rec = FromPoints(s.points);
  rec.keypoints_in_world.at(0, 0) = Eigen::Vector3d::Constant(std::nan(""));
  rec.point_status[0] = PointStatus::kTooFewViews;
  rec.point_status[1] = PointStatus::kFailed;  // finite but failed: not a reconstruction
  s.obs.SetMissing(0, 1, 2);                    // a missing detection is excluded instead
  const GeometricConsistencyResult r = GeometricConsistency(s.rig, s.obs, rec);
  ExpectBalanced(r.counts);
  EXPECT_EQ(r.counts.considered, 6);
  EXPECT_EQ(r.counts.used, 5);
  EXPECT_EQ(r.counts.Excluded(PointReason::kMissingDetection), 1);
  EXPECT_EQ(r.counts.Failed(PointReason::kMissingReconstruction), 4);
  // Only keypoint 2 of camera 0 (12 px) is left as a real error.
  EXPECT_DOUBLE_EQ(r.At(30), 1.0 / 5);
  EXPECT_DOUBLE_EQ(r.gc10, 0);
  EXPECT_THAT(r.counts.ToString(), HasSubstr("missing_reconstruction 4"));
}

TEST(GeometricConsistency, InterpolatedPointsCount) {
  PlacedErrors s;
  Reconstruction rec = FromPoints(s.points);
  rec.point_status[0] = PointStatus::kInterpolated;
  const GeometricConsistencyResult r = GeometricConsistency(s.rig, s.obs, rec);
  EXPECT_EQ(r.counts.FailedTotal(), 0);
  EXPECT_DOUBLE_EQ(r.gc10, 3.0 / 6);
}

TEST(GeometricConsistency, PointBehindCameraIsAFailure) {
  PlacedErrors s;
  Reconstruction rec = FromPoints(s.points);
  // Mirrored through the camera centre: a pinhole still "projects" it to the
  // same pixel, so without the check it would look perfect.
  rec.keypoints_in_world.at(0, 0) = -s.points.at(0, 0);
  GeometricConsistencyOptions o;
  o.camera_indices = {0};
  const GeometricConsistencyResult r = GeometricConsistency(s.rig, s.obs, rec, o);
  EXPECT_EQ(r.counts.Failed(PointReason::kBehindCamera), 1);
  EXPECT_DOUBLE_EQ(r.At(1000), 2.0 / 3);
}

TEST(GeometricConsistency, NoiseFreeIsOneOnDistortedCamerasAndHandSubset) {
  const Rig rig = GeneralRig();
  const KeypointSet& set = KeypointSet::ArmHand28();
  const Points3D points = RandomPoints(5, set.size(), 11);
  const Observations2D obs = Project(rig, points, set);
  const GeometricConsistencyResult r = GeometricConsistency(rig, obs, FromPoints(points));
  EXPECT_EQ(r.status, MetricStatus::kOk);
  // Default subset: the 21 hand points only.
  EXPECT_EQ(set.hand_indices().size(), 21u);
  EXPECT_EQ(r.counts.considered, 5 * 3 * 21);
  EXPECT_EQ(r.counts.used, 5 * 3 * 21);
  EXPECT_EQ(r.gc5, 1);
  EXPECT_EQ(r.gc10, 1);
  EXPECT_EQ(r.curve.back(), 1);
  // Reprojection of exact points: errors at round-off level only.
  EXPECT_LT(r.sorted_errors_px.back(), 1e-6);

  GeometricConsistencyOptions all;
  all.keypoints.keypoint_subset = "all";
  EXPECT_EQ(GeometricConsistency(rig, obs, FromPoints(points), all).counts.used, 5 * 3 * 28);
  GeometricConsistencyOptions named;
  named.keypoints.keypoint_names = {"wrist", "index_tip"};
  EXPECT_EQ(GeometricConsistency(rig, obs, FromPoints(points), named).counts.used, 5 * 3 * 2);
}

TEST(GeometricConsistency, NoUsablePointsHasStatus) {
  PlacedErrors s({0.1, 0.2, 0.3});
  const GeometricConsistencyResult r = GeometricConsistency(s.rig, s.obs, FromPoints(s.points));
  EXPECT_EQ(r.status, MetricStatus::kNoUsablePoints);
  EXPECT_STREQ(MetricStatusName(r.status), "no_usable_points");
  EXPECT_EQ(r.counts.used, 0);
  EXPECT_EQ(r.counts.Excluded(PointReason::kLowConfidence), 6);
  EXPECT_TRUE(std::isnan(r.gc10));
  EXPECT_EQ(r.per_camera[0].status, MetricStatus::kNoUsablePoints);
}

TEST(GeometricConsistency, BadInputsNameTheProblem) {
  PlacedErrors s;
  GeometricConsistencyOptions o;
  o.confidence_threshold = 1.5;
  try {
    GeometricConsistency(s.rig, s.obs, FromPoints(s.points), o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("GeometricConsistencyOptions::confidence_threshold = 1.5"));
    EXPECT_THAT(e.what(), HasSubstr("Violated constraint"));
  }
  o = {};
  o.camera_indices = {2};
  try {
    GeometricConsistency(s.rig, s.obs, FromPoints(s.points), o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("camera index 2 is out of range"));
    EXPECT_THAT(e.what(), HasSubstr("c0, c1"));
  }
  o = {};
  o.keypoints.keypoint_names = {"k1", "k7"};
  try {
    GeometricConsistency(s.rig, s.obs, FromPoints(s.points), o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("'k7'"));
    EXPECT_THAT(e.what(), HasSubstr("k0, k1, k2"));
  }
  Points3D wrong(2, 3);
  EXPECT_THROW(GeometricConsistency(s.rig, s.obs, FromPoints(wrong)), Error);
  try {
    GeometricConsistency(s.rig, s.obs, FromPoints(wrong));
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("2 frames x 3 points"));
    EXPECT_THAT(e.what(), HasSubstr("1 frames x 3 keypoints"));
  }
  Reconstruction bad_status = FromPoints(s.points);
  bad_status.point_status.resize(2);
  try {
    GeometricConsistency(s.rig, s.obs, bad_status);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("point_status has 2 entries"));
  }
}

TEST(GeometricConsistencyOptions, ParsesFromConfigAndRejectsUnknownKeys) {
  ConfigNode node = ConfigNode::Map(SourceMark{"exp.yaml", 4, 1});
  node.Set("confidence_inclusive", ConfigNode::Scalar("true"), SourceMark{"exp.yaml", 5, 3});
  node.Set("curve_step_px", ConfigNode::Scalar("0.5"), SourceMark{"exp.yaml", 6, 3});
  GeometricConsistencyOptions o;
  GeometricConsistencyOptions::Fields().Apply(node, &o);
  EXPECT_TRUE(o.confidence_inclusive);
  EXPECT_EQ(o.curve_step_px, 0.5);
  node.Set("confidence_treshold", ConfigNode::Scalar("0.3"), SourceMark{"exp.yaml", 7, 3});
  try {
    GeometricConsistencyOptions::Fields().Apply(node, &o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("exp.yaml:7"));
    EXPECT_THAT(e.what(), HasSubstr("confidence_threshold"));
  }
}

// ---------------------------------------------------------------------------

TEST(HeldOutCameraConsistency, EvaluatesOnlyTheHeldOutCamera) {
  const Rig rig = GeneralRig();
  const KeypointSet set = Tiny(4);
  const Points3D points = RandomPoints(3, 4, 5);
  Observations2D obs = Project(rig, points, set);
  // Camera 1's detections are 4 px off; a fit without camera 1 reproduces
  // the exact points, which are then 4 px from camera 1's detections.
  for (int t = 0; t < 3; ++t)
    for (int j = 0; j < 4; ++j) obs.at(t, 1, j).u += 4;
  GeometricConsistencyOptions o;
  o.thresholds_px = {3, 5};
  o.camera_indices = {0};  // ignored
  const GeometricConsistencyResult r =
      HeldOutCameraConsistency(rig, obs, FromPoints(points), 1, o);
  EXPECT_EQ(r.counts.considered, 3 * 4);
  ASSERT_EQ(r.per_camera.size(), 1u);
  EXPECT_EQ(r.per_camera[0].camera, 1);
  EXPECT_EQ(r.values[0], 0);
  EXPECT_EQ(r.values[1], 1);
  try {
    HeldOutCameraConsistency(rig, obs, FromPoints(points), 3, o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("held-out camera index 3 is out of range"));
    EXPECT_THAT(e.what(), HasSubstr("left, right, front"));
  }
}

// ---------------------------------------------------------------------------

// A point on camera 0's optical axis at distance D and a detection at the
// projection of the point moved by `offset_m` along the camera's x/y axes.
struct AxisOffset {
  Rig rig;
  KeypointSet set = Tiny(1);
  Points3D points{1, 1};
  Observations2D obs;
  AxisOffset(double f, int width, int height, double distance_m,
             const Eigen::Vector2d& offset_m) {
    rig = Rig({Camera("c0", width, height, LensModel::FromName("PINHOLE"),
                      {f, f, (width - 1) / 2.0, (height - 1) / 2.0}, RigidTransform())});
    points.at(0, 0) = Eigen::Vector3d(0, 0, distance_m);
    obs = Observations2D(1, 1, set, 30);
    const Eigen::Vector2d q =
        rig[0].Project(Eigen::Vector3d(offset_m.x(), offset_m.y(), distance_m));
    obs.Set(0, 0, 0, q.x(), q.y(), 0.9);
  }
};

TEST(PixelDerivedMpjpe, FocalLengthModelMatchesDirectGeometry) {
  for (const Eigen::Vector2d& offset : {Eigen::Vector2d(0.001, 0), Eigen::Vector2d(0, 0.001),
                                       Eigen::Vector2d(0.001, 0.001)}) {
    AxisOffset s(1200, 1280, 1024, 1.7, offset);
    PixelMpjpeOptions o;
    o.angle_model = "focal_length";
    const PixelMpjpeResult r = PixelDerivedMpjpe(s.rig, s.obs, FromPoints(s.points), o);
    EXPECT_EQ(r.status, MetricStatus::kOk);
    // D tan(atan(delta / f)) = D delta / f = the lateral offset on the axis.
    EXPECT_NEAR(r.median_mm, 1000 * offset.norm(), 1e-9);
  }
}

TEST(PixelDerivedMpjpe, PaperModelIsFovOverResolution) {
  // 1 mm along the camera's x axis at D = 1.7 m, f = 1200 px, 1280 px wide.
  const double f = 1200, width = 1280, distance = 1.7;
  AxisOffset s(f, 1280, 1024, distance, {0.001, 0});
  const PixelMpjpeResult r = PixelDerivedMpjpe(s.rig, s.obs, FromPoints(s.points));
  // G.2: dtheta = delta * fov / W with fov = 2 atan(W / 2f); delta = f * 1 mm / D.
  const double delta_px = f * 0.001 / distance;
  const double dtheta = delta_px * 2 * std::atan(width / (2 * f)) / width;
  EXPECT_NEAR(r.median_mm, 1000 * distance * std::tan(dtheta), 1e-9);
  // Against geometry: the paper's angle per pixel is atan(a) / a times 1/f
  // (a = W / 2f), 0.919 here, so the 1 mm reads 0.919 mm.
  const double a = width / (2 * f);
  EXPECT_NEAR(r.median_mm, std::atan(a) / a, 1e-6);  // tan(x) ~ x at 5e-4 rad
  EXPECT_NEAR(r.median_mm, 0.919, 0.001);
  // A narrow field of view (a = 0.064) brings the two within 0.2%.
  AxisOffset narrow(5000, 640, 480, distance, {0.001, 0});
  EXPECT_NEAR(PixelDerivedMpjpe(narrow.rig, narrow.obs, FromPoints(narrow.points)).median_mm,
              1.0, 0.002);
}

TEST(PixelDerivedMpjpe, NoiseFreeIsZero) {
  const Rig rig = GeneralRig();
  const KeypointSet& set = KeypointSet::ArmHand28();
  const Points3D points = RandomPoints(4, set.size(), 3);
  const PixelMpjpeResult r =
      PixelDerivedMpjpe(rig, Project(rig, points, set), FromPoints(points));
  EXPECT_EQ(r.status, MetricStatus::kOk);
  EXPECT_EQ(r.cameras_used, 3);
  EXPECT_EQ(r.counts.used, 4 * 3 * 21);
  EXPECT_LT(r.median_mm, 1e-6);  // round-off of the distorted projections
}

TEST(PixelDerivedMpjpe, MedianOverCamerasAndExclusions) {
  // Three exact pinhole cameras; camera c's detection is 1, 2, 5 mm-equivalent off.
  std::vector<Camera> cams;
  for (int c = 0; c < 3; ++c)
    cams.emplace_back("c" + std::to_string(c), 640, 480, LensModel::FromName("PINHOLE"),
                      std::vector<double>{800, 800, 319.5, 239.5},
                      RigidTransform(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.1 * c, 0, 0)));
  const Rig rig(cams);
  const KeypointSet set = Tiny(2);
  Points3D points(1, 2);
  points.at(0, 0) = Eigen::Vector3d(-0.1, 0, 2);  // on camera 1's axis
  points.at(0, 1) = Eigen::Vector3d(std::nan(""), 0, 2);
  Observations2D obs(1, 3, set, 30);
  const double offsets_m[3] = {0.001, 0.002, 0.005};
  for (int c = 0; c < 3; ++c) {
    const Eigen::Vector3d moved = points.at(0, 0) + Eigen::Vector3d(offsets_m[c], 0, 0);
    const Eigen::Vector2d q = rig[c].Project(moved);
    obs.Set(0, c, 0, q.x(), q.y(), 0.9);
    obs.Set(0, c, 1, 100, 100, 0.9);
  }
  PixelMpjpeOptions o;
  o.angle_model = "focal_length";
  const PixelMpjpeResult r = PixelDerivedMpjpe(rig, obs, FromPoints(points), o);
  ExpectBalanced(r.counts);
  EXPECT_EQ(r.counts.Excluded(PointReason::kMissingReconstruction), 3);
  EXPECT_EQ(r.counts.used, 3);
  // Cameras 0 and 2 see the point 3 degrees off axis: D / z = 1.00125 there.
  EXPECT_NEAR(r.per_camera[1].mpjpe_mm, 2.0, 1e-9);  // camera 1: on its axis, exact
  EXPECT_NEAR(r.per_camera[0].mpjpe_mm, 1.0, 0.002);
  EXPECT_NEAR(r.per_camera[2].mpjpe_mm, 5.0, 0.01);
  EXPECT_DOUBLE_EQ(r.median_mm, r.per_camera[1].mpjpe_mm);

  // Low-confidence detections everywhere: no usable points, a status, no silent NaN.
  for (int c = 0; c < 3; ++c) obs.at(0, c, 0).confidence = 0.3;
  const PixelMpjpeResult none = PixelDerivedMpjpe(rig, obs, FromPoints(points), o);
  EXPECT_EQ(none.status, MetricStatus::kNoUsablePoints);
  EXPECT_EQ(none.cameras_used, 0);
  EXPECT_EQ(none.counts.Excluded(PointReason::kLowConfidence), 3);
  EXPECT_TRUE(std::isnan(none.median_mm));
  // Threshold 0 uses every non-missing detection.
  o.confidence_threshold = 0;
  EXPECT_EQ(PixelDerivedMpjpe(rig, obs, FromPoints(points), o).counts.used, 3);
  o.angle_model = "exact";
  try {
    PixelDerivedMpjpe(rig, obs, FromPoints(points), o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("PixelMpjpeOptions::angle_model = 'exact'"));
  }
}

// ---------------------------------------------------------------------------

TEST(Mpjpe, KnownOffsetsHandAndAll) {
  const KeypointSet& set = KeypointSet::ArmHand28();
  const Points3D truth = RandomPoints(3, set.size(), 7, 0.3);
  Reconstruction rec = FromPoints(truth);
  const std::vector<int>& hand = set.hand_indices();
  for (int t = 0; t < 3; ++t)
    for (int j = 0; j < set.size(); ++j) {
      const bool is_hand = std::find(hand.begin(), hand.end(), j) != hand.end();
      rec.keypoints_in_world.at(t, j) += Eigen::Vector3d(0, is_hand ? 0.002 : 0.005, 0);
    }
  const PositionErrorResult h = Mpjpe(set, rec, truth);
  EXPECT_EQ(h.counts.used, 3 * 21);
  EXPECT_NEAR(h.mean_mm, 2, 1e-9);
  EXPECT_NEAR(h.median_mm, 2, 1e-9);
  EXPECT_NEAR(h.rmse_mm, 2, 1e-9);
  const PositionErrorResult a = Mpjpe(set, rec, truth, "all");
  EXPECT_NEAR(a.mean_mm, (7 * 5 + 21 * 2) / 28.0, 1e-9);
  ASSERT_EQ(a.per_keypoint_mm.size(), 28u);
  EXPECT_NEAR(a.per_keypoint_mm[set.IndexOf("shoulder")], 5, 1e-9);

  Points3D partial = truth;
  partial.at(0, set.IndexOf("wrist")) = Eigen::Vector3d::Constant(std::nan(""));
  rec.point_status[1 * 28 + set.IndexOf("index_tip")] = PointStatus::kDegenerate;
  const PositionErrorResult p = Mpjpe(set, rec, partial);
  ExpectBalanced(p.counts);
  EXPECT_EQ(p.counts.Excluded(PointReason::kNoGroundTruth), 1);
  EXPECT_EQ(p.counts.Excluded(PointReason::kMissingReconstruction), 1);
  EXPECT_EQ(p.counts.used, 3 * 21 - 2);
}

TEST(ProcrustesMpjpe, RemovesAKnownSimilarityExactly) {
  const KeypointSet& set = KeypointSet::ArmHand28();
  const Points3D truth = RandomPoints(4, set.size(), 21);
  const double scale = 1.07;
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.3, -1, 0.2).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.05, -0.2, 0.3);
  Reconstruction rec = FromPoints(truth);
  for (int f = 0; f < 4; ++f)
    for (int j = 0; j < set.size(); ++j)
      rec.keypoints_in_world.at(f, j) = scale * R * truth.at(f, j) + t;
  const PositionErrorResult raw = Mpjpe(set, rec, truth);
  EXPECT_GT(raw.mean_mm, 50);
  const PositionErrorResult pa = ProcrustesMpjpe(set, rec, truth);
  EXPECT_EQ(pa.status, MetricStatus::kOk);
  EXPECT_EQ(pa.frames_aligned, 4);
  EXPECT_LT(pa.mean_mm, 1e-9);
  EXPECT_NEAR(pa.mean_alignment_scale, 1 / scale, 1e-12);

  // A non-rigid error survives alignment: one point moved 10 mm.
  rec.keypoints_in_world.at(0, set.IndexOf("index_tip")) += Eigen::Vector3d(0.01, 0, 0);
  EXPECT_GT(ProcrustesMpjpe(set, rec, truth).mean_mm, 0.1);
}

TEST(ProcrustesMpjpe, DegenerateFramesAreExcluded) {
  const KeypointSet set = Tiny(4);
  Points3D truth = RandomPoints(2, 4, 1);
  Reconstruction rec = FromPoints(truth);
  // Frame 0 keeps 2 usable points only; frame 1 has its points on a line.
  truth.at(0, 0) = truth.at(0, 1) = Eigen::Vector3d::Constant(std::nan(""));
  for (int j = 0; j < 4; ++j) {
    truth.at(1, j) = Eigen::Vector3d(0.1 * j, 0.05 * j, 2);
    rec.keypoints_in_world.at(1, j) = truth.at(1, j);
  }
  const PositionErrorResult r = ProcrustesMpjpe(set, rec, truth, "all");
  ExpectBalanced(r.counts);
  EXPECT_EQ(r.status, MetricStatus::kNoUsablePoints);
  EXPECT_EQ(r.counts.Excluded(PointReason::kNoGroundTruth), 2);
  EXPECT_EQ(r.counts.Excluded(PointReason::kDegenerate), 6);
  EXPECT_TRUE(std::isnan(r.mean_mm));
  EXPECT_TRUE(std::isnan(r.mean_alignment_scale));
}

TEST(Mpjpe, MismatchedGroundTruthIsAnError) {
  const KeypointSet set = Tiny(3);
  try {
    Mpjpe(set, FromPoints(Points3D(2, 3)), Points3D(3, 3));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("ground truth has 3 frames x 3"));
  }
  try {
    Mpjpe(set, FromPoints(Points3D(2, 3)), Points3D(2, 3), "fingers");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("'fingers'"));
    EXPECT_THAT(e.what(), HasSubstr("all, hand"));
  }
}

// ---------------------------------------------------------------------------

GroundTruth AnglesTruth(int frames) {
  GroundTruth gt;
  gt.joint_names = {"thumb_cmc_flexion", "thumb_mcp_flexion", "index_mcp_flexion",
                    "elbow_flexion"};
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int t = 0; t < frames; ++t)
    for (size_t q = 0; q < gt.joint_names.size(); ++q) gt.joint_angles.push_back(u(rng));
  return gt;
}

TEST(JointAngleRmse, KnownOffsetsPerPrefixGroup) {
  const int frames = 5;
  const GroundTruth gt = AnglesTruth(frames);
  Reconstruction rec;
  // Reordered names, plus one the ground truth does not have; elbow missing.
  rec.joint_names = {"index_mcp_flexion", "thumb_mcp_flexion", "thumb_cmc_flexion", "extra"};
  const double deg = kPi / 180;
  for (int t = 0; t < frames; ++t) {
    rec.joint_angles.push_back(gt.JointAngle(t, 2) - 3 * deg);
    rec.joint_angles.push_back(gt.JointAngle(t, 1) + 2 * deg);
    rec.joint_angles.push_back(gt.JointAngle(t, 0) + 2 * deg);
    rec.joint_angles.push_back(0);
  }
  const JointAngleResult r = JointAngleRmse(rec, gt);
  ExpectBalanced(r.counts);
  EXPECT_EQ(r.counts.used, 3 * frames);
  EXPECT_EQ(r.counts.Excluded(PointReason::kMissingReconstruction), frames);
  EXPECT_NEAR(r.rmse_deg, std::sqrt((2 * 4.0 + 9.0) / 3), 1e-9);
  EXPECT_EQ(r.unmatched_joints, std::vector<std::string>{"extra"});
  ASSERT_EQ(r.groups.size(), 3u);
  EXPECT_EQ(r.groups[0].name, "thumb");
  EXPECT_NEAR(r.groups[0].rmse_deg, 2, 1e-9);
  EXPECT_EQ(r.groups[1].name, "index");
  EXPECT_NEAR(r.groups[1].rmse_deg, 3, 1e-9);
  EXPECT_EQ(r.groups[2].name, "elbow");
  EXPECT_EQ(r.groups[2].status, MetricStatus::kNoUsablePoints);
  EXPECT_TRUE(std::isnan(r.groups[2].rmse_deg));

  // Explicit groups: a digit group by prefixes and one by an exact name.
  const JointAngleResult e = JointAngleRmse(
      rec, gt, {{"digits", {"thumb_", "index_"}, {}}, {"cmc", {}, {"thumb_cmc_flexion"}}});
  ASSERT_EQ(e.groups.size(), 2u);
  EXPECT_EQ(e.groups[0].joints.size(), 3u);
  EXPECT_NEAR(e.groups[0].rmse_deg, std::sqrt((2 * 4.0 + 9.0) / 3), 1e-9);
  EXPECT_NEAR(e.groups[1].rmse_deg, 2, 1e-9);
}

TEST(JointAngleRmse, WrapsAroundPi) {
  GroundTruth gt;
  gt.joint_names = {"forearm_rotation"};
  gt.joint_angles = {-179 * kPi / 180};
  Reconstruction rec;
  rec.joint_names = gt.joint_names;
  rec.joint_angles = {179 * kPi / 180};
  EXPECT_NEAR(JointAngleRmse(rec, gt).rmse_deg, 2, 1e-9);
}

TEST(JointAngleRmse, TriangulationOnlyHasNoUsableJointsAndBadShapesThrow) {
  const GroundTruth gt = AnglesTruth(2);
  const JointAngleResult r = JointAngleRmse(Reconstruction{}, gt);
  EXPECT_EQ(r.status, MetricStatus::kNoUsablePoints);
  EXPECT_EQ(r.counts.Excluded(PointReason::kMissingReconstruction), 8);
  Reconstruction bad;
  bad.joint_names = {"thumb_cmc_flexion", "elbow_flexion"};
  bad.joint_angles = {1, 2, 3};
  try {
    JointAngleRmse(bad, gt);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("3 joint angles for 2 joint names"));
  }
  bad.joint_angles = {1, 2, 3, 4, 5, 6};
  try {
    JointAngleRmse(bad, gt);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("3 frames of joint angles but the ground truth has 2"));
  }
}

// Ground truth with every coordinate kind; a hinge named like a pose
// coordinate (thumb_rx) and a slide named like a joint angle (forearm_shift)
// show that the selection follows the kinds, not the names.
GroundTruth KindsTruth(int frames) {
  GroundTruth gt;
  gt.joint_names = {"root_tx", "root_rx", "thumb_rx", "forearm_shift", "ball_rz", "elbow_flexion"};
  gt.joint_kinds = {CoordinateKind::kFreePosition, CoordinateKind::kFreeRotation,
                    CoordinateKind::kHinge,        CoordinateKind::kSlide,
                    CoordinateKind::kBallRotation, CoordinateKind::kHinge};
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int t = 0; t < frames; ++t)
    for (size_t q = 0; q < gt.joint_names.size(); ++q) gt.joint_angles.push_back(u(rng));
  return gt;
}

// The estimate: hinges off by 2 and 4 degrees, every other coordinate off by 1 (m or rad).
Reconstruction KindsEstimate(const GroundTruth& gt, int frames) {
  Reconstruction rec;
  rec.joint_names = gt.joint_names;
  rec.joint_kinds = gt.joint_kinds;
  const double deg = kPi / 180;
  for (int t = 0; t < frames; ++t)
    for (size_t q = 0; q < gt.joint_names.size(); ++q) {
      const double error = gt.joint_names[q] == "thumb_rx"        ? 2 * deg
                           : gt.joint_names[q] == "elbow_flexion" ? 4 * deg
                                                                  : 1.0;
      rec.joint_angles.push_back(gt.JointAngle(t, static_cast<int>(q)) + error);
    }
  return rec;
}

TEST(JointAngleRmse, KnownKindsSelectHingesOnly) {
  const int frames = 4;
  const GroundTruth gt = KindsTruth(frames);
  const Reconstruction rec = KindsEstimate(gt, frames);
  const JointAngleResult r = JointAngleRmse(rec, gt);
  ExpectBalanced(r.counts);
  // Candidates are the frames x 2 hinges; the others are not joint angles at all.
  EXPECT_EQ(r.counts.considered, 2 * frames);
  EXPECT_EQ(r.counts.used, 2 * frames);
  EXPECT_NEAR(r.rmse_deg, std::sqrt((4.0 + 16.0) / 2), 1e-9);
  EXPECT_EQ(r.excluded_coordinates,
            (std::vector<std::string>{"root_tx", "root_rx", "forearm_shift", "ball_rz"}));
  EXPECT_TRUE(r.unmatched_joints.empty());
  ASSERT_EQ(r.groups.size(), 2u);  // no "root", "forearm" or "ball" group
  EXPECT_EQ(r.groups[0].name, "thumb");
  EXPECT_NEAR(r.groups[0].rmse_deg, 2, 1e-9);
  EXPECT_EQ(r.groups[1].name, "elbow");
  EXPECT_NEAR(r.groups[1].rmse_deg, 4, 1e-9);
  EXPECT_EQ(r.selection,
            "joint angles: 2 of 6 coordinates, hinge by kind (from the ground truth); excluded 4: "
            "slide 1, free_position 1, free_rotation 1, ball_rotation 1");

  // The same kinds known only from the reconstruction give the same numbers.
  GroundTruth old_truth = gt;
  old_truth.joint_kinds.clear();
  const JointAngleResult from_estimate = JointAngleRmse(rec, old_truth);
  EXPECT_EQ(from_estimate.rmse_deg, r.rmse_deg);
  EXPECT_EQ(from_estimate.excluded_coordinates, r.excluded_coordinates);
  EXPECT_THAT(from_estimate.selection, HasSubstr("hinge by kind (from the reconstruction)"));
}

// Files written before kinds were stored: the name-suffix rule of
// core/kinematics.h (free and ball joints are <joint>_tx ... _rz).
TEST(JointAngleRmse, UnknownKindsFallBackToNameSuffixes) {
  const int frames = 3;
  GroundTruth gt = KindsTruth(frames);
  Reconstruction rec = KindsEstimate(gt, frames);
  gt.joint_kinds.clear();
  rec.joint_kinds.clear();
  const JointAngleResult r = JointAngleRmse(rec, gt);
  ExpectBalanced(r.counts);
  // The suffix rule cannot tell: thumb_rx is dropped, the slide kept.
  EXPECT_EQ(r.counts.used, 2 * frames);
  EXPECT_EQ(r.excluded_coordinates,
            (std::vector<std::string>{"root_tx", "root_rx", "thumb_rx", "ball_rz"}));
  EXPECT_NEAR(r.rmse_deg, std::sqrt((std::pow(180 / kPi, 2) + 16.0) / 2), 1e-9);
  EXPECT_EQ(r.selection,
            "joint angles: 2 of 6 coordinates, kinds unknown: by name suffix; excluded 4: named "
            "*_tx/_ty/_tz/_rx/_ry/_rz (free or ball joint pose) 4 (root_tx, root_rx, thumb_rx, "
            "ball_rz)");

  // The runner's case: an old file of the shipped model's layout (free root
  // + hinges) gives the same selection either way.
  GroundTruth shipped_like;
  shipped_like.joint_names = {"root_tx", "root_ty", "root_tz", "root_rx", "root_ry", "root_rz",
                              "shoulder_elevation", "elbow_flexion"};
  shipped_like.joint_angles.assign(shipped_like.joint_names.size(), 0.5);
  Reconstruction est;
  est.joint_names = shipped_like.joint_names;
  est.joint_angles.assign(est.joint_names.size(), 0.5 + kPi / 180);
  const JointAngleResult by_name = JointAngleRmse(est, shipped_like);
  shipped_like.joint_kinds.assign(6, CoordinateKind::kFreePosition);
  for (int k = 3; k < 6; ++k) shipped_like.joint_kinds[k] = CoordinateKind::kFreeRotation;
  shipped_like.joint_kinds.resize(8, CoordinateKind::kHinge);
  const JointAngleResult by_kind = JointAngleRmse(est, shipped_like);
  EXPECT_EQ(by_name.excluded_coordinates, by_kind.excluded_coordinates);
  EXPECT_EQ(by_name.rmse_deg, by_kind.rmse_deg);
  EXPECT_EQ(by_name.counts.used, 2);
  EXPECT_THAT(by_kind.selection, HasSubstr("excluded 6: free_position 3, free_rotation 3"));
}

TEST(JointAngleRmse, BadKindVectorsAreErrors) {
  const GroundTruth gt = KindsTruth(2);
  Reconstruction rec = KindsEstimate(gt, 2);
  rec.joint_kinds.pop_back();
  try {
    JointAngleRmse(rec, gt);
    FAIL() << "5 kinds for 6 names accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("the reconstruction has 5 joint kinds for 6 joint names"));
  }
  rec = KindsEstimate(gt, 2);
  rec.joint_kinds[3] = CoordinateKind::kHinge;
  try {
    JointAngleRmse(rec, gt);
    FAIL() << "conflicting kinds accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("coordinate 'forearm_shift' is slide in the ground truth but "
                                    "hinge in the reconstruction"));
  }
}

TEST(ScaleError, PercentPerGroup) {
  GroundTruth gt;
  gt.scale_group_names = {"humerus", "hand", "radius"};
  gt.scales = {1.0, 0.9, 1.1};
  Reconstruction rec;
  rec.scale_group_names = {"hand", "humerus"};
  rec.scales = {0.99, 1.1};
  const ScaleErrorResult r = ScaleError(rec, gt);
  ExpectBalanced(r.counts);
  ASSERT_EQ(r.error_percent.size(), 3u);
  EXPECT_NEAR(r.error_percent[0], 10, 1e-9);
  EXPECT_NEAR(r.error_percent[1], 10, 1e-9);
  EXPECT_TRUE(std::isnan(r.error_percent[2]));
  EXPECT_EQ(r.counts.Excluded(PointReason::kMissingReconstruction), 1);
  EXPECT_NEAR(r.mean_abs_error_percent, 10, 1e-9);
  rec.scales = {1};
  EXPECT_THROW(ScaleError(rec, gt), Error);
}

// ---------------------------------------------------------------------------

TEST(TemporalJitter, ConstantAccelerationGivesASquared) {
  const KeypointSet set = Tiny(2);
  const Eigen::Vector3d a(1, -2, 0.5), v0(0.3, 0.1, 0), p0(0, 0, 2);
  // Uneven timestamps: the divided difference is exact for a parabola anyway.
  const std::vector<double> times = {0, 0.03, 0.07, 0.1, 0.12, 0.17, 0.2, 0.26};
  Points3D points(static_cast<int>(times.size()), 2);
  for (size_t t = 0; t < times.size(); ++t) {
    const double s = times[t];
    points.at(static_cast<int>(t), 0) = p0 + v0 * s + 0.5 * a * s * s;
    points.at(static_cast<int>(t), 1) = p0;  // still: zero acceleration
  }
  JitterResult r = TemporalJitter(set, points, times, "all", {"k0"});
  EXPECT_EQ(r.status, MetricStatus::kOk);
  EXPECT_EQ(r.counts.used, 6);
  EXPECT_NEAR(r.mean_squared_acceleration_m2_s4, a.squaredNorm(), 1e-8);
  EXPECT_NEAR(TemporalJitter(set, points, times, "all").mean_squared_acceleration_m2_s4,
              a.squaredNorm() / 2, 1e-8);

  // A missing point removes the three triples it belongs to.
  points.at(4, 0) = Eigen::Vector3d::Constant(std::nan(""));
  r = TemporalJitter(set, points, times, "all", {"k0"});
  ExpectBalanced(r.counts);
  EXPECT_EQ(r.counts.Excluded(PointReason::kMissingReconstruction), 3);
  EXPECT_NEAR(r.mean_squared_acceleration_m2_s4, a.squaredNorm(), 1e-8);
}

TEST(TemporalJitter, TooShortAndBadTimestamps) {
  const KeypointSet set = Tiny(1);
  Points3D two(2, 1);
  two.at(0, 0) = two.at(1, 0) = Eigen::Vector3d(0, 0, 1);
  const JitterResult r = TemporalJitter(set, two, {0, 0.1});
  EXPECT_EQ(r.status, MetricStatus::kNoUsablePoints);
  EXPECT_TRUE(std::isnan(r.mean_squared_acceleration_m2_s4));
  try {
    TemporalJitter(set, Points3D(3, 1), {0, 0.1, 0.1});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("timestamps must increase; frame 2"));
  }
  EXPECT_THROW(TemporalJitter(set, Points3D(3, 1), {0, 0.1}), Error);
}

TEST(MetricsOptions, ExperimentBlockDerivesPerMetricOptions) {
  // The block of docs/architecture.md s.8.
  ConfigNode node = ConfigNode::Map(SourceMark{"exp.yaml", 20, 1});
  ConfigNode thresholds = ConfigNode::Sequence();
  thresholds.Append(ConfigNode::Scalar("5"));
  thresholds.Append(ConfigNode::Scalar("10"));
  node.Set("gc_thresholds_px", thresholds, SourceMark{"exp.yaml", 20, 11});
  node.Set("confidence_threshold", ConfigNode::Scalar("0.4"), SourceMark{"exp.yaml", 20, 40});
  node.Set("held_out_camera", ConfigNode::Scalar("true"), SourceMark{"exp.yaml", 20, 60});
  node.Set("keypoint_subset", ConfigNode::Scalar("all"), SourceMark{"exp.yaml", 20, 80});
  ConfigNode names = ConfigNode::Sequence();
  names.Append(ConfigNode::Scalar("wrist"));
  node.Set("keypoint_names", names, SourceMark{"exp.yaml", 21, 1});
  MetricsOptions m;
  MetricsOptions::Fields().Apply(node, &m);
  EXPECT_NO_THROW(m.Check());
  EXPECT_TRUE(m.held_out_camera);
  GeometricConsistencyOptions gc = m.Gc();
  EXPECT_EQ(gc.confidence_threshold, 0.4);
  EXPECT_FALSE(gc.confidence_inclusive);
  EXPECT_FALSE(gc.read_on_grid);
  EXPECT_EQ(gc.thresholds_px, (std::vector<double>{5, 10}));
  EXPECT_EQ(m.PixelMpjpe().confidence_threshold, 0.4);
  // The keypoint selection (one shared group of fields) reaches both metrics.
  EXPECT_EQ(gc.keypoints.keypoint_subset, "all");
  EXPECT_EQ(gc.keypoints.keypoint_names, (std::vector<std::string>{"wrist"}));
  EXPECT_EQ(m.PixelMpjpe().keypoints.keypoint_subset, "all");
  EXPECT_EQ(m.PixelMpjpe().keypoints.keypoint_names, (std::vector<std::string>{"wrist"}));

  m.gc_convention = "authors_code";
  gc = m.Gc();
  EXPECT_TRUE(gc.confidence_inclusive);
  EXPECT_TRUE(gc.read_on_grid);
  EXPECT_EQ(gc.curve_step_px, 200.0 / 199.0);
  EXPECT_EQ(gc.confidence_threshold, 0.4);
  EXPECT_TRUE(m.PixelMpjpe().confidence_inclusive);

  m.gc_convention = "authors";
  try {
    m.Check();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("MetricsOptions::gc_convention = 'authors'"));
    EXPECT_THAT(e.what(), HasSubstr("authors_code"));
  }
}

TEST(PointCounts, ToStringListsReasons) {
  PointCounts c;
  c.AddUsed();
  c.AddExcluded(PointReason::kLowConfidence);
  c.AddFailed(PointReason::kBehindCamera);
  EXPECT_EQ(c.ToString(),
            "used 2 of 3; excluded: low_confidence 1; failed: behind_camera 1");
  PointCounts d;
  d.Merge(c);
  d.Merge(c);
  EXPECT_EQ(d.considered, 6);
  EXPECT_EQ(d.Failed(PointReason::kBehindCamera), 2);
}

}  // namespace
}  // namespace hb
