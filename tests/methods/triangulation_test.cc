#include "methods/triangulation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <atomic>
#include <cstdio>
#include <random>

#include "core/error.h"
#include "tests/methods/ring_scene.h"

namespace hb {
namespace {

using testing::LookAtCamera;
using testing::RingRig;

// Views of a point seen by every camera of the rig, without noise.
std::vector<TriangulationView> ExactViews(const Rig& rig, const Eigen::Vector3d& p_in_world,
                                          std::vector<Eigen::Vector2d>* pixels = nullptr) {
  std::vector<TriangulationView> views;
  for (size_t c = 0; c < rig.size(); ++c) {
    const Eigen::Vector2d q = rig[c].Project(p_in_world);
    if (pixels) pixels->push_back(q);
    views.push_back({static_cast<int>(c), rig[c].Unproject(q), 1.0});
  }
  return views;
}

Eigen::Vector3d RandomPointNear(const Eigen::Vector3d& target, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  return target + Eigen::Vector3d(u(*rng), u(*rng), u(*rng));
}

// --- ConditionedRig ---------------------------------------------------------

TEST(ConditionedRig, CentresAndScalesTheCameraCentres) {
  const Rig rig = RingRig({3, -2, 1});
  const ConditionedRig conditioned(rig);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Camera& c : rig.cameras()) mean += c.CenterInWorld();
  mean /= rig.size();
  EXPECT_LT((conditioned.centre_in_world() - mean).norm(), 1e-12);
  double sum_sq = 0;
  for (const Camera& c : rig.cameras()) sum_sq += (c.CenterInWorld() - mean).squaredNorm();
  EXPECT_NEAR(conditioned.scale_m(), std::sqrt(sum_sq / rig.size()), 1e-12);
  // p_in_cam = scale * (R Y + t_conditioned) for Y = ToConditioned(p).
  const Eigen::Vector3d p(3.1, -2.05, 0.9);
  const Eigen::Vector3d y = conditioned.ToConditioned(p);
  EXPECT_LT((conditioned.ToWorld(y) - p).norm(), 1e-12);
  for (int c = 0; c < conditioned.size(); ++c) {
    const Eigen::Vector3d p_in_cam = rig[c].cam_from_world() * p;
    EXPECT_LT((conditioned.scale_m() * (conditioned.R(c) * y + conditioned.t_conditioned(c)) -
               p_in_cam).norm(), 1e-12);
  }
}

TEST(ConditionedRig, SinglePositionKeepsUnitScale) {
  const Rig one({LookAtCamera("a", {1, 2, 3}, {0, 0, 0}, false)});
  EXPECT_EQ(ConditionedRig(one).scale_m(), 1.0);
}

// --- TriangulatePoint ------------------------------------------------------

TEST(TriangulatePoint, ExactWithoutNoise) {
  const Eigen::Vector3d target(0, 0, 0);
  const Rig rig = RingRig(target);
  const ConditionedRig conditioned(rig);
  std::mt19937 rng(1);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d p = RandomPointNear(target, &rng);
    const TriangulationResult r = TriangulatePoint(conditioned, ExactViews(rig, p));
    ASSERT_EQ(r.status, PointStatus::kValid);
    EXPECT_EQ(r.num_views, 8);
    // 1e-9 m: mrcal's iterative unprojection of OPENCV8 is exact to ~1e-12 rad.
    EXPECT_LT((r.point_in_world - p).norm(), 1e-9) << "point " << i;
    EXPECT_GT(r.singular_values(2), 1e-3 * r.singular_values(0));
  }
}

TEST(TriangulatePoint, ExactWithTheWorldOriginFarAway) {
  // The same scene 1000+ m from the origin: conditioning keeps it exact
  // (an unnormalised DLT moves with the origin, docs/architecture.md s.10).
  const Eigen::Vector3d target(1000, -1200, 900);
  const Rig rig = RingRig(target);
  const ConditionedRig conditioned(rig);
  std::mt19937 rng(2);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d p = RandomPointNear(target, &rng);
    const TriangulationResult r = TriangulatePoint(conditioned, ExactViews(rig, p));
    ASSERT_EQ(r.status, PointStatus::kValid);
    // 1e-8 m: world coordinates of 1e3 m carry ~1e-13 m rounding per operation,
    // and camera centres come from -R^T t.
    EXPECT_LT((r.point_in_world - p).norm(), 1e-8) << "point " << i;
  }
}

