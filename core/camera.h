#pragma once

// Cameras backed by mrcal's lens models (any model mrcal 2.2 knows: PINHOLE,
// STEREOGRAPHIC, OPENCV4/5/8/12, CAHVOR, CAHVORE, SPLINED_STEREOGRAPHIC_...).
//
// Conventions (docs/conventions.md): pixel (0,0) is the centre of the top-left
// pixel; the camera frame has x right, y down, z forward; extrinsics are
// cam_from_world as mrcal's rt (Rodrigues rotation r, then translation t:
// p_in_cam = R(r) p_in_world + t); metres.

#include <Eigen/Core>
#include <string>
#include <vector>

extern "C" {
#include <mrcal/mrcal.h>
}

namespace hb {

// A rigid transform a_from_b stored as mrcal's rt: p_in_a = R(r) p_in_b + t.
class RigidTransform {
 public:
  RigidTransform();  // identity
  // From Rodrigues vector r (radians) and translation t (metres).
  RigidTransform(const Eigen::Vector3d& r, const Eigen::Vector3d& t);
  static RigidTransform FromRotationMatrix(const Eigen::Matrix3d& R,
                                           const Eigen::Vector3d& t);

  const Eigen::Vector3d& r() const { return r_; }
  const Eigen::Vector3d& t() const { return t_; }
  const Eigen::Matrix3d& R() const { return R_; }
  // rt as 6 numbers [r, t] (mrcal's layout).
  std::vector<double> ToRt() const;

  Eigen::Vector3d operator*(const Eigen::Vector3d& p_in_b) const { return R_ * p_in_b + t_; }
  // this * other: (a_from_b) * (b_from_c) = a_from_c.
  RigidTransform operator*(const RigidTransform& other) const;
  RigidTransform Inverse() const;

 private:
  Eigen::Vector3d r_;
  Eigen::Vector3d t_;
  Eigen::Matrix3d R_;
};

// A lens model by mrcal name, with its parameter count. Unknown names and
// unconfigured splined models are errors listing the known names.
class LensModel {
 public:
  LensModel();  // LENSMODEL_PINHOLE
  // Accepts mrcal's names with or without the "LENSMODEL_" prefix, e.g.
  // "OPENCV8", "LENSMODEL_OPENCV8",
  // "LENSMODEL_SPLINED_STEREOGRAPHIC_order=3_Nx=16_Ny=12_fov_x_deg=100".
  static LensModel FromName(const std::string& name);
  // Full mrcal name, e.g. "LENSMODEL_OPENCV8".
  std::string Name() const;
  int NumParams() const;
  bool HasCore() const;
  bool HasGradients() const;
  bool CanProjectBehindCamera() const;
  // True for OPENCV4/5/8/12 (OpenCV's distortion models, OpenCV's ordering).
  bool IsOpenCv() const;
  bool IsPinhole() const;
  const mrcal_lensmodel_t& mrcal() const { return model_; }
  bool operator==(const LensModel& other) const { return Name() == other.Name(); }

  // Every unconfigured model name mrcal knows (for error messages and docs).
  static std::vector<std::string> KnownNames();

 private:
  mrcal_lensmodel_t model_;
};

// A calibrated camera: name, image size, lens model and intrinsics (mrcal's
// layout: fx, fy, cx, cy, then distortions), and cam_from_world.
class Camera {
 public:
  Camera() = default;
  // Validates everything; throws hb::Error naming the camera and the field:
  // positive image size, intrinsics count == lens model's, finite values,
  // positive focal lengths for models with a core.
  Camera(std::string name, int width, int height, LensModel lens,
         std::vector<double> intrinsics, RigidTransform cam_from_world);

  const std::string& name() const { return name_; }
  int width() const { return width_; }
  int height() const { return height_; }
  const LensModel& lens() const { return lens_; }
  const std::vector<double>& intrinsics() const { return intrinsics_; }
  const RigidTransform& cam_from_world() const { return cam_from_world_; }
  void set_cam_from_world(const RigidTransform& cam_from_world) {
    cam_from_world_ = cam_from_world;
  }
  // Camera centre in world, metres.
  Eigen::Vector3d CenterInWorld() const;

  // Projects a point in world to pixels. Optional gradients: d(pixel)/d(point
  // in world) (2x3) and d(pixel)/d(intrinsics) (2xN, N = NumParams). Points
  // behind a pinhole-like camera still project (mrcal's behaviour): check
  // InFront() where that matters.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_in_world,
                          Eigen::Matrix<double, 2, 3>* dpixel_dpoint = nullptr,
                          Eigen::MatrixXd* dpixel_dintrinsics = nullptr) const;
  // Same, from a point already in the camera frame; dpixel_dpoint is then
  // d(pixel)/d(p_in_cam).
  Eigen::Vector2d ProjectFromCamera(const Eigen::Vector3d& p_in_cam,
                                    Eigen::Matrix<double, 2, 3>* dpixel_dpoint = nullptr,
                                    Eigen::MatrixXd* dpixel_dintrinsics = nullptr) const;
  // Whether a world point is in front of the camera (z > 0 in the camera frame).
  bool InFront(const Eigen::Vector3d& p_in_world) const;
  // Whether a pixel lies on the imager: -0.5 <= u < width - 0.5, same for v.
  bool InImage(const Eigen::Vector2d& pixel) const;

  // Unit direction in the camera frame of the ray through a pixel. Pinhole
  // and OpenCV models: Newton's method on the distortion (reprojects to the
  // pixel within ~1e-12 px; mrcal_unproject where it does not converge);
  // other models: mrcal's iterative unprojection. Throws hb::Error when mrcal
  // cannot unproject (e.g. CAHVORE).
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel) const;
  // The same by mrcal_unproject for every model: the reference the Newton
  // path is tested and benchmarked against.
  Eigen::Vector3d UnprojectWithMrcal(const Eigen::Vector2d& pixel) const;
  // The same ray's direction in world (unit).
  Eigen::Vector3d UnprojectToWorld(const Eigen::Vector2d& pixel) const;

  // Horizontal and vertical field of view (radians) from the intrinsics core:
  // 2 atan(width / (2 fx)), the quantity the paper's G.2 MPJPE uses.
  Eigen::Vector2d FieldOfView() const;

 private:
  std::string name_;
  int width_ = 0;
  int height_ = 0;
  LensModel lens_;
  std::vector<double> intrinsics_;
  RigidTransform cam_from_world_;
};

// Ordered cameras of one calibrated rig.
class Rig {
 public:
  Rig() = default;
  explicit Rig(std::vector<Camera> cameras);  // names must be unique
  size_t size() const { return cameras_.size(); }
  bool empty() const { return cameras_.empty(); }
  const Camera& operator[](size_t i) const { return cameras_[i]; }
  Camera& operator[](size_t i) { return cameras_[i]; }
  const std::vector<Camera>& cameras() const { return cameras_; }
  // Index of a camera by name; throws listing the known names.
  size_t IndexOf(const std::string& name) const;
  std::vector<std::string> Names() const;
  // A rig without camera `index` (held-out-camera evaluation).
  Rig Without(size_t index) const;

 private:
  std::vector<Camera> cameras_;
};

}  // namespace hb
