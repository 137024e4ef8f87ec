#pragma once

// Synthetic images of a ChArUco calibration board seen through any mrcal lens
// model, with their ground truth (docs/synthetic.md "Renders"), for testing
// ChArUco detection and camera calibration against truth.
//
// How: OpenCV draws the board (core/calibration/aruco_adapter.h) as a texture with a
// white margin; each output pixel is rendered by inverse mapping: the rays of
// supersample x supersample sub-pixel points (camera frame, from
// synthetic/lens_rays.h: mrcal unprojections every ray_grid_px pixels,
// bilinearly interpolated) are intersected with the board plane and the texture is
// sampled bilinearly there; the sub-pixels are averaged (box filter), then a
// Gaussian blur and seeded Gaussian noise (hb::Rng) are added. The true corner
// pixels are Camera::Project of the 3D corners.
//
// Board frame: OpenCV 4.6's (see aruco_adapter.h): origin at the outer
// top-left grid corner, x along squares_x, y along squares_y, z into the board;
// the printed face is seen from z < 0. Metres.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/camera.h"
#include "core/options.h"
#include "core/calibration/aruco_adapter.h"
#include "core/calibration/board.h"

namespace hb {

// The board's geometry and texture. The geometry is core/calibration's
// BoardOptions (one description of the board for rendering, detection and
// calibration; its type must be "charuco"); the defaults are the paper's 7x5
// board with 110 mm squares and 80 mm markers. Corner k of
// board.Corners() is ChArUco corner id k, at corners_in_board()[k] -
// (square_m, square_m, 0).
struct CharucoBoardOptions {
  BoardOptions board;           // squares, square and marker sides, dictionary
  double margin_m = 0.03;       // white border around the squares, metres
  int pixels_per_square = 120;  // texture resolution, pixels per square side

  // Throws "BoardOptions::field = value. Violated constraint: rule" for the
  // board, "CharucoBoardOptions::..." for the texture fields.
  void Check() const;
  // The texture fields (the board's are BoardOptions::Fields()).
  static const OptionFields<CharucoBoardOptions>& Fields();
};

// How one view is rendered.
struct CharucoRenderOptions {
  int supersample = 3;          // sub-pixels per pixel side (box-filtered)
  double ray_grid_px = 2;       // spacing of the exact mrcal unprojections, pixels (LensRays)
  double blur_sigma_px = 0.7;   // Gaussian blur (optics), pixels; 0 = none
  double noise_sigma = 2.0;     // Gaussian noise, grey levels (of 255); 0 = none
  double background = 70;       // grey level where no board is seen (0-255)
  double board_white = 235;     // grey level of the board's white (0-255)
  double board_black = 25;      // grey level of the board's black (0-255)
  uint64_t seed = 0;            // seed of the noise

  // Throws "CharucoRenderOptions::field = value. Violated constraint: rule".
  void Check() const;
  static const OptionFields<CharucoRenderOptions>& Fields();
};

// One rendered view and its ground truth.
struct CharucoView {
  cv::Mat image;  // 8-bit grey, the camera's size
  // Corners that are in front of the camera, on the board's printed (z < 0)
  // side facing it, and project inside the image (Camera::InImage) without
  // the lens folding them (unprojecting the pixel gives back the ray to
  // within 1e-6 rad): ids (index into CharucoBoard::corners_in_board) and
  // true pixels, in id order.
  std::vector<int> corner_ids;
  std::vector<Eigen::Vector2d> corners_px;
};

// A ChArUco board with its texture.
class CharucoBoard {
 public:
  // Throws hb::Error for options that fail Check() (or the adapter's errors).
  explicit CharucoBoard(const CharucoBoardOptions& options = {});

  const CharucoBoardOptions& options() const { return options_; }
  // ChArUco corners in the board frame, metres; index = OpenCV's corner id.
  const std::vector<Eigen::Vector3d>& corners_in_board() const { return corners_in_board_; }
  // The texture: the board drawn by OpenCV plus its white margin, 8-bit grey.
  const cv::Mat& texture() const { return texture_; }
  // Texture pixel (pixel centres, (0,0) = centre of the top-left texel) of a
  // board point (x, y) in metres.
  Eigen::Vector2d TextureFromBoard(const Eigen::Vector2d& xy_in_board) const;

  // Renders the board placed at world_from_board as seen by `camera`.
  // Deterministic in (board, camera, pose, options). Throws hb::Error for
  // options that fail Check() or a lens model mrcal cannot unproject.
  CharucoView Render(const Camera& camera, const RigidTransform& world_from_board,
                     const CharucoRenderOptions& options = {}) const;

  // OpenCV's detection on an image of this board (CharucoBoardAdapter::Detect).
  CharucoDetection Detect(const cv::Mat& gray) const { return adapter_.Detect(gray); }
  const CharucoBoardAdapter& adapter() const { return adapter_; }

 private:
  CharucoBoardOptions options_;
  CharucoBoardAdapter adapter_;
  std::vector<Eigen::Vector3d> corners_in_board_;
  cv::Mat texture_;
  double texels_per_m_ = 0;
  int margin_px_ = 0;
};

// Per corner id, the distance between detected and true pixels, for the ids
// found in both (in the detection's order); *rms_px (if given) gets their RMS
// (NaN when none is shared).
std::vector<double> CornerErrors(const CharucoDetection& detection, const CharucoView& truth,
                                 double* rms_px = nullptr);

}  // namespace hb