TEST(TriangulatePoint, TwoViewsSuffice) {
  const Rig rig = RingRig({0, 0, 0});
  const ConditionedRig conditioned(rig);
  const Eigen::Vector3d p(0.05, -0.02, 0.1);
  std::vector<TriangulationView> views = ExactViews(rig, p);
  views = {views[1], views[4]};
  const TriangulationResult r = TriangulatePoint(conditioned, views);
  ASSERT_EQ(r.status, PointStatus::kValid);
  EXPECT_LT((r.point_in_world - p).norm(), 1e-9);
}

TEST(TriangulatePoint, SingleViewIsTooFewViews) {
  const Rig rig = RingRig({0, 0, 0});
  const ConditionedRig conditioned(rig);
  std::vector<TriangulationView> views = ExactViews(rig, {0, 0, 0});
  const TriangulationResult one = TriangulatePoint(conditioned, {views[0]});
  EXPECT_EQ(one.status, PointStatus::kTooFewViews);
  EXPECT_EQ(one.num_views, 1);
  EXPECT_TRUE(one.point_in_world.array().isNaN().all());
  EXPECT_EQ(TriangulatePoint(conditioned, {}).status, PointStatus::kTooFewViews);
  // A view with weight 0 is no view.
  views[3].weight = 0;
  EXPECT_EQ(TriangulatePoint(conditioned, {views[0], views[3]}).status,
            PointStatus::kTooFewViews);
  // Nor is one below the relative weight floor.
  views[3].weight = 1e-4;
  EXPECT_EQ(TriangulatePoint(conditioned, {views[0], views[3]}).status,
            PointStatus::kTooFewViews);
  // min_views = 3 needs three.
  DltThresholds three;
  three.min_views = 3;
  EXPECT_EQ(TriangulatePoint(conditioned, {views[0], views[1]}, three).status,
            PointStatus::kTooFewViews);
  EXPECT_EQ(TriangulatePoint(conditioned, {views[0], views[1], views[2]}, three).status,
            PointStatus::kValid);
}

// Two cameras side by side looking along +z, with a baseline of 0.1 m.
Rig StereoRig() {
  return Rig({LookAtCamera("left", {0, 0, 0}, {0, 10, 0}, false),
              LookAtCamera("right", {0.1, 0, 0}, {0.1, 10, 0}, false)});
}

TEST(TriangulatePoint, ParallelRaysAreDegenerate) {
  const Rig rig = StereoRig();
  const ConditionedRig conditioned(rig);
  // Both cameras see the principal point: exactly parallel rays (a point at infinity).
  const Eigen::Vector3d ray = rig[0].Unproject({1023.5, 767.5});
  TriangulationResult r = TriangulatePoint(conditioned, {{0, ray, 1}, {1, ray, 1}});
  EXPECT_EQ(r.status, PointStatus::kDegenerate);
  EXPECT_TRUE(r.point_in_world.array().isNaN().all());
  // A point 10 m away: the rays meet at 0.57 degrees < 1 degree.
  std::vector<TriangulationView> views = ExactViews(rig, {0.05, 10, 0});
  EXPECT_EQ(TriangulatePoint(conditioned, views).status, PointStatus::kDegenerate);
  // With a threshold below that angle it is triangulated exactly.
  DltThresholds loose;
  loose.min_ray_angle_rad = 0.005;
  r = TriangulatePoint(conditioned, views, loose);
  ASSERT_EQ(r.status, PointStatus::kValid);
  EXPECT_LT((r.point_in_world - Eigen::Vector3d(0.05, 10, 0)).norm(), 1e-6);  // 10 m depth, 0.1 m baseline
  // At 2 m the angle is 2.9 degrees: valid with the default threshold.
  views = ExactViews(rig, {0.05, 2, 0});
  EXPECT_EQ(TriangulatePoint(conditioned, views).status, PointStatus::kValid);
}

TEST(TriangulatePoint, CamerasFacingEachOtherOnOneLineAreDegenerate) {
  const Rig rig({LookAtCamera("a", {-1, 0, 0}, {0, 0, 0}, false),
                 LookAtCamera("b", {1, 0, 0}, {0, 0, 0}, true)});
  const ConditionedRig conditioned(rig);
  // The point on the line between them: anti-parallel rays, any depth fits.
  const std::vector<TriangulationView> views = ExactViews(rig, {0.2, 0, 0});
  EXPECT_EQ(TriangulatePoint(conditioned, views).status, PointStatus::kDegenerate);
}

