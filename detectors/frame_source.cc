#include "detectors/frame_source.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "core/error.h"

namespace hb {

namespace fs = std::filesystem;

namespace {

class VideoSource : public FrameSource {
 public:
  explicit VideoSource(const std::string& path) : capture_(path) {
    path_ = path;
    if (!capture_.isOpened()) HB_THROW(path, ": OpenCV cannot open this video");
    width_ = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_WIDTH));
    height_ = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_HEIGHT));
    fps_hz_ = capture_.get(cv::CAP_PROP_FPS);
    num_frames_ = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_COUNT));
    if (width_ <= 0 || height_ <= 0) HB_THROW(path, ": the video reports no frame size");
  }
  bool Next(cv::Mat* frame) override {
    if (!capture_.read(*frame) || frame->empty()) return false;
    ++position_;
    return true;
  }

 private:
  cv::VideoCapture capture_;
};

bool IsImageName(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" ||
         ext == ".tiff";
}

class FolderSource : public FrameSource {
 public:
  explicit FolderSource(const std::string& path) {
    path_ = path;
    is_folder_ = true;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(path, ec))
      if (e.is_regular_file() && IsImageName(e.path())) files_.push_back(e.path().string());
    if (ec) HB_THROW(path, ": cannot list this image folder: ", ec.message());
    std::sort(files_.begin(), files_.end());
    if (files_.empty())
      HB_THROW(path, ": a folder of frames holds no images (.png, .jpg, .jpeg, .bmp, .tif, .tiff)");
    const cv::Mat first = cv::imread(files_[0], cv::IMREAD_COLOR);
    if (first.empty()) HB_THROW(files_[0], ": cannot decode this image (frame 0 of ", path, ")");
    width_ = first.cols;
    height_ = first.rows;
    num_frames_ = static_cast<int>(files_.size());
  }
  bool Next(cv::Mat* frame) override {
    if (position_ >= num_frames_) return false;
    const std::string& f = files_[position_];
    *frame = cv::imread(f, cv::IMREAD_COLOR);
    if (frame->empty()) HB_THROW(f, ": cannot decode this image (frame ", position_, " of ", path_, ")");
    if (frame->cols != width_ || frame->rows != height_)
      HB_THROW(f, ": frame ", position_, " of ", path_, " is ", frame->cols, "x", frame->rows,
               " px, frame 0 (", files_[0], ") is ", width_, "x", height_, " px");
    ++position_;
    return true;
  }

 private:
  std::vector<std::string> files_;
};

}  // namespace

std::unique_ptr<FrameSource> FrameSource::Open(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return std::make_unique<FolderSource>(path);
  if (!fs::is_regular_file(path, ec))
    HB_THROW(path, ": no such video file or folder of images");
  return std::make_unique<VideoSource>(path);
}

}  // namespace hb
