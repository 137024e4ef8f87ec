#include "core/camera.h"

#include <Eigen/Geometry>
#include <cmath>
#include <set>

#include "core/error.h"

extern "C" {
#include <mrcal/poseutils.h>
}

namespace hb {

// ---------------------------------------------------------------------------
// RigidTransform
// ---------------------------------------------------------------------------

RigidTransform::RigidTransform()
    : r_(Eigen::Vector3d::Zero()), t_(Eigen::Vector3d::Zero()), R_(Eigen::Matrix3d::Identity()) {}

RigidTransform::RigidTransform(const Eigen::Vector3d& r, const Eigen::Vector3d& t)
    : r_(r), t_(t) {
  // mrcal's R_from_r writes row-major 3x3; Eigen's default is column-major.
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R;
  mrcal_R_from_r(R.data(), nullptr, r_.data());
  R_ = R;
}

RigidTransform RigidTransform::FromRotationMatrix(const Eigen::Matrix3d& R,
                                                  const Eigen::Vector3d& t) {
  // Eigen's angle-axis extraction, not mrcal_r_from_R: mrcal 2.2 returns
  // (near) identity for rotations within ~1e-6 rad of a half turn.
  const Eigen::AngleAxisd aa(R);
  return RigidTransform(aa.angle() * aa.axis(), t);
}

std::vector<double> RigidTransform::ToRt() const {
  return {r_[0], r_[1], r_[2], t_[0], t_[1], t_[2]};
}

RigidTransform RigidTransform::operator*(const RigidTransform& other) const {
  return FromRotationMatrix(R_ * other.R_, R_ * other.t_ + t_);
}

RigidTransform RigidTransform::Inverse() const {
  return RigidTransform(-r_, -(R_.transpose() * t_));
}

// ---------------------------------------------------------------------------
// LensModel
// ---------------------------------------------------------------------------

LensModel::LensModel() { model_.type = MRCAL_LENSMODEL_PINHOLE; }

std::vector<std::string> LensModel::KnownNames() {
  std::vector<std::string> names;
#define HB_LENSMODEL_NAME(s, n) names.push_back(#s);
  MRCAL_LENSMODEL_NOCONFIG_LIST(HB_LENSMODEL_NAME)
#undef HB_LENSMODEL_NAME
  names.push_back("LENSMODEL_CAHVORE_linearity=...");
  names.push_back("LENSMODEL_SPLINED_STEREOGRAPHIC_order=..._Nx=..._Ny=..._fov_x_deg=...");
  return names;
}

LensModel LensModel::FromName(const std::string& name) {
  std::string full = name;
  if (full.rfind("LENSMODEL_", 0) != 0) full = "LENSMODEL_" + full;
  LensModel m;
  if (!mrcal_lensmodel_from_name(&m.model_, full.c_str()) ||
      !mrcal_lensmodel_type_is_valid(m.model_.type)) {
    const mrcal_lensmodel_type_t type = mrcal_lensmodel_type_from_name(full.c_str());
    if (mrcal_lensmodel_type_is_valid(type))
      HB_THROW("lens model '", name,
               "' is missing its configuration or has a bad one; e.g. "
               "LENSMODEL_SPLINED_STEREOGRAPHIC_order=3_Nx=16_Ny=12_fov_x_deg=100, "
               "LENSMODEL_CAHVORE_linearity=0.00");
    std::vector<std::string> known;
    for (const std::string& k : KnownNames()) known.push_back(k.substr(10));
    // Compare without the prefix, so that LENSMODEL_OPENCV9 suggests OPENCV8.
    HB_THROW(UnknownNameMessage("lens model", full.substr(10), known));
  }
  return m;
}

std::string LensModel::Name() const {
  char buf[256];
  HB_CHECK(mrcal_lensmodel_name(buf, sizeof(buf), &model_));
  return buf;
}

int LensModel::NumParams() const { return mrcal_lensmodel_num_params(&model_); }
bool LensModel::HasCore() const { return mrcal_lensmodel_metadata(&model_).has_core; }
bool LensModel::HasGradients() const {
  return mrcal_lensmodel_metadata(&model_).has_gradients;
}
bool LensModel::CanProjectBehindCamera() const {
  return mrcal_lensmodel_metadata(&model_).can_project_behind_camera;
}
bool LensModel::IsOpenCv() const { return MRCAL_LENSMODEL_IS_OPENCV(model_.type); }
bool LensModel::IsPinhole() const { return model_.type == MRCAL_LENSMODEL_PINHOLE; }

// ---------------------------------------------------------------------------
// Camera
// ---------------------------------------------------------------------------

Camera::Camera(std::string name, int width, int height, LensModel lens,
               std::vector<double> intrinsics, RigidTransform cam_from_world)
    : name_(std::move(name)),
      width_(width),
      height_(height),
      lens_(lens),
      intrinsics_(std::move(intrinsics)),
      cam_from_world_(cam_from_world) {
  const std::string who = "camera '" + name_ + "'";
  if (name_.empty()) HB_THROW("camera: name must not be empty");
  if (width_ <= 0 || height_ <= 0)
    HB_THROW(who, ": image size ", width_, "x", height_,
             " is not allowed; width and height must be > 0");
  const int n = lens_.NumParams();
  if (static_cast<int>(intrinsics_.size()) != n)
    HB_THROW(who, ": lens model ", lens_.Name(), " needs ", n, " intrinsics, got ",
             intrinsics_.size());
  for (size_t i = 0; i < intrinsics_.size(); ++i)
    if (!std::isfinite(intrinsics_[i]))
      HB_THROW(who, ": intrinsics[", i, "] = ", intrinsics_[i], " is not finite");
  if (lens_.HasCore() && (intrinsics_[0] <= 0 || intrinsics_[1] <= 0))
    HB_THROW(who, ": focal lengths fx = ", intrinsics_[0], ", fy = ", intrinsics_[1],
             " must be > 0");
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(cam_from_world_.r()[i]) || !std::isfinite(cam_from_world_.t()[i]))
      HB_THROW(who, ": cam_from_world has a non-finite value");
}