TEST(TriangulatePoint, PointBehindACameraIsBehindCamera) {
  // Cameras 0 and 1 look at the point; camera 2 has it behind. mrcal projects
  // a point behind a pinhole camera onto the pixel of its mirror image, so
  // the three lines still meet at the point.
  const Eigen::Vector3d p(0, 0, 0);
  const Rig rig({LookAtCamera("a", {2, 0, 0}, p, false),
                 LookAtCamera("b", {0, 2, 0.3}, p, false),
                 LookAtCamera("c", {0, -1.5, 0}, {0, -5, 0}, false)});
  ASSERT_FALSE(rig[2].InFront(p));
  const ConditionedRig conditioned(rig);
  const std::vector<TriangulationView> views = ExactViews(rig, p);
  EXPECT_EQ(TriangulatePoint(conditioned, views).status, PointStatus::kBehindCamera);
  EXPECT_EQ(TriangulatePoint(conditioned, {views[0], views[1]}).status, PointStatus::kValid);
  // A view that does not count (tiny weight) does not make it behind.
  std::vector<TriangulationView> faint = views;
  faint[2].weight = 1e-6;
  EXPECT_EQ(TriangulatePoint(conditioned, faint).status, PointStatus::kValid);
}

TEST(TriangulatePoint, NoisyErrorWithinFirstOrderBound) {
  // 1 px Gaussian noise on every detection. The expected squared error of a
  // near-optimal estimator is trace((J^T J)^-1) sigma^2 with J the stacked
  // d(pixel)/d(point); the DLT in normalised coordinates is close to it.
  const Eigen::Vector3d target(0.3, -0.2, 1.0);
  const Rig rig = RingRig(target);
  const ConditionedRig conditioned(rig);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 1.0);
  double sum_sq_error = 0;
  double sum_expected = 0;
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d p = RandomPointNear(target, &rng);
    std::vector<TriangulationView> views;
    Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
    for (size_t c = 0; c < rig.size(); ++c) {
      Eigen::Matrix<double, 2, 3> J;
      const Eigen::Vector2d q = rig[c].Project(p, &J) + Eigen::Vector2d(noise(rng), noise(rng));
      information += J.transpose() * J;
      views.push_back({static_cast<int>(c), rig[c].Unproject(q), 1.0});
    }
    const TriangulationResult r = TriangulatePoint(conditioned, views);
    ASSERT_EQ(r.status, PointStatus::kValid);
    sum_sq_error += (r.point_in_world - p).squaredNorm();
    sum_expected += information.inverse().trace();
  }
  const double ratio = sum_sq_error / sum_expected;
  RecordProperty("error_ratio", std::to_string(ratio));
  // The mean of 400 chi^2(3)-like terms has a relative sd of ~4%: [0.8, 1.25]
  // leaves room for the DLT's small suboptimality and never fails by chance.
  EXPECT_GT(ratio, 0.8);
  EXPECT_LT(ratio, 1.25);
}

// TriangulatePoint solves the 4x4 normal equations A^T A by an eigensolver;
// the reference here stacks the same weighted, conditioned 2N x 4 rows (H&Z
// 2004, 12.2) and takes the SVD's smallest right singular vector. Noisy views
// with unequal weights, 2 to 8 cameras: the points agree within 1e-9 m and
// the singular values within 1e-6 of the largest.
TEST(TriangulatePoint, NormalEquationsAgreeWithTheSvdOfTheStackedRows) {
  const Eigen::Vector3d target(0.3, -0.2, 1.0);
  const Rig rig = RingRig(target);
  const ConditionedRig conditioned(rig);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0, 2.0);
  std::uniform_real_distribution<double> weight(0.2, 1.0);
  double max_point_m = 0;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d p = RandomPointNear(target, &rng);
    const int num_views = 2 + i % 7;
    std::vector<TriangulationView> views;
    for (int c = 0; c < num_views; ++c) {
      const Eigen::Vector2d q = rig[c].Project(p) + Eigen::Vector2d(noise(rng), noise(rng));
      views.push_back({c, rig[c].Unproject(q), weight(rng)});
    }
    Eigen::MatrixXd a(2 * num_views, 4);
    for (int k = 0; k < num_views; ++k) {
      const TriangulationView& v = views[k];
      const Eigen::Vector3d u1 = v.ray_in_cam.unitOrthogonal();
      const Eigen::Vector3d u2 = v.ray_in_cam.cross(u1);
      const Eigen::Matrix3d& R = conditioned.R(v.camera);
      const Eigen::Vector3d& t = conditioned.t_conditioned(v.camera);
      a.row(2 * k) << v.weight * (u1.transpose() * R), v.weight * u1.dot(t);
      a.row(2 * k + 1) << v.weight * (u2.transpose() * R), v.weight * u2.dot(t);
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
    const Eigen::Vector4d h = svd.matrixV().col(3);
    const Eigen::Vector3d reference = conditioned.ToWorld(h.head<3>() / h(3));
    const TriangulationResult r = TriangulatePoint(conditioned, views);
    ASSERT_EQ(r.status, PointStatus::kValid);
    const double d = (r.point_in_world - reference).norm();
    EXPECT_LT(d, 1e-9) << "views " << num_views;
    max_point_m = std::max(max_point_m, d);
    for (int k = 0; k < 4; ++k)
      EXPECT_NEAR(r.singular_values(k), svd.singularValues()(k), 1e-6 * svd.singularValues()(0));
  }
  RecordProperty("max_point_difference_m", std::to_string(max_point_m));
  std::printf("normal equations vs SVD: max point difference %.3g m\n", max_point_m);
}

