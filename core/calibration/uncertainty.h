#pragma once

// Projection uncertainty of a calibration, mrcal's method
// (docs/calibration.md "Projection uncertainty"): the noise of the observed
// corners, propagated through the solve to its parameters and from them to
// the projection of a point at a given distance along a pixel's ray.
//
// mrcal 2.2 computes this only in Python (mrcal.projection_uncertainty); its
// C API gives the Jacobian at the optimum (mrcal_optimizer_callback). The
// same quantities, as mrcal 2.2's model_analysis.py defines them:
//   - Var(b*) = s^2 inv(J*'J*) J*obs' J*obs inv(J*'J*), b* the packed
//     (unitless) state, J* mrcal's Jacobian in it, J*obs its rows of the board
//     observations (the rest is regularisation), s the observed pixel noise:
//     the standard deviation of the inlier corner residuals at the optimum;
//   - q(b) = project(intrinsics, T_cam_ref * mean_i(T_ref_frame_i(p_frame_i)))
//     with p_frame_i = T_frame_i_ref p_ref fixed: the camera's reference
//     frame is pinned to the mean of the board poses ("mean frames");
//   - Var(q) = dq/db* Var(b*) dq/db*', and the 1-sigma value reported is the
//     worst-direction standard deviation sqrt(largest eigenvalue of Var(q)).
// dq/db* has one block per board pose; each is (dq/dp_ref) M_i(p_ref) / Nframes
// with M_i, mrcal's gradient of T_ref_frame_i * p_frame_i by its rt, affine in
// p_ref. So for one camera dq/db* = h P with a fixed (Nstate x K) P and a
// per-point h of K = Nintrinsics + 6 + 12 entries: the camera's K x K matrix
// P' Var(b*) P is computed once and any pixel then costs a K x K product.
// Dense linear algebra on the state (Nstate ~ 1000 for 8 cameras x 100 board
// poses with OPENCV8: 8 MB, well under a second); problems with more than
// kMaxUncertaintyStates states are not evaluated (the report says so).

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "core/camera.h"

namespace hb {

constexpr int kMaxUncertaintyStates = 6000;  // dense: 288 MB, ~70 GFlop to factor

// One camera's uncertainty over its image at the working distance.
struct CameraUncertainty {
  double centre_px = std::numeric_limits<double>::quiet_NaN();  // 1-sigma at the image centre
  double worst_px = std::numeric_limits<double>::quiet_NaN();   // worst 1-sigma over the grid
  Eigen::Vector2d worst_pixel = Eigen::Vector2d::Zero();        // where
  int grid_x = 0;                // grid points along u: linspace(0, width - 1, grid_x)
  int grid_y = 0;                // along v: linspace(0, height - 1, grid_y)
  std::vector<double> grid_px;   // 1-sigma per grid point, row-major (row 0: v = 0)
};

// What one camera's uncertainty needs (filled by calibration_internal).
struct CameraUncertaintyModel {
  LensModel lens;
  std::vector<double> intrinsics;      // the solve's, mrcal's order
  bool has_extrinsics = false;         // false: the camera is mrcal's reference
  double rt_cam_ref[6] = {0, 0, 0, 0, 0, 0};
  Eigen::MatrixXd S;                   // K x K: P' Var(b*) P (s^2 included)
};

struct ProjectionUncertainty {
  std::string skipped;                 // why it was not computed; "" = computed
  double distance_m = 0;               // the working distance of `cameras`
  double observed_sigma_px = 0;        // s: std of the inlier residuals (mrcal's estimate)
  int num_states = 0;                  // size of mrcal's state vector
  std::vector<CameraUncertainty> cameras;
  std::vector<CameraUncertaintyModel> models;  // per camera (empty when skipped)

  bool computed() const { return skipped.empty() && !models.empty(); }
  // Var(q) (px^2) of camera `camera`'s projection of the point at
  // `distance_m` (metres, from the camera centre) along pixel q's ray.
  // Throws hb::Error when !computed() or the camera index is out of range.
  Eigen::Matrix2d Covariance(int camera, const Eigen::Vector2d& q, double distance_m) const;
  // sqrt of the larger eigenvalue of Covariance (mrcal's 'worstdirection-stdev').
  double WorstDirectionStdevPx(int camera, const Eigen::Vector2d& q, double distance_m) const;
};

// sqrt of the larger eigenvalue of a 2x2 covariance.
double WorstDirectionStdev(const Eigen::Matrix2d& covariance);

}  // namespace hb