Eigen::Vector3d Camera::CenterInWorld() const {
  return -(cam_from_world_.R().transpose() * cam_from_world_.t());
}

Eigen::Vector2d Camera::ProjectFromCamera(const Eigen::Vector3d& p_in_cam,
                                          Eigen::Matrix<double, 2, 3>* dpixel_dpoint,
                                          Eigen::MatrixXd* dpixel_dintrinsics) const {
  HB_CHECK(!intrinsics_.empty(), "camera not initialised");
  // mrcal 2.2 has no gradients for some models (CAHVORE): bad use, not a bug.
  if ((dpixel_dpoint || dpixel_dintrinsics) && !lens_.HasGradients())
    HB_THROW("camera '", name_, "': lens model ", lens_.Name(),
             " has no projection gradients in mrcal; project without them");
  mrcal_point2_t q;
  mrcal_point3_t dq_dp[2];
  const mrcal_point3_t p = {{p_in_cam[0], p_in_cam[1], p_in_cam[2]}};
  const int n = static_cast<int>(intrinsics_.size());
  // mrcal writes dq/dintrinsics densely as (2, N) row-major.
  std::vector<double> dq_di;
  if (dpixel_dintrinsics) dq_di.resize(2 * n);
  const bool ok = mrcal_project(&q, dpixel_dpoint ? dq_dp : nullptr,
                                dpixel_dintrinsics ? dq_di.data() : nullptr, &p, 1,
                                &lens_.mrcal(), intrinsics_.data());
  HB_CHECK(ok, "mrcal_project failed for ", lens_.Name());
  if (dpixel_dpoint) {
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 3; ++c) (*dpixel_dpoint)(r, c) = dq_dp[r].xyz[c];
  }
  if (dpixel_dintrinsics) {
    dpixel_dintrinsics->resize(2, n);
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < n; ++c) (*dpixel_dintrinsics)(r, c) = dq_di[r * n + c];
  }
  return {q.x, q.y};
}

