#pragma once

// The one place that calls OpenCV's ChArUco API (docs/dependencies.md: OpenCV 4.6
// has the old contrib API, CharucoBoard::create / board->draw /
// DetectorParameters::create / interpolateCornersCharuco; 4.7 renamed it).
// Porting to another OpenCV means rewriting aruco_adapter.cc only.
//
// Board frame (OpenCV 4.6's): origin at the outer top-left corner of the
// square grid as drawn, x along the squares_x squares (to the right in the
// drawn image), y along the squares_y squares (down in the drawn image), z =
// x cross y, into the board (the printed face is seen from z < 0); metres.
// The top-left square is black. tests/synthetic/charuco_test.cc pins this.

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace hb {

// OpenCV's predefined ArUco dictionary names: DICT_4X4_50 ... DICT_APRILTAG_36h11.
std::vector<std::string> ArucoDictionaryNames();

// What OpenCV finds in one image of a ChArUco board.
struct CharucoDetection {
  std::vector<int> corner_ids;                // ChArUco corner ids (index into ChessboardCorners())
  std::vector<Eigen::Vector2d> corners_px;    // their refined pixel positions, same order
  std::vector<int> marker_ids;                // ArUco marker ids found
  std::vector<std::array<Eigen::Vector2d, 4>> marker_corners_px;  // their 4 corners each, pixels
};

// A ChArUco board of OpenCV's aruco module.
class CharucoBoardAdapter {
 public:
  // squares_x by squares_y squares of square_m, markers of marker_m (metres,
  // 0 < marker_m < square_m) from a predefined dictionary (ArucoDictionaryNames).
  // Throws hb::Error for bad sizes or an unknown dictionary (listing the known
  // ones), or when the dictionary has fewer markers than the board needs.
  CharucoBoardAdapter(int squares_x, int squares_y, double square_m, double marker_m,
                      const std::string& dictionary);

  // The board drawn by OpenCV, 8-bit grey, width_px x height_px, no margin.
  cv::Mat Draw(int width_px, int height_px) const;
  // Chessboard (ChArUco) corners in the board frame, metres; index = corner id.
  std::vector<Eigen::Vector3d> ChessboardCorners() const;
  // Marker ids and their 4 corners (OpenCV's order: clockwise from top-left
  // as drawn) in the board frame, metres.
  std::vector<int> MarkerIds() const;
  std::vector<std::array<Eigen::Vector3d, 4>> MarkerCorners() const;

  // Detects markers (default DetectorParameters) and interpolates ChArUco
  // corners by local homographies, refined by cornerSubPix (OpenCV). `gray`
  // is 8-bit single channel. No detection gives empty vectors. Corners are in
  // our pixel convention: OpenCV 4.6's +0.5 px bias of
  // interpolateCornersCharuco (opencv#25539) is removed here.
  CharucoDetection Detect(const cv::Mat& gray) const;

 private:
  struct Impl;
  std::shared_ptr<const Impl> impl_;
};

}  // namespace hb