TEST(TriangulatePoint, WeightsPullTowardTheHeavierViews) {
  const Rig rig = RingRig({0, 0, 0});
  const ConditionedRig conditioned(rig);
  const Eigen::Vector3d p(0.02, 0.03, -0.01);
  std::vector<Eigen::Vector2d> pixels;
  std::vector<TriangulationView> views = ExactViews(rig, p, &pixels);
  views[5].ray_in_cam = rig[5].Unproject(pixels[5] + Eigen::Vector2d(40, -30));
  views[5].weight = 1;
  const double err_full = (TriangulatePoint(conditioned, views).point_in_world - p).norm();
  views[5].weight = 0.2;
  const double err_low = (TriangulatePoint(conditioned, views).point_in_world - p).norm();
  EXPECT_GT(err_full, 1e-3);
  EXPECT_LT(err_low, 0.2 * err_full);
}

TEST(TriangulatePair, ExactAndStatusesLikeTheFullDlt) {
  const Rig rig = RingRig({0, 0, 0});
  const ConditionedRig conditioned(rig);
  const Eigen::Vector3d p(0.05, -0.02, 0.1);
  std::vector<Eigen::Vector2d> pixels;
  std::vector<TriangulationView> views = ExactViews(rig, p, &pixels);
  const TriangulationResult r = TriangulatePair(conditioned, views[0], views[3]);
  ASSERT_EQ(r.status, PointStatus::kValid);
  EXPECT_EQ(r.num_views, 2);
  EXPECT_LT((r.point_in_world - p).norm(), 1e-9);
  // With equal weights and a perturbed ray it is the midpoint of the common
  // perpendicular; the homogeneous DLT of the same pair lands close to it.
  views[3].ray_in_cam = rig[3].Unproject(pixels[3] + Eigen::Vector2d(3, -2));
  const TriangulationResult noisy = TriangulatePair(conditioned, views[0], views[3]);
  const TriangulationResult svd = TriangulatePoint(conditioned, {views[0], views[3]});
  ASSERT_EQ(noisy.status, PointStatus::kValid);
  EXPECT_GT((noisy.point_in_world - p).norm(), 1e-4);
  // 0.2 mm: two flavours of least squares on the same rows, 3 px apart.
  EXPECT_LT((noisy.point_in_world - svd.point_in_world).norm(), 2e-4);
  // Statuses.
  views[1].weight = 1e-4;
  EXPECT_EQ(TriangulatePair(conditioned, views[0], views[1]).status, PointStatus::kTooFewViews);
  const Rig stereo = StereoRig();
  const ConditionedRig cs(stereo);
  const Eigen::Vector3d ray = stereo[0].Unproject({1023.5, 767.5});
  EXPECT_EQ(TriangulatePair(cs, {0, ray, 1}, {1, ray, 1}).status, PointStatus::kDegenerate);
  const Eigen::Vector3d q(0, 0, 0);
  const Rig behind({LookAtCamera("a", {2, 0, 0}, q, false),
                    LookAtCamera("c", {0, -1.5, 0}, {0, -5, 0}, false)});
  const std::vector<TriangulationView> bv = ExactViews(behind, q);
  EXPECT_EQ(TriangulatePair(ConditionedRig(behind), bv[0], bv[1]).status,
            PointStatus::kBehindCamera);
}

// --- GeometricMedian ---------------------------------------------------------

