#include "core/camera.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <random>
#include <string>
#include <vector>

#include "core/angles.h"
#include "core/error.h"
#include "tests/testing.h"

extern "C" {
#include <mrcal/mrcal.h>
}

namespace hb {
namespace {

using ::testing::HasSubstr;


// Message of the hb::Error that `f` throws ("" when it does not throw).
using hb::testing::ErrorOf;

RigidTransform RandomPose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  return RigidTransform(Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.8,
                        Eigen::Vector3d(u(rng), u(rng), u(rng)));
}

// A random world point that is in front of `cam`, 1..4 m away, within about
// `half_angle` of the optical axis.
Eigen::Vector3d PointInView(const Camera& cam, std::mt19937_64& rng, double half_angle) {
  std::uniform_real_distribution<double> u(-1, 1), depth(1, 4);
  const double s = std::tan(half_angle);
  const Eigen::Vector3d p_in_cam = Eigen::Vector3d(u(rng) * s, u(rng) * s * 0.75, 1) * depth(rng);
  return cam.cam_from_world().Inverse() * p_in_cam;
}

const char* kSplined = "LENSMODEL_SPLINED_STEREOGRAPHIC_order=3_Nx=11_Ny=8_fov_x_deg=120";

// A plausible camera of each model whose gradients the tests check.
Camera MakeCamera(const std::string& lens_name, std::mt19937_64& rng) {
  const LensModel lens = LensModel::FromName(lens_name);
  std::vector<double> in = {1200, 1180, 1023.5 + 3, 767.5 - 2};
  std::uniform_real_distribution<double> u(-1, 1);
  if (lens_name == "OPENCV4") {
    in.insert(in.end(), {-0.21, 0.08, 0.001, -0.0007});
  } else if (lens_name == "OPENCV8") {
    in.insert(in.end(), {-0.21, 0.08, 0.001, -0.0007, -0.01, 0.05, 0.01, 0.002});
  } else if (lens_name == "CAHVOR") {
    in.insert(in.end(), {0.01, -0.02, 0.015, -0.006, 0.002});
  } else if (lens_name == kSplined) {
    in = {600, 600, 1023.5, 767.5};
    for (int i = 4; i < lens.NumParams(); ++i) in.push_back(0.02 * u(rng));
  }
  return Camera(lens_name, 2048, 1536, lens, in, RandomPose(rng));
}

const std::vector<std::string> kGradientModels = {"PINHOLE", "OPENCV4", "OPENCV8", "CAHVOR",
                                                  kSplined};

// ---------------------------------------------------------------------------
// Projection against OpenCV, gradients, unprojection
// ---------------------------------------------------------------------------

TEST(Camera, Opencv8MatchesCvProjectPoints) {
  std::mt19937_64 rng(11);
  const std::vector<double> in = {1450.3, 1432.9, 1021.7, 771.2, -0.31,  0.12,
                                  0.0012, -0.0009, -0.02,  0.04,  0.007, 0.0015};
  double max_diff = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Camera cam("c", 2048, 1536, LensModel::FromName("OPENCV8"), in, RandomPose(rng));
    std::vector<cv::Point3d> world;
    for (int i = 0; i < 100; ++i) {
      const Eigen::Vector3d p = PointInView(cam, rng, 0.6);
      world.emplace_back(p[0], p[1], p[2]);
    }
    const Eigen::Vector3d& r = cam.cam_from_world().r();
    const Eigen::Vector3d& t = cam.cam_from_world().t();
    const cv::Mat K = (cv::Mat_<double>(3, 3) << in[0], 0, in[2], 0, in[1], in[3], 0, 0, 1);
    const cv::Mat dist(std::vector<double>(in.begin() + 4, in.end()), true);
    std::vector<cv::Point2d> expected;
    cv::projectPoints(world, cv::Vec3d(r[0], r[1], r[2]), cv::Vec3d(t[0], t[1], t[2]), K, dist,
                      expected);
    for (size_t i = 0; i < world.size(); ++i) {
      const Eigen::Vector2d q = cam.Project({world[i].x, world[i].y, world[i].z});
      max_diff = std::max({max_diff, std::abs(q[0] - expected[i].x), std::abs(q[1] - expected[i].y)});
    }
  }
  // Two implementations of the same formula, pixel values ~1e3: rounding only.
  EXPECT_LT(max_diff, 1e-9);
  RecordProperty("max_diff_px", StrCat(max_diff));
}

