#pragma once

// The calibration board and what cameras saw of it (docs/calibration.md).
//
// Board frame (mrcal's calibration-object frame): corner k = i * CornersX() + j
// (row i along y, column j along x) lies at (j * square_m, i * square_m, 0);
// metres. For a ChArUco board k is OpenCV's ChArUco corner id (OpenCV's
// frame is this one shifted by one square in x and y); for a checkerboard it
// is the row-major order of cv::findChessboardCornersSB.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/options.h"

namespace hb {

struct BoardOptions {
  std::string type = "charuco";  // "charuco" or "checkerboard"
  int squares_x = 7;             // squares along the board's x (inner corners + 1)
  int squares_y = 5;             // squares along the board's y (inner corners + 1)
  double square_m = 0.110;       // square side, metres
  double marker_m = 0.080;       // (charuco) marker side, metres (< square_m)
  std::string dictionary = "DICT_4X4_50";  // (charuco) OpenCV predefined ArUco dictionary

  int CornersX() const { return squares_x - 1; }
  int CornersY() const { return squares_y - 1; }
  int NumCorners() const { return CornersX() * CornersY(); }
  bool IsCharuco() const { return type == "charuco"; }
  // The corners in the board frame, index k as above.
  std::vector<Eigen::Vector3d> Corners() const;
  // "7x5 charuco board, 110 mm squares" for messages.
  std::string Describe() const;

  // Throws "BoardOptions::field = value. Violated constraint: rule".
  void Check() const;
  static const OptionFields<BoardOptions>& Fields();
};

// anipose's board description: the [calibration] table of anipose's
// config.toml (or the same fields at the top level of a board file):
// board_type ("charuco" or "checkerboard"; anipose's "aruco" grids are not
// read), board_size [x, y] (squares for charuco, inner corners for a
// checkerboard, as anipose documents), board_square_side_length,
// board_marker_length, board_marker_bits and board_marker_dict_number (charuco:
// OpenCV's DICT_<bits>X<bits>_<number>); other keys are ignored. anipose's
// lengths are in any unit (its 3D output takes that unit; its examples use
// mm): `unit_m` is that unit in metres. Throws hb::Error naming the file, the
// line and the field for a missing field, a wrong type or a bad value.
// Defined in core/rig_toml.cc (the one file compiling toml++).
BoardOptions ReadAniposeBoard(const std::string& path, double unit_m);

// One camera's view of the board in one frame: the full grid of corners, each
// (u, v, weight) in pixels; weight > 0 = seen, weight <= 0 = not seen. An empty
// grid = the board was not found.
struct BoardView {
  std::vector<Eigen::Vector3d> grid;
  int Count() const;
  bool empty() const { return grid.empty(); }
};

// Synchronised board views of several cameras: views[camera][frame].
struct BoardObservations {
  BoardOptions board;
  std::vector<std::string> cameras;
  std::vector<Eigen::Vector2i> image_sizes;  // per camera (width, height), pixels
  std::vector<std::string> frame_names;      // per frame, e.g. "000012"
  std::vector<std::vector<BoardView>> views;

  int NumCameras() const { return static_cast<int>(cameras.size()); }
  int NumFrames() const { return static_cast<int>(frame_names.size()); }
  // Throws hb::Error when the sizes disagree or a grid has the wrong length.
  void CheckConsistent() const;
};

// mrcal's corners.vnl (mrcal-calibrate-cameras --corners-cache): legend
// "# filename x y level", one row per board corner (grid order above) of each
// image in which the board was found, "- - -" for an unseen corner. Images are
// named "frame<NAME>-<camera>.png", so mrcal's per-camera globs are
// 'frame*-<camera>.png' (CornersVnlGlob).
std::string CornersVnlGlob(const std::string& camera);
void WriteCornersVnl(const BoardObservations& observations, const std::string& path);

// Reads corners.vnl written by WriteCornersVnl, mrgingham or any detector:
// rows are grouped by filename; an image belongs to the camera whose glob
// (`globs`, one per camera; '*' matches the frame name) it matches, others are
// ignored; images of the same frame name across cameras are synchronised. Each
// image has either NumCorners() rows or one "- - -" row (not found). A level
// (4th column) of L gives weight 2^-L, '-' or < 0 = not seen. Throws hb::Error
// with file:line for malformed rows or a wrong number of rows for the board.
BoardObservations ReadCornersVnl(const std::string& path, const BoardOptions& board,
                                 const std::vector<std::string>& cameras,
                                 const std::vector<std::string>& globs,
                                 const std::vector<Eigen::Vector2i>& image_sizes);

}  // namespace hb