TEST(GeometricMedian, CollinearOddCountIsTheMiddlePoint) {
  const std::vector<Eigen::Vector3d> pts = {{0, 0, 0}, {1, 0, 0}, {5, 0, 0}, {2.5, 0, 0},
                                            {100, 0, 0}};
  const GeometricMedianResult m = GeometricMedian(pts);
  EXPECT_TRUE(m.converged);
  EXPECT_LT((m.median - Eigen::Vector3d(2.5, 0, 0)).norm(), 1e-9);
}

TEST(GeometricMedian, SymmetricSetIsItsCentre) {
  const std::vector<Eigen::Vector3d> pts = {{1, 1, 0}, {-1, 1, 0}, {1, -1, 0}, {-1, -1, 0},
                                            {0, 0, 3}, {0, 0, -3}};
  const GeometricMedianResult m = GeometricMedian(pts);
  EXPECT_TRUE(m.converged);
  EXPECT_LT(m.median.norm(), 1e-9);
}

TEST(GeometricMedian, IterateOnADataPointStopsThere) {
  // A triangle with a 150-degree angle at the origin: the Fermat point is that
  // vertex. Plain Weiszfeld would divide by zero on it; Vardi-Zhang stops.
  const std::vector<Eigen::Vector3d> pts = {
      {0, 0, 0}, {1, 0, 0}, {std::cos(150 * M_PI / 180), std::sin(150 * M_PI / 180), 0}};
  const GeometricMedianResult m = GeometricMedian(pts);
  EXPECT_TRUE(m.converged);
  EXPECT_LT(m.median.norm(), 1e-8);
  // A point repeated more than half of the time is the median, reached exactly.
  const std::vector<Eigen::Vector3d> heavy = {{1, 2, 3}, {1, 2, 3}, {1, 2, 3}, {7, 0, 0},
                                              {0, 9, 0}};
  const GeometricMedianResult h = GeometricMedian(heavy);
  EXPECT_TRUE(h.converged);
  EXPECT_LT((h.median - Eigen::Vector3d(1, 2, 3)).norm(), 1e-9);
}

TEST(GeometricMedian, RobustToAFarOutlierUnlikeTheMean) {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 0.001);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 20; ++i) pts.push_back({n(rng), n(rng), n(rng)});
  pts.push_back({10, 10, 10});
  const GeometricMedianResult m = GeometricMedian(pts);
  EXPECT_LT(m.median.norm(), 0.003);
  // Against a brute-force check of optimality: no nearby point has a lower cost.
  auto cost = [&](const Eigen::Vector3d& y) {
    double s = 0;
    for (const auto& p : pts) s += (p - y).norm();
    return s;
  };
  for (int k = 0; k < 3; ++k)
    for (double step : {-1e-5, 1e-5}) {
      Eigen::Vector3d y = m.median;
      y[k] += step;
      EXPECT_GE(cost(y), cost(m.median) - 1e-12);
    }
}

TEST(GeometricMedian, WeightsAndEmptyInput) {
  const std::vector<Eigen::Vector3d> pts = {{0, 0, 0}, {1, 0, 0}};
  const GeometricMedianResult m = GeometricMedian(pts, {3, 1});
  EXPECT_LT(m.median.norm(), 1e-9);
  const GeometricMedianResult e = GeometricMedian({});
  EXPECT_FALSE(e.converged);
  EXPECT_TRUE(e.median.array().isNaN().all());
}

// --- RobustTriangulatePoint --------------------------------------------------

TEST(RobustTriangulatePoint, ExactWithoutNoiseAndFullWeights) {
  const Eigen::Vector3d target(0, 0, 0);
  const Rig rig = RingRig(target);
  const ConditionedRig conditioned(rig);
  const Eigen::Vector3d p(0.04, -0.07, 0.02);
  std::vector<TriangulationView> views = ExactViews(rig, p);
  for (size_t c = 0; c < views.size(); ++c) views[c].weight = 0.5 + 0.05 * c;
  const RobustTriangulationResult r = RobustTriangulatePoint(conditioned, views, {});
  ASSERT_EQ(r.final.status, PointStatus::kValid);
  EXPECT_LT((r.final.point_in_world - p).norm(), 1e-9);
  EXPECT_EQ(r.num_pairs, 28);
  EXPECT_EQ(r.num_valid_pairs, 28);
  EXPECT_TRUE(r.median_converged);
  double mean_confidence = 0;
  for (size_t c = 0; c < views.size(); ++c) {
    EXPECT_NEAR(r.camera_weights[c], 1.0, 1e-9);
    mean_confidence += views[c].weight / views.size();
  }
  EXPECT_NEAR(r.confidence, mean_confidence, 1e-9);
}

