#include "core/calibration/aruco_adapter.h"

#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>

#include "core/error.h"

namespace hb {

namespace {

// See Detect().
constexpr double kOpenCvCharucoOffsetPx = 0.5;

const std::vector<std::pair<std::string, int>>& Dictionaries() {
  static const std::vector<std::pair<std::string, int>> kNames = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},
      {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
      {"DICT_4X4_250", cv::aruco::DICT_4X4_250},
      {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
      {"DICT_5X5_50", cv::aruco::DICT_5X5_50},
      {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
      {"DICT_5X5_250", cv::aruco::DICT_5X5_250},
      {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
      {"DICT_6X6_50", cv::aruco::DICT_6X6_50},
      {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250},
      {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
      {"DICT_7X7_50", cv::aruco::DICT_7X7_50},
      {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
      {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
      {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
      {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5},
      {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9},
      {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10},
      {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11},
  };
  return kNames;
}

}  // namespace

std::vector<std::string> ArucoDictionaryNames() {
  std::vector<std::string> names;
  for (const auto& [name, id] : Dictionaries()) names.push_back(name);
  return names;
}

struct CharucoBoardAdapter::Impl {
  cv::Ptr<cv::aruco::Dictionary> dictionary;
  cv::Ptr<cv::aruco::CharucoBoard> board;
};

CharucoBoardAdapter::CharucoBoardAdapter(int squares_x, int squares_y, double square_m,
                                         double marker_m, const std::string& dictionary) {
  if (squares_x < 2 || squares_y < 2)
    HB_THROW("ChArUco board: ", squares_x, "x", squares_y,
             " squares; each side needs at least 2 squares");
  if (!(square_m > 0) || !(marker_m > 0) || !(marker_m < square_m))
    HB_THROW("ChArUco board: square ", square_m, " m, marker ", marker_m,
             " m; need 0 < marker < square");
  int id = -1;
  for (const auto& [name, value] : Dictionaries())
    if (name == dictionary) id = value;
  if (id < 0) HB_THROW(UnknownNameMessage("ArUco dictionary", dictionary, ArucoDictionaryNames()));
  auto impl = std::make_shared<Impl>();
  impl->dictionary = cv::aruco::getPredefinedDictionary(id);
  const int needed = squares_x * squares_y / 2;
  if (impl->dictionary->bytesList.rows < needed)
    HB_THROW("ChArUco board: ", squares_x, "x", squares_y, " squares need ", needed,
             " markers; dictionary ", dictionary, " has ", impl->dictionary->bytesList.rows);
  impl->board = cv::aruco::CharucoBoard::create(squares_x, squares_y, static_cast<float>(square_m),
                                                static_cast<float>(marker_m), impl->dictionary);
  impl_ = std::move(impl);
}

cv::Mat CharucoBoardAdapter::Draw(int width_px, int height_px) const {
  cv::Mat image;
  impl_->board->draw(cv::Size(width_px, height_px), image, 0, 1);
  return image;
}

std::vector<Eigen::Vector3d> CharucoBoardAdapter::ChessboardCorners() const {
  std::vector<Eigen::Vector3d> out;
  for (const cv::Point3f& p : impl_->board->chessboardCorners) out.emplace_back(p.x, p.y, p.z);
  return out;
}

std::vector<int> CharucoBoardAdapter::MarkerIds() const { return impl_->board->ids; }

std::vector<std::array<Eigen::Vector3d, 4>> CharucoBoardAdapter::MarkerCorners() const {
  std::vector<std::array<Eigen::Vector3d, 4>> out;
  for (const std::vector<cv::Point3f>& marker : impl_->board->objPoints) {
    std::array<Eigen::Vector3d, 4> corners;
    for (int k = 0; k < 4; ++k) corners[k] = Eigen::Vector3d(marker[k].x, marker[k].y, marker[k].z);
    out.push_back(corners);
  }
  return out;
}

CharucoDetection CharucoBoardAdapter::Detect(const cv::Mat& gray) const {
  if (gray.empty() || gray.type() != CV_8UC1)
    HB_THROW("ChArUco detection needs an 8-bit single-channel image, got type ", gray.type());
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(gray, impl_->dictionary, marker_corners, marker_ids,
                           cv::aruco::DetectorParameters::create());
  CharucoDetection out;
  out.marker_ids = marker_ids;
  for (const auto& corners : marker_corners) {
    std::array<Eigen::Vector2d, 4> c;
    for (int k = 0; k < 4; ++k) c[k] = Eigen::Vector2d(corners[k].x, corners[k].y);
    out.marker_corners_px.push_back(c);
  }
  if (marker_ids.empty()) return out;
  std::vector<cv::Point2f> charuco_corners;
  std::vector<int> charuco_ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, gray, impl_->board,
                                       charuco_corners, charuco_ids);
  out.corner_ids = charuco_ids;
  // OpenCV 4.5.4-4.x return ChArUco corners +0.5 px off in u and v: they shift
  // the guess by -0.5 before cornerSubPix and add +0.5 to its converged result
  // (opencv_contrib PR #3024; bug opencv#25539, fixed by opencv PR #28380).
  // Undo it so corners follow our convention, (0,0) = centre of the top-left
  // pixel; CharucoBoard.TextureMatchesOpenCvBoardFrame pins this.
  for (const cv::Point2f& p : charuco_corners)
    out.corners_px.emplace_back(p.x - kOpenCvCharucoOffsetPx, p.y - kOpenCvCharucoOffsetPx);
  return out;
}

}  // namespace hb
