#include "core/calibration/detect.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/error.h"

namespace hb {

namespace fs = std::filesystem;

namespace {

// Largest distance between the corners and the homography fitted from board
// positions (in the given order) to them, pixels.
double HomographyError(const std::vector<cv::Point2f>& corners,
                       const std::vector<cv::Point2f>& board_xy) {
  const cv::Mat H = cv::findHomography(board_xy, corners);
  if (H.empty()) return 1e300;
  std::vector<cv::Point2f> fitted;
  cv::perspectiveTransform(board_xy, fitted, H);
  double worst = 0;
  for (size_t k = 0; k < fitted.size(); ++k) worst = std::max(worst, cv::norm(fitted[k] - corners[k]));
  return worst;
}

// order[m] = our corner index of the m-th corner OpenCV returned: row-major
// (CornersX per row), or transposed; empty when neither layout fits.
std::vector<int> ChessboardOrder(const std::vector<cv::Point2f>& corners, const BoardOptions& b) {
  constexpr double kMaxHomographyErrorPx = 5;
  std::vector<int> rows, transposed;
  std::vector<cv::Point2f> rows_xy, transposed_xy;
  for (int m = 0; m < b.NumCorners(); ++m) {
    rows.push_back(m);
    rows_xy.emplace_back(m % b.CornersX(), m / b.CornersX());
    const int j = m / b.CornersY(), i = m % b.CornersY();
    transposed.push_back(i * b.CornersX() + j);
    transposed_xy.emplace_back(j, i);
  }
  const double e_rows = HomographyError(corners, rows_xy);
  const double e_transposed = HomographyError(corners, transposed_xy);
  if (std::min(e_rows, e_transposed) > kMaxHomographyErrorPx) return {};
  return e_rows <= e_transposed ? rows : transposed;
}

}  // namespace

BoardDetector::BoardDetector(const BoardOptions& board) : board_(board) {
  board_.Check();
  if (board_.IsCharuco())
    charuco_.emplace_back(board_.squares_x, board_.squares_y, board_.square_m, board_.marker_m,
                          board_.dictionary);
}

BoardView BoardDetector::Detect(const cv::Mat& image, int min_corners) const {
  cv::Mat gray = image;
  if (image.channels() == 3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  if (gray.depth() != CV_8U) gray.convertTo(gray, CV_8U);
  BoardView view;
  std::vector<Eigen::Vector3d> grid(board_.NumCorners(), Eigen::Vector3d(-1, -1, -1));
  if (!charuco_.empty()) {
    const CharucoDetection d = charuco_[0].Detect(gray);
    for (size_t k = 0; k < d.corner_ids.size(); ++k)
      grid[d.corner_ids[k]] = Eigen::Vector3d(d.corners_px[k].x(), d.corners_px[k].y(), 1);
  } else {
    std::vector<cv::Point2f> corners;
    const cv::Size size(board_.CornersX(), board_.CornersY());
    // OpenCV's corner convention is ours: (0,0) is the centre of the top-left
    // pixel. findChessboardCorners + cornerSubPix first (0.1 s on a 1088x1920
    // image), findChessboardCornersSB when it fails (3-4 s there). Either may
    // return the grid transposed (CornersX rows of CornersY), and OpenCV 4.6's
    // SB sometimes returns a grid no homography fits (seen on the Pose2Sim
    // images, depending on the image detected before): ChessboardOrder takes
    // the layout a homography fits, or rejects the view.
    std::vector<int> order;
    if (cv::findChessboardCorners(gray, size, corners,
                                  cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
      // Search window: about a third of the smallest corner spacing, 2-11 px.
      double spacing = 1e300;
      for (size_t k = 1; k < corners.size(); ++k)
        spacing = std::min<double>(spacing, cv::norm(corners[k] - corners[k - 1]));
      const int half = std::clamp(static_cast<int>(spacing / 3), 2, 11);
      cv::cornerSubPix(gray, corners, cv::Size(half, half), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 0.01));
      order = ChessboardOrder(corners, board_);
    }
    if (order.empty()) {
      corners.clear();
      if (cv::findChessboardCornersSB(gray, size, corners,
                                      cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY))
        order = ChessboardOrder(corners, board_);
    }
    if (order.empty()) return view;
    for (size_t k = 0; k < corners.size(); ++k)
      grid[order[k]] = Eigen::Vector3d(corners[k].x, corners[k].y, 1);
  }
  view.grid = std::move(grid);
  if (view.Count() < min_corners) view.grid.clear();
  return view;
}

namespace {

// One camera's frames, read one at a time.
class FrameReader {
 public:
  explicit FrameReader(const RecordingSource& source) : source_(source) {
    if (!fs::exists(source.path))
      HB_THROW("camera ", source.camera, ": ", source.path, ": no such video or image folder");
    if (fs::is_directory(source.path)) {
      for (const auto& e : fs::directory_iterator(source.path)) {
        std::string ext = e.path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
        if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" ||
            ext == ".tiff")
          files_.push_back(e.path().string());
      }
      std::sort(files_.begin(), files_.end());
      if (files_.empty())
        HB_THROW("camera ", source.camera, ": ", source.path, ": folder holds no images");
      count_ = static_cast<int>(files_.size());
    } else {
      if (!video_.open(source.path))
        HB_THROW("camera ", source.camera, ": ", source.path, ": cannot open the video");
      count_ = static_cast<int>(video_.get(cv::CAP_PROP_FRAME_COUNT));
      if (count_ <= 0)
        HB_THROW("camera ", source.camera, ": ", source.path, ": the video has no frames");
    }
  }
  int count() const { return count_; }
  // Frame `index` (increasing calls); throws when it cannot be read.
  cv::Mat Read(int index) {
    cv::Mat image;
    if (!files_.empty()) {
      image = cv::imread(files_[index], cv::IMREAD_GRAYSCALE);
      if (image.empty()) HB_THROW("camera ", source_.camera, ": ", files_[index], ": unreadable image");
      return image;
    }
    while (next_ <= index) {
      if (!video_.read(image))
        HB_THROW("camera ", source_.camera, ": ", source_.path, ": cannot read frame ", next_,
                 " of ", count_);
      ++next_;
    }
    return image;
  }

 private:
  RecordingSource source_;
  std::vector<std::string> files_;
  cv::VideoCapture video_;
  int count_ = 0;
  int next_ = 0;
};

void PrintProgress(std::ostream* log, int done, int total) {
  if (!log || total <= 0) return;
  const int width = 40;
  const int filled = done * width / total;
  *log << "\rdetecting [" << std::string(filled, '#') << std::string(width - filled, ' ') << "] "
       << done << "/" << total << (done == total ? "\n" : "") << std::flush;
}

}  // namespace

BoardObservations DetectInRecordings(const BoardOptions& board,
                                     const std::vector<RecordingSource>& sources,
                                     const DetectionOptions& options, std::ostream* log) {
  if (sources.empty()) HB_THROW("calibration: no cameras given");
  if (options.every_nth_frame < 1 || options.min_corners < 4)
    HB_THROW("detection: every_nth_frame must be >= 1 and min_corners >= 4");
  const BoardDetector detector(board);
  std::vector<FrameReader> readers;
  for (const RecordingSource& s : sources) readers.emplace_back(s);
  for (size_t c = 1; c < readers.size(); ++c)
    if (readers[c].count() != readers[0].count())
      HB_THROW("cameras are not synchronised: ", sources[0].camera, " has ", readers[0].count(),
               " frames (", sources[0].path, "), ", sources[c].camera, " has ", readers[c].count(),
               " (", sources[c].path, "); every camera needs the same frames");
  BoardObservations out;
  out.board = board;
  out.views.resize(sources.size());
  for (const RecordingSource& s : sources) out.cameras.push_back(s.camera);
  out.image_sizes.assign(sources.size(), Eigen::Vector2i(0, 0));
  const int total = (readers[0].count() + options.every_nth_frame - 1) / options.every_nth_frame;
  int done = 0;
  for (int f = 0; f < readers[0].count(); f += options.every_nth_frame) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d", f);
    out.frame_names.push_back(name);
    for (size_t c = 0; c < readers.size(); ++c) {
      const cv::Mat image = readers[c].Read(f);
      const Eigen::Vector2i size(image.cols, image.rows);
      if (out.image_sizes[c] == Eigen::Vector2i(0, 0)) out.image_sizes[c] = size;
      if (out.image_sizes[c] != size)
        HB_THROW("camera ", sources[c].camera, ": frame ", f, " is ", size.x(), "x", size.y(),
                 ", earlier frames are ", out.image_sizes[c].x(), "x", out.image_sizes[c].y());
      out.views[c].push_back(detector.Detect(image, options.min_corners));
    }
    if (options.progress) PrintProgress(log, ++done, total);
  }
  return out;
}

}  // namespace hb