TEST(RobustTriangulatePoint, OneCameraIsOutlier) {
  const Rig rig = RingRig({0, 0, 0});
  const ConditionedRig conditioned(rig);
  const Eigen::Vector3d p(-0.03, 0.05, 0.08);
  std::vector<Eigen::Vector2d> pixels;
  std::vector<TriangulationView> views = ExactViews(rig, p, &pixels);
  views[3].ray_in_cam = rig[3].Unproject(pixels[3] + Eigen::Vector2d(60, 50));
  const RobustTriangulationResult r = RobustTriangulatePoint(conditioned, views, {});
  ASSERT_EQ(r.final.status, PointStatus::kValid);
  EXPECT_LT(r.camera_weights[3], 0.05);
  for (int c = 0; c < 8; ++c) {
    if (c == 3) continue;
    EXPECT_GT(r.camera_weights[c], 0.9) << "camera " << c;
  }
  // The outlier keeps a weight of ~exp(-100): the others alone fix the point.
  EXPECT_LT((r.final.point_in_world - p).norm(), 1e-6);
  // The confidence drops by about the outlier's share.
  EXPECT_NEAR(r.confidence, 7.0 / 8.0, 0.03);
  const double dlt_error = (TriangulatePoint(conditioned, views).point_in_world - p).norm();
  RecordProperty("robust_error_m", std::to_string((r.final.point_in_world - p).norm()));
  RecordProperty("dlt_error_m", std::to_string(dlt_error));
  RecordProperty("outlier_weight", std::to_string(r.camera_weights[3]));
  EXPECT_GT(dlt_error, 3e-3);
}

TEST(RobustTriangulatePoint, StatusesWithoutValidPairs) {
  const Rig stereo = StereoRig();
  const ConditionedRig conditioned(stereo);
  const Eigen::Vector3d ray = stereo[0].Unproject({1023.5, 767.5});
  EXPECT_EQ(RobustTriangulatePoint(conditioned, {{0, ray, 1}, {1, ray, 1}}, {}).final.status,
            PointStatus::kDegenerate);
  EXPECT_EQ(RobustTriangulatePoint(conditioned, {{0, ray, 1}}, {}).final.status,
            PointStatus::kTooFewViews);
  EXPECT_EQ(RobustTriangulatePoint(conditioned, {}, {}).final.status,
            PointStatus::kTooFewViews);
  // Only pairs with the point behind one of their cameras.
  const Eigen::Vector3d p(0, 0, 0);
  const Rig rig({LookAtCamera("a", {2, 0, 0}, p, false),
                 LookAtCamera("c", {0, -1.5, 0}, {0, -5, 0}, false)});
  const RobustTriangulationResult behind =
      RobustTriangulatePoint(ConditionedRig(rig), ExactViews(rig, p), {});
  EXPECT_EQ(behind.final.status, PointStatus::kBehindCamera);
  EXPECT_EQ(behind.confidence, 0);
  EXPECT_TRUE(behind.final.point_in_world.array().isNaN().all());
}

// --- Plumbing ------------------------------------------------------------------

TEST(ParallelForFrames, CoversEveryFrameOnceForAnyThreadCount) {
  for (int frames : {0, 1, 5, 101}) {
    for (int threads : {0, 1, 2, 3, 7, 200}) {
      std::vector<std::atomic<int>> hits(frames);
      ParallelForFrames(frames, threads, [&](int begin, int end) {
        for (int t = begin; t < end; ++t) ++hits[t];
      });
      for (int t = 0; t < frames; ++t)
        EXPECT_EQ(hits[t].load(), 1) << frames << " frames, " << threads << " threads";
    }
  }
}

TEST(ParallelForFrames, RethrowsAWorkersError) {
  EXPECT_THROW(ParallelForFrames(10, 4,
                                 [](int begin, int) {
                                   if (begin > 0) HB_THROW("frame ", begin, " failed");
                                 }),
               Error);
  EXPECT_GE(ResolveNumThreads(0), 1);
  EXPECT_EQ(ResolveNumThreads(3), 3);
}

TEST(StatusCounts, CountsEachStatus) {
  EXPECT_EQ(StatusCounts({PointStatus::kValid, PointStatus::kValid, PointStatus::kDegenerate}),
            "valid 2, too_few_views 0, degenerate 1, behind_camera 0 of 3 points");
}

}  // namespace
}  // namespace hb
