#pragma once

// The frames of one camera of a recording, read in order: a video file
// (anything OpenCV's videoio opens) or a folder of images (.png, .jpg,
// .jpeg, .bmp, .tif, .tiff; one per frame, in byte order of the file names;
// docs/recordings.md "Videos"). Frames are BGR, 8 bits per channel.

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace hb {

class FrameSource {
 public:
  // Throws hb::Error naming the path when it does not exist, cannot be
  // opened, or (a folder) holds no images, or its first frame cannot be read.
  static std::unique_ptr<FrameSource> Open(const std::string& path);
  virtual ~FrameSource() = default;

  const std::string& path() const { return path_; }
  int width() const { return width_; }
  int height() const { return height_; }
  double fps_hz() const { return fps_hz_; }  // 0 for a folder of images
  // As the container reports it (videos: may be an estimate); the number of
  // images for a folder.
  int num_frames() const { return num_frames_; }
  bool is_folder() const { return is_folder_; }

  // The next frame (frame 0 first) into `frame`; false when the source ends
  // (a video whose container promised more frames ends early: the caller
  // names the frame). Throws for an image that cannot be decoded or whose
  // size differs from the first frame's.
  virtual bool Next(cv::Mat* frame) = 0;
  // Index of the frame the next call to Next returns.
  int position() const { return position_; }

 protected:
  std::string path_;
  int width_ = 0, height_ = 0, num_frames_ = 0;
  double fps_hz_ = 0;
  bool is_folder_ = false;
  int position_ = 0;
};

}  // namespace hb
