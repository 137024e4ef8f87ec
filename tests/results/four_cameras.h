#pragma once

// The rig shared by the detector statistics and detector metrics tests: four
// PINHOLE cameras (640x480, f = 500 px, principal point (320, 240)) 3 m from
// the origin on the x-z plane, each looking at it with y up.

#include <Eigen/Geometry>
#include <string>
#include <utility>
#include <vector>

#include "core/camera.h"

namespace hb {
namespace testing {

// A camera at `center` looking at `target`, the world's y axis roughly down
// in the image (along image y).
inline RigidTransform LookAtYUp(const Eigen::Vector3d& center, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - center).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d(0, 1, 0).cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  return RigidTransform::FromRotationMatrix(R, -R * center);
}

inline Rig FourCameras() {
  std::vector<Camera> cams;
  const Eigen::Vector3d centers[4] = {{0, 0, -3}, {3, 0, 0}, {0, 0, 3}, {-3, 0, 0}};
  for (int i = 0; i < 4; ++i)
    cams.emplace_back("c" + std::to_string(i), 640, 480, LensModel::FromName("PINHOLE"),
                      std::vector<double>{500, 500, 320, 240},
                      LookAtYUp(centers[i], Eigen::Vector3d::Zero()));
  return Rig(std::move(cams));
}

}  // namespace testing
}  // namespace hb