Eigen::Vector2d Camera::Project(const Eigen::Vector3d& p_in_world,
                                Eigen::Matrix<double, 2, 3>* dpixel_dpoint,
                                Eigen::MatrixXd* dpixel_dintrinsics) const {
  const Eigen::Vector3d p_in_cam = cam_from_world_ * p_in_world;
  Eigen::Matrix<double, 2, 3> dq_dpcam;
  const Eigen::Vector2d q =
      ProjectFromCamera(p_in_cam, dpixel_dpoint ? &dq_dpcam : nullptr, dpixel_dintrinsics);
  // Chain rule through p_in_cam = R p_in_world + t.
  if (dpixel_dpoint) *dpixel_dpoint = dq_dpcam * cam_from_world_.R();
  return q;
}

bool Camera::InFront(const Eigen::Vector3d& p_in_world) const {
  return (cam_from_world_ * p_in_world)[2] > 0;
}

bool Camera::InImage(const Eigen::Vector2d& pixel) const {
  return pixel[0] >= -0.5 && pixel[0] < width_ - 0.5 && pixel[1] >= -0.5 &&
         pixel[1] < height_ - 0.5;
}

namespace {

// Unprojection for the pinhole and OpenCV lens models without mrcal's general
// solver: the normalised image point (x, y) with distort(x, y) = ((u - cx) /
// fx, (v - cy) / fy) by Newton's method on OpenCV's distortion (radial
// rational k1..k6, tangential p1 p2, thin prism s1..s4), started at the
// distorted point. It returns false, and the caller asks mrcal, when Newton
// does not reach the residual bound within its iterations or ends where the
// distortion folds over (det J <= 0: not the physical solution).
// docs/performance.md "Triangulation" gives the speed; tests/core/camera_test.cc
// checks it against mrcal_unproject.
bool UnprojectOpenCv(const std::vector<double>& in, double u, double v, Eigen::Vector3d* ray) {
  const size_t n = in.size();
  auto at = [&](size_t i) { return i < n ? in[i] : 0.0; };
  const double fx = in[0], fy = in[1], cx = in[2], cy = in[3];
  const double k1 = at(4), k2 = at(5), p1 = at(6), p2 = at(7), k3 = at(8);
  const double k4 = at(9), k5 = at(10), k6 = at(11);
  const double s1 = at(12), s2 = at(13), s3 = at(14), s4 = at(15);
  const double xd = (u - cx) / fx;
  const double yd = (v - cy) / fy;
  if (n == 4) {
    *ray = Eigen::Vector3d(xd, yd, 1);
    return true;
  }
  // Residual bound in normalised units: 1e-15 of the point's size (plus an
  // absolute floor), i.e. ~1e-12 px for a 2000 px focal length.
  const double bound = 1e-15 * (1 + std::abs(xd) + std::abs(yd));
  double x = xd, y = yd;
  constexpr int kMaxIterations = 30;
  for (int it = 0; it <= kMaxIterations; ++it) {
    const double r2 = x * x + y * y;
    const double a = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double b = 1 + r2 * (k4 + r2 * (k5 + r2 * k6));
    const double da = k1 + r2 * (2 * k2 + r2 * 3 * k3);
    const double db = k4 + r2 * (2 * k5 + r2 * 3 * k6);
    const double g = a / b;
    const double dg = (da * b - a * db) / (b * b);  // d g / d r2
    const double px = s1 + 2 * s2 * r2;              // d (thin prism x) / d r2
    const double py = s3 + 2 * s4 * r2;
    const double fxr = x * g + 2 * p1 * x * y + p2 * (r2 + 2 * x * x) + r2 * (s1 + s2 * r2) - xd;
    const double fyr = y * g + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y + r2 * (s3 + s4 * r2) - yd;
    const double j11 = g + 2 * x * x * dg + 2 * p1 * y + 6 * p2 * x + 2 * x * px;
    const double j12 = 2 * x * y * dg + 2 * p1 * x + 2 * p2 * y + 2 * y * px;
    const double j21 = 2 * x * y * dg + 2 * p1 * x + 2 * p2 * y + 2 * x * py;
    const double j22 = g + 2 * y * y * dg + 6 * p1 * y + 2 * p2 * x + 2 * y * py;
    const double det = j11 * j22 - j12 * j21;
    if (!(det > 0) || !std::isfinite(fxr) || !std::isfinite(fyr)) return false;
    if (std::abs(fxr) <= bound && std::abs(fyr) <= bound) {
      *ray = Eigen::Vector3d(x, y, 1);
      return true;
    }
    if (it == kMaxIterations) break;
    x -= (j22 * fxr - j12 * fyr) / det;
    y -= (j11 * fyr - j21 * fxr) / det;
  }
  return false;
}

}  // namespace

