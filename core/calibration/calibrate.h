#pragma once

// Multi-camera calibration from board observations (docs/calibration.md):
// seeding (per-camera intrinsics with cv::calibrateCamera, board poses with
// cv::solvePnP, camera-to-camera poses over a maximum spanning tree of the
// camera graph weighted by co-visible frames), then one joint solve of every
// intrinsic, extrinsic and board pose (and optionally the board's warp) with
// mrcal_optimize, whose outlier rejection marks bad corners.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration/board.h"
#include "core/calibration/uncertainty.h"
#include "core/camera.h"
#include "core/options.h"

namespace hb {

struct CalibrationOptions {
  std::string lens_model = "OPENCV8";  // any mrcal lens model (e.g. SPLINED_STEREOGRAPHIC_...)
  int min_corners = 8;                 // a view with fewer seen corners is left out
  int min_views = 5;                   // a camera with fewer usable views is an error
  int max_seed_views = 12;             // views per camera used by the intrinsics seed
  bool solve_board_warp = true;        // solve mrcal's calobject_warp (board flatness)
  bool outlier_rejection = true;       // mrcal's outlier rejection
  std::string world = "camera";        // world frame: "camera" or "board"
  std::string world_camera;            // camera defining the world ("" = the first)
  std::string world_frame;             // (board) frame name whose board pose is the world ("" = first seen by world_camera)

  void Check() const;
  static const OptionFields<CalibrationOptions>& Fields();
};

// What the diagnostics compute beyond the residuals (the `diagnostics` section
// of the calibrate config).
struct DiagnosticsOptions {
  bool uncertainty = true;              // mrcal's projection uncertainty (uncertainty.h)
  double uncertainty_distance_m = 0;    // working distance, metres; 0 = median camera-to-board distance
  int uncertainty_grid = 60;            // grid points along the image width (rows: the same spacing; mrcal's default)
  double uncertainty_warning_px = 1.0;  // warn when a camera's worst 1-sigma uncertainty exceeds this

  void Check() const;
  static const OptionFields<DiagnosticsOptions>& Fields();
};

// One camera's fit.
struct CameraFit {
  std::string name;
  int views = 0;          // board views used
  int corners = 0;        // corner observations used
  int outliers = 0;       // of them, marked outliers by mrcal
  double rms_px = 0;      // RMS reprojection error of the inliers, per coordinate (mrcal's definition)
  double worst_px = 0;    // largest inlier reprojection error (2D norm)
  double coverage = 0;    // fraction of a 10x10 grid of image cells with a corner
  double tilt_range_deg = 0;  // spread of the board's tilt to the optical axis over the views
};

// One corner's residual (for figures): pixel, observed - reprojected, outlier flag.
struct CornerResidual {
  int camera = 0;
  Eigen::Vector2d pixel;
  Eigen::Vector2d error_px;
  bool outlier = false;
};

struct CalibrationResult {
  Rig rig;                          // calibrated cameras in the chosen world frame, metres
  std::vector<CameraFit> cameras;   // per camera
  double rms_px = 0;                // mrcal's RMS over the inliers, per coordinate
  int outliers = 0;                 // total outlier corners
  int frames_used = 0;              // frames with at least one usable view
  std::vector<double> board_warp;   // mrcal's calobject_warp (x2, y2), metres; empty if not solved
  // The solved board pose per frame of the observations, in the world frame
  // (nullopt: the frame was not used).
  std::vector<std::optional<RigidTransform>> world_from_board;
  std::vector<CornerResidual> residuals;
  std::vector<std::string> warnings;  // plain-language findings with advice
  // Spanning tree of the seed: (parent, child, co-visible frames) per edge.
  std::vector<std::array<int, 3>> tree;
  // mrcal's projection uncertainty at the working distance (skipped says why
  // not, e.g. DiagnosticsOptions::uncertainty = false).
  ProjectionUncertainty uncertainty;
};

// Throws hb::Error for: a camera with fewer than min_views usable views (naming
// it), cameras that never see the board together with the others (naming
// them), a seed that cannot be computed, or mrcal failing.
CalibrationResult Calibrate(const BoardObservations& observations,
                            const CalibrationOptions& options,
                            const DiagnosticsOptions& diagnostics = DiagnosticsOptions());

}  // namespace hb
