#include "synthetic/lens_rays.h"

#include <algorithm>
#include <cmath>

#include "core/angles.h"
#include "core/error.h"

namespace hb {

LensRays::LensRays(const Camera& camera, double step_px, double x_lo, double x_hi,
                   double y_lo, double y_hi)
    : x_lo_(x_lo), y_lo_(y_lo), step_(step_px) {
  if (!(step_px > 0)) HB_THROW("LensRays: step_px = ", step_px, "; it must be > 0");
  nx_ = static_cast<int>(std::ceil((x_hi - x_lo) / step_px)) + 1;
  ny_ = static_cast<int>(std::ceil((y_hi - y_lo) / step_px)) + 1;
  nx_ = std::max(nx_, 2);
  ny_ = std::max(ny_, 2);
  std::vector<mrcal_point2_t> q(static_cast<size_t>(nx_) * ny_);
  for (int j = 0; j < ny_; ++j)
    for (int i = 0; i < nx_; ++i) {
      q[static_cast<size_t>(j) * nx_ + i].x = x_lo + i * step_px;
      q[static_cast<size_t>(j) * nx_ + i].y = y_lo + j * step_px;
    }
  std::vector<mrcal_point3_t> v(q.size());
  if (!mrcal_unproject(v.data(), q.data(), static_cast<int>(q.size()), &camera.lens().mrcal(),
                       camera.intrinsics().data()))
    HB_THROW("Camera '", camera.name(), "': mrcal cannot unproject lens model ",
             camera.lens().Name(), "; rendering needs unprojection");
  nodes_.resize(v.size());
  double min_z = 1;
  for (size_t n = 0; n < v.size(); ++n) {
    const Eigen::Vector3d r(v[n].x, v[n].y, v[n].z);
    nodes_[n] = r.allFinite() && r.norm() > 0 ? Eigen::Vector3d(r.normalized())
                                              : Eigen::Vector3d::Constant(NAN);
    if (nodes_[n].allFinite()) min_z = std::min(min_z, nodes_[n].z());
  }
  // Within 70 deg of the axis, interpolate points on the z = 1 plane: exact
  // for a pinhole (pixels are affine in them) and smoother for mild lenses;
  // wider lenses interpolate unit vectors, which stay bounded.
  if (min_z > std::cos(DegToRad(70)))
    for (Eigen::Vector3d& r : nodes_)
      if (r.allFinite()) r /= r.z();
}

LensRays::LensRays(const Camera& camera, double step_px)
    : LensRays(camera, step_px, -0.5 - step_px, camera.width() - 0.5 + step_px,
               -0.5 - step_px, camera.height() - 0.5 + step_px) {}

Eigen::Vector3d LensRays::Ray(double u, double v) const {
  const double gx = (u - x_lo_) / step_, gy = (v - y_lo_) / step_;
  const int i = std::clamp(static_cast<int>(std::floor(gx)), 0, nx_ - 2);
  const int j = std::clamp(static_cast<int>(std::floor(gy)), 0, ny_ - 2);
  const double a = gx - i, b = gy - j;
  const size_t n = static_cast<size_t>(j) * nx_ + i;
  return (1 - b) * ((1 - a) * nodes_[n] + a * nodes_[n + 1]) +
         b * ((1 - a) * nodes_[n + nx_] + a * nodes_[n + nx_ + 1]);
}

}  // namespace hb