TEST(Camera, GradientsMatchCentralDifferences) {
  std::mt19937_64 rng(5);
  double max_rel_p = 0, max_rel_i = 0;
  for (const std::string& model : kGradientModels) {
    SCOPED_TRACE(model);
    const Camera cam = MakeCamera(model, rng);
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector3d p = PointInView(cam, rng, 0.5);
      Eigen::Matrix<double, 2, 3> dq_dp;
      Eigen::MatrixXd dq_di;
      const Eigen::Vector2d q = cam.Project(p, &dq_dp, &dq_di);
      EXPECT_EQ(q, cam.Project(p));
      ASSERT_EQ(dq_di.rows(), 2);
      ASSERT_EQ(dq_di.cols(), cam.lens().NumParams());

      // d(pixel)/d(point): central differences, step 1e-6 m at 1-4 m.
      Eigen::Matrix<double, 2, 3> fd_p;
      const double h = 1e-6;
      for (int c = 0; c < 3; ++c) {
        Eigen::Vector3d a = p, b = p;
        a[c] += h;
        b[c] -= h;
        fd_p.col(c) = (cam.Project(a) - cam.Project(b)) / (2 * h);
      }
      // FD truncation + rounding on ~1e3 px/m entries.
      EXPECT_LT((dq_dp - fd_p).norm(), 1e-5 * std::max(1.0, dq_dp.norm()));
      EXPECT_NE(dq_dp, fd_p);  // the analytic path really is analytic

      // d(pixel)/d(intrinsics): relative steps per parameter.
      Eigen::MatrixXd fd_i(2, dq_di.cols());
      for (int c = 0; c < dq_di.cols(); ++c) {
        const double hi = 1e-6 * std::max(1.0, std::abs(cam.intrinsics()[c]));
        std::vector<double> a = cam.intrinsics(), b = cam.intrinsics();
        a[c] += hi;
        b[c] -= hi;
        const Camera ca("a", cam.width(), cam.height(), cam.lens(), a, cam.cam_from_world());
        const Camera cb("b", cam.width(), cam.height(), cam.lens(), b, cam.cam_from_world());
        fd_i.col(c) = (ca.Project(p) - cb.Project(p)) / (2 * hi);
      }
      // Loose: FD error on entries up to ~1e3 px per unit.
      EXPECT_LT((dq_di - fd_i).cwiseAbs().maxCoeff(), 1e-4 * std::max(1.0, dq_di.norm()));
      EXPECT_NE(dq_di, fd_i);
      max_rel_p = std::max(max_rel_p, (dq_dp - fd_p).norm() / std::max(1.0, dq_dp.norm()));
      max_rel_i = std::max(max_rel_i,
                           (dq_di - fd_i).cwiseAbs().maxCoeff() / std::max(1.0, dq_di.norm()));
    }
  }
  RecordProperty("max_rel_fd_error_point", StrCat(max_rel_p));
  RecordProperty("max_rel_fd_error_intrinsics", StrCat(max_rel_i));
}

TEST(Camera, ProjectUnprojectRoundTrip) {
  std::mt19937_64 rng(8);
  double max_ray_error = 0;
  for (const std::string& model : kGradientModels) {
    SCOPED_TRACE(model);
    const Camera cam = MakeCamera(model, rng);
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3d p = PointInView(cam, rng, 0.5);
      const Eigen::Vector2d q = cam.Project(p);
      const Eigen::Vector3d ray = cam.UnprojectToWorld(q);
      const Eigen::Vector3d expected = (p - cam.CenterInWorld()).normalized();
      EXPECT_NEAR(ray.norm(), 1, 1e-12);
      // mrcal unprojects iteratively for distorted models: 1e-9 rad.
      EXPECT_LT((ray - expected).norm(), 1e-9);
      max_ray_error = std::max(max_ray_error, (ray - expected).norm());
      // And back to the same pixel.
      EXPECT_LT((cam.ProjectFromCamera(cam.Unproject(q)) - q).norm(), 1e-6);
    }
  }
  RecordProperty("max_ray_error_rad", StrCat(max_ray_error));
}