Eigen::Vector3d Camera::Unproject(const Eigen::Vector2d& pixel) const {
  Eigen::Vector3d fast;
  if ((lens_.IsOpenCv() || lens_.IsPinhole()) &&
      UnprojectOpenCv(intrinsics_, pixel[0], pixel[1], &fast))
    return fast.normalized();
  return UnprojectWithMrcal(pixel);
}

Eigen::Vector3d Camera::UnprojectWithMrcal(const Eigen::Vector2d& pixel) const {
  mrcal_point3_t v;
  const mrcal_point2_t q = {{pixel[0], pixel[1]}};
  if (!mrcal_unproject(&v, &q, 1, &lens_.mrcal(), intrinsics_.data()))
    HB_THROW("camera '", name_, "': mrcal cannot unproject with lens model ", lens_.Name());
  Eigen::Vector3d d(v.x, v.y, v.z);
  if (!d.allFinite() || d.norm() == 0)
    HB_THROW("camera '", name_, "': unprojection of pixel (", pixel[0], ", ", pixel[1],
             ") failed");
  return d.normalized();
}

Eigen::Vector3d Camera::UnprojectToWorld(const Eigen::Vector2d& pixel) const {
  return cam_from_world_.R().transpose() * Unproject(pixel);
}

Eigen::Vector2d Camera::FieldOfView() const {
  if (!lens_.HasCore())
    HB_THROW("camera '", name_, "': lens model ", lens_.Name(),
             " has no focal length, so it has no field of view");
  return {2 * std::atan(width_ / (2 * intrinsics_[0])),
          2 * std::atan(height_ / (2 * intrinsics_[1]))};
}

// ---------------------------------------------------------------------------
// Rig
// ---------------------------------------------------------------------------

Rig::Rig(std::vector<Camera> cameras) : cameras_(std::move(cameras)) {
  std::set<std::string> seen;
  for (const Camera& c : cameras_)
    if (!seen.insert(c.name()).second) HB_THROW("rig: camera name '", c.name(), "' appears twice");
}

size_t Rig::IndexOf(const std::string& name) const {
  for (size_t i = 0; i < cameras_.size(); ++i)
    if (cameras_[i].name() == name) return i;
  HB_THROW(UnknownNameMessage("camera", name, Names()));
}

std::vector<std::string> Rig::Names() const {
  std::vector<std::string> names;
  for (const Camera& c : cameras_) names.push_back(c.name());
  return names;
}

Rig Rig::Without(size_t index) const {
  HB_CHECK(index < cameras_.size());
  std::vector<Camera> kept;
  for (size_t i = 0; i < cameras_.size(); ++i)
    if (i != index) kept.push_back(cameras_[i]);
  return Rig(std::move(kept));
}

}  // namespace hb
