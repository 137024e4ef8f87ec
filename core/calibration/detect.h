#pragma once

// Board corners found in images (docs/calibration.md "Detection"): ChArUco
// through OpenCV's aruco module (core/calibration/aruco_adapter.h, subpixel
// refined), checkerboards through cv::findChessboardCornersSB; and whole
// recordings (a video or a folder of images per camera, frames in sync).

#include <opencv2/core.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "core/calibration/aruco_adapter.h"
#include "core/calibration/board.h"

namespace hb {

class BoardDetector {
 public:
  // Throws hb::Error for options that fail Check().
  explicit BoardDetector(const BoardOptions& board);
  // The board's corners in one 8-bit grey or BGR image (pixel (0,0) = centre
  // of the top-left pixel); an empty view when fewer than `min_corners` are found.
  BoardView Detect(const cv::Mat& image, int min_corners) const;
  const BoardOptions& board() const { return board_; }

 private:
  BoardOptions board_;
  std::vector<CharucoBoardAdapter> charuco_;  // one for a ChArUco board, none for a checkerboard
};

struct RecordingSource {
  std::string camera;  // camera name
  std::string path;    // a video file or a folder of images (sorted by file name)
};

struct DetectionOptions {
  int every_nth_frame = 1;  // use frames 0, n, 2n, ...
  int min_corners = 8;      // fewer corners in a view = board not found there
  bool progress = true;     // a progress bar on the log stream
};

// Detects the board in every used frame of every camera. Throws hb::Error
// naming the camera and path for an unreadable video or folder, a folder
// without images, images of different sizes within one camera, or cameras
// whose frame counts differ (not synchronised).
BoardObservations DetectInRecordings(const BoardOptions& board,
                                     const std::vector<RecordingSource>& sources,
                                     const DetectionOptions& options, std::ostream* log);

}  // namespace hb