// Camera::Unproject's own Newton solve for the pinhole and OpenCV models
// against mrcal_unproject, over a grid of pixels covering the whole imager
// (corners included, where the distortion is largest), for each OpenCV model
// with distortions of the size real calibrations have (the second OPENCV8 is
// the flir8-like preset's 6 mm lens, synthetic/rigs.cc; OPENCV12 adds thin
// prism terms).
TEST(Camera, OpenCvUnprojectionAgreesWithMrcal) {
  const std::vector<std::pair<std::string, std::vector<double>>> models = {
      {"PINHOLE", {}},
      {"OPENCV4", {-0.21, 0.08, 0.001, -0.0007}},
      {"OPENCV5", {-0.28, 0.11, -0.0004, 0.0012, 0.03}},
      {"OPENCV8", {-0.21, 0.08, 0.001, -0.0007, -0.01, 0.05, 0.01, 0.002}},
      {"OPENCV8", {-0.118, 0.092, 0.0004, -0.0003, -0.014, 0.012, -0.004, 0.0008}},
      {"OPENCV12", {-0.3, 0.1, 0.001, -0.001, 0.02, 0.02, 0.01, 0.003, 0.002, -0.001,
                    -0.0015, 0.0008}}};
  double max_reprojection_px = 0, max_angle_rad = 0;
  for (const auto& [name, distortions] : models) {
    SCOPED_TRACE(name);
    std::vector<double> in = {1180, 1175, 1027.1, 770.4};
    in.insert(in.end(), distortions.begin(), distortions.end());
    const LensModel lens = LensModel::FromName(name);
    const Camera cam(name, 2048, 1536, lens, in, RigidTransform());
    for (int iy = 0; iy <= 30; ++iy)
      for (int ix = 0; ix <= 40; ++ix) {
        const Eigen::Vector2d q(-0.5 + 2048.0 * ix / 40, -0.5 + 1536.0 * iy / 30);
        const Eigen::Vector3d ray = cam.Unproject(q);
        mrcal_point3_t v;
        const mrcal_point2_t mq = {{q[0], q[1]}};
        ASSERT_TRUE(mrcal_unproject(&v, &mq, 1, &lens.mrcal(), in.data()));
        const Eigen::Vector3d reference = Eigen::Vector3d(v.x, v.y, v.z).normalized();
        EXPECT_EQ(cam.UnprojectWithMrcal(q), reference);
        const double reprojection = (cam.ProjectFromCamera(ray) - q).norm();
        const double angle = std::atan2(ray.cross(reference).norm(), ray.dot(reference));
        EXPECT_LT(reprojection, 1e-9) << "pixel " << q.transpose();
        EXPECT_LT(angle, 1e-9) << "pixel " << q.transpose();
        max_reprojection_px = std::max(max_reprojection_px, reprojection);
        max_angle_rad = std::max(max_angle_rad, angle);
      }
  }
  RecordProperty("max_reprojection_px", StrCat(max_reprojection_px));
  RecordProperty("max_angle_to_mrcal_rad", StrCat(max_angle_rad));
  std::printf("fast unprojection: max reprojection %.3g px, max angle to mrcal %.3g rad\n",
              max_reprojection_px, max_angle_rad);
}

TEST(Camera, GradientsOfModelWithoutThemIsAnError) {
  const LensModel lens = LensModel::FromName("LENSMODEL_CAHVORE_linearity=0.00");
  ASSERT_FALSE(lens.HasGradients());
  std::vector<double> in(lens.NumParams(), 0.0);
  in[0] = in[1] = 500;
  in[2] = 319.5;
  in[3] = 239.5;
  const Camera cam("cahvore", 640, 480, lens, in, RigidTransform());
  EXPECT_TRUE(cam.Project({0.1, 0.1, 1}).allFinite());
  Eigen::Matrix<double, 2, 3> dq_dp;
  const std::string msg = ErrorOf([&] { cam.Project({0.1, 0.1, 1}, &dq_dp); });
  EXPECT_THAT(msg, HasSubstr("camera 'cahvore'"));
  EXPECT_THAT(msg, HasSubstr("no projection gradients"));
}

// ---------------------------------------------------------------------------
// Validation
// ---------------------------------------------------------------------------

TEST(LensModel, UnknownNameListsKnownOnes) {
  const std::string msg = ErrorOf([] { LensModel::FromName("OPENCV9"); });
  EXPECT_THAT(msg, HasSubstr("Unknown lens model 'OPENCV9'"));
  EXPECT_THAT(msg, HasSubstr("Did you mean"));
  for (const char* known : {"PINHOLE", "OPENCV4", "OPENCV8", "CAHVOR", "STEREOGRAPHIC"})
    EXPECT_THAT(msg, HasSubstr(known));
  EXPECT_THAT(ErrorOf([] { LensModel::FromName("LENSMODEL_OPENCV9"); }),
              HasSubstr("Unknown lens model 'OPENCV9'. Did you mean 'OPENCV"));
  EXPECT_THAT(ErrorOf([] { LensModel::FromName("LENSMODEL_SPLINED_STEREOGRAPHIC"); }),
              HasSubstr("missing its configuration"));
}

TEST(LensModel, NamesWithAndWithoutPrefix) {
  EXPECT_EQ(LensModel::FromName("OPENCV8").Name(), "LENSMODEL_OPENCV8");
  EXPECT_EQ(LensModel::FromName("LENSMODEL_OPENCV8"), LensModel::FromName("OPENCV8"));
  EXPECT_EQ(LensModel::FromName("OPENCV8").NumParams(), 12);
  EXPECT_EQ(LensModel::FromName(kSplined).NumParams(), 4 + 2 * 11 * 8);
  EXPECT_EQ(LensModel::FromName(kSplined).Name(), kSplined);
  EXPECT_TRUE(LensModel::FromName("OPENCV5").IsOpenCv());
  EXPECT_FALSE(LensModel::FromName("CAHVOR").IsOpenCv());
  EXPECT_TRUE(LensModel().IsPinhole());
}

TEST(Camera, InvalidFieldsNameCameraAndField) {
  const LensModel cv4 = LensModel::FromName("OPENCV4");
  const std::vector<double> good = {500, 500, 319.5, 239.5, 0, 0, 0, 0};
  const auto make = [&](int w, int h, std::vector<double> in) {
    return ErrorOf([&] { Camera("left", w, h, cv4, in, RigidTransform()); });
  };
  EXPECT_EQ(make(640, 480, good), "");

  std::string msg = make(640, 480, {500, 500, 319.5, 239.5, 0, 0, 0});
  EXPECT_THAT(msg, HasSubstr("camera 'left'"));
  EXPECT_THAT(msg, HasSubstr("needs 8 intrinsics, got 7"));

  std::vector<double> bad = good;
  bad[2] = std::numeric_limits<double>::quiet_NaN();
  msg = make(640, 480, bad);
  EXPECT_THAT(msg, HasSubstr("camera 'left'"));
  EXPECT_THAT(msg, HasSubstr("intrinsics[2]"));
  EXPECT_THAT(msg, HasSubstr("not finite"));
  bad = good;
  bad[5] = std::numeric_limits<double>::infinity();
  EXPECT_THAT(make(640, 480, bad), HasSubstr("intrinsics[5] = inf is not finite"));

  msg = make(0, 480, good);
  EXPECT_THAT(msg, HasSubstr("camera 'left'"));
  EXPECT_THAT(msg, HasSubstr("image size 0x480"));
  EXPECT_THAT(make(640, -1, good), HasSubstr("must be > 0"));

  bad = good;
  bad[1] = -500;
  msg = make(640, 480, bad);
  EXPECT_THAT(msg, HasSubstr("camera 'left'"));
  EXPECT_THAT(msg, HasSubstr("focal lengths"));
  bad[1] = 0;
  EXPECT_THAT(make(640, 480, bad), HasSubstr("must be > 0"));

  msg = ErrorOf([&] {
    Camera("left", 640, 480, cv4, good,
           RigidTransform(Eigen::Vector3d::Zero(),
                          Eigen::Vector3d(0, std::numeric_limits<double>::quiet_NaN(), 0)));
  });
  EXPECT_THAT(msg, HasSubstr("cam_from_world has a non-finite value"));
  EXPECT_THAT(ErrorOf([&] { Camera("", 640, 480, cv4, good, RigidTransform()); }),
              HasSubstr("name must not be empty"));
}

// ---------------------------------------------------------------------------
// Transforms, rigs, field of view
// ---------------------------------------------------------------------------

TEST(RigidTransform, ComposeAndInverse) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int k = 0; k < 20; ++k) {
    const RigidTransform a_from_b = RandomPose(rng), b_from_c = RandomPose(rng);
    const Eigen::Vector3d p_in_c(u(rng), u(rng), u(rng));
    const RigidTransform a_from_c = a_from_b * b_from_c;
    EXPECT_LT((a_from_c * p_in_c - a_from_b * (b_from_c * p_in_c)).norm(), 1e-12);
    EXPECT_LT((a_from_b.Inverse() * (a_from_b * p_in_c) - p_in_c).norm(), 1e-12);
    const RigidTransform identity = a_from_b * a_from_b.Inverse();
    EXPECT_LT(identity.r().norm(), 1e-12);
    EXPECT_LT(identity.t().norm(), 1e-12);
    EXPECT_LT((a_from_b.R() * a_from_b.R().transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-14);
    // Rotation matrix <-> Rodrigues.
    const RigidTransform again = RigidTransform::FromRotationMatrix(a_from_b.R(), a_from_b.t());
    EXPECT_LT((again.r() - a_from_b.r()).norm(), 1e-12);
    const std::vector<double> rt = a_from_b.ToRt();
    EXPECT_EQ(rt[0], a_from_b.r()[0]);
    EXPECT_EQ(rt[5], a_from_b.t()[2]);
  }
  // Rodrigues: 90 degrees about z maps x to y.
  const RigidTransform rz(Eigen::Vector3d(0, 0, kPi / 2), Eigen::Vector3d(1, 2, 3));
  EXPECT_LT((rz * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(1, 3, 3)).norm(), 1e-15);
}

Camera Pinhole(const std::string& name, const Eigen::Vector3d& center_in_world) {
  // Axes aligned with the world: cam_from_world = (I, -center).
  return Camera(name, 640, 480, LensModel(), {500, 500, 319.5, 239.5},
                RigidTransform(Eigen::Vector3d::Zero(), -center_in_world));
}

TEST(Rig, WithoutAndIndexOf) {
  const Rig rig({Pinhole("a", {0, 0, 0}), Pinhole("b", {1, 0, 0}), Pinhole("c", {2, 0, 0})});
  EXPECT_EQ(rig.size(), 3u);
  EXPECT_EQ(rig.IndexOf("b"), 1u);
  EXPECT_EQ(rig.Names(), (std::vector<std::string>{"a", "b", "c"}));
  const Rig without_b = rig.Without(1);
  EXPECT_EQ(without_b.Names(), (std::vector<std::string>{"a", "c"}));
  EXPECT_EQ(without_b.IndexOf("c"), 1u);
  EXPECT_EQ(without_b[1].CenterInWorld(), Eigen::Vector3d(2, 0, 0));
  const std::string msg = ErrorOf([&] { without_b.IndexOf("b"); });
  EXPECT_THAT(msg, HasSubstr("Unknown camera 'b'"));
  EXPECT_THAT(msg, HasSubstr("Known: a, c"));
  EXPECT_THAT(ErrorOf([] { Rig({Pinhole("a", {0, 0, 0}), Pinhole("a", {1, 0, 0})}); }),
              HasSubstr("camera name 'a' appears twice"));
}

TEST(Camera, FieldOfView) {
  // fx = width / 2 gives 90 degrees horizontally.
  const Camera cam("c", 1000, 500, LensModel(), {500, 250, 499.5, 249.5}, RigidTransform());
  EXPECT_NEAR(cam.FieldOfView()[0], kPi / 2, 1e-15);
  EXPECT_NEAR(cam.FieldOfView()[1], kPi / 2, 1e-15);
  const Camera tele("t", 1000, 500, LensModel(), {5000, 5000, 499.5, 249.5}, RigidTransform());
  EXPECT_NEAR(tele.FieldOfView()[0], 2 * std::atan(0.1), 1e-15);
  EXPECT_NEAR(tele.FieldOfView()[1], 2 * std::atan(0.05), 1e-15);
}

// ---------------------------------------------------------------------------
// Conventions (docs/conventions.md)
// ---------------------------------------------------------------------------

TEST(Conventions, PixelCentre) {
  // cx = (w-1)/2: the optical axis hits the centre of the image, which for an
  // even width lies between the two middle pixels.
  const Camera cam("c", 640, 480, LensModel(), {500, 500, 319.5, 239.5}, RigidTransform());
  EXPECT_LT((cam.Project({0, 0, 2}) - Eigen::Vector2d(319.5, 239.5)).norm(), 1e-12);
  // (0,0) is the centre of the top-left pixel, whose area spans -0.5..0.5.
  EXPECT_TRUE(cam.InImage({0, 0}));
  EXPECT_TRUE(cam.InImage({-0.5, -0.5}));
  EXPECT_FALSE(cam.InImage({-0.5001, 0}));
  EXPECT_FALSE(cam.InImage({0, -0.5001}));
  EXPECT_TRUE(cam.InImage({639.49, 479.49}));
  EXPECT_FALSE(cam.InImage({639.5, 0}));
  EXPECT_FALSE(cam.InImage({0, 479.5}));
  // The ray through pixel (0,0) passes through the top-left pixel's centre.
  const Eigen::Vector3d d = cam.Unproject({0, 0});
  EXPECT_NEAR(d[0] / d[2], -319.5 / 500, 1e-12);
  EXPECT_NEAR(d[1] / d[2], -239.5 / 500, 1e-12);
}

TEST(Conventions, CameraAxesRightDownForward) {
  const Camera cam("c", 640, 480, LensModel(), {500, 500, 319.5, 239.5}, RigidTransform());
  const Eigen::Vector2d centre(319.5, 239.5);
  const Eigen::Vector2d right = cam.Project({0.1, 0, 1});
  const Eigen::Vector2d down = cam.Project({0, 0.1, 1});
  EXPECT_GT(right[0], centre[0]);  // +x: right of cx
  EXPECT_NEAR(right[1], centre[1], 1e-12);
  EXPECT_GT(down[1], centre[1]);  // +y: below cy
  EXPECT_NEAR(down[0], centre[0], 1e-12);
  EXPECT_NEAR(right[0] - centre[0], 50, 1e-12);  // fx * x / z
  EXPECT_TRUE(cam.InFront({0, 0, 1}));           // z > 0: in front
  EXPECT_FALSE(cam.InFront({0, 0, -1}));
}

TEST(Conventions, CamFromWorldMeaning) {
  std::mt19937_64 rng(21);
  const Camera cam("c", 640, 480, LensModel(), {500, 500, 319.5, 239.5}, RandomPose(rng));
  const RigidTransform& cam_from_world = cam.cam_from_world();
  // Camera centre in world = -R^T t, and it maps to the camera origin.
  const Eigen::Vector3d centre = -cam_from_world.R().transpose() * cam_from_world.t();
  EXPECT_LT((cam.CenterInWorld() - centre).norm(), 1e-15);
  EXPECT_LT((cam_from_world * centre).norm(), 1e-14);
  // The centre plus the forward axis (third row of R, in world) projects to
  // the principal point.
  const Eigen::Vector3d forward = cam_from_world.R().row(2).transpose();
  EXPECT_LT((cam.Project(centre + 3 * forward) - Eigen::Vector2d(319.5, 239.5)).norm(), 1e-9);
}

TEST(Conventions, UnitsAreMetres) {
  // Translation is in metres: a camera 2 m behind the origin along its axis
  // sees a point 1 m beyond the origin at depth 3 (m), i.e. fx * 0.3 / 3 px
  // off-centre for a 0.3 m lateral offset.
  const Camera back("b", 640, 480, LensModel(), {500, 500, 319.5, 239.5},
                    RigidTransform(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 2)));
  EXPECT_EQ(back.CenterInWorld(), Eigen::Vector3d(0, 0, -2));
  EXPECT_NEAR(back.Project({0.3, 0, 1})[0] - 319.5, 500 * 0.3 / 3, 1e-12);
}

}  // namespace
}  // namespace hb
