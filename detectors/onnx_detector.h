#pragma once

// The `onnx` detector (docs/detectors.md): a top-down 2D keypoint network
// (RTMPose with SimCC outputs, HRNet-style heatmaps) exported to ONNX, run
// with OpenCV's dnn module on one crop per camera and frame of the trial's
// videos (or folders of images).
//
// Per camera and frame:
// 1. a box: the extent of the `box_keypoints` that a `precomputed` box
//    detector found with confidence >= box_min_confidence (e.g. the right
//    hand of Halpe whole-body detections, as the paper did, section II.C
//    "Hand Keypoint Detection": a box around Halpe's hand keypoints dilated
//    by 60 px), or where it found none, the extent of this detector's own
//    keypoints of the previous frame reprojected from their 3D estimate
//    (box_reproject) or as found (box_track); dilated by
//    box_dilation_px on every side, clamped to the image;
// 2. MMPose's top-down crop: centre and size of the box, the size times
//    box_padding (MMPose's GetBBoxCenterScale, padding 1.25), widened or
//    heightened to the network's aspect ratio, and an affine warp (bilinear,
//    black outside the image; MMPose's TopdownAffine without rotation)
//    that maps image point x to (x - centre) * s + input_size / 2,
//    s = input size / box size;
// 3. normalisation per channel (x - mean) / std after BGR -> RGB (MMPose's
//    PoseDataPreprocessor of the RTMPose configs: mean 123.675 116.28 103.53,
//    std 58.395 57.12 57.375, bgr_to_rgb True);
// 4. decoding in network input pixels:
//    - simcc (outputs [N][K][W*r] and [N][K][H*r], r = simcc_split_ratio):
//      the argmax bin / r per axis, score min(max_x, max_y) (MMPose's
//      get_simcc_maximum; RTMPose's SimCCLabel decoder);
//    - heatmap ([N][K][h][w]): the argmax, refined by `heatmap_refine`
//      (quarter_offset: 0.25 px towards the higher neighbour per axis, as the
//      original HRNet and MMPose's MSRAHeatmap without `unbiased`; dark: the
//      second-order Taylor step on the log of the Gaussian-blurred heatmap,
//      Zhang et al. 2020, MMPose's unbiased decoding), times input size /
//      heatmap size; score the heatmap maximum;
//    then back to image pixels through the inverse of the crop's map.
// A score <= 0 is missing; scores are clipped to [0, 1] as the confidence.
// The model's K keypoints (`model_keypoints`, default the 21 hand points of
// COCO-WholeBody / MMPose order) map onto the experiment's keypoint set by
// name; experiment keypoints the model lacks stay missing.
//
// Frames are read in order, every camera's frame t before frame t + 1; up to
// batch_size crops go through the network at once (a crop's result does not
// depend on its batch).

#include <string>
#include <vector>

#include "core/options.h"
#include "core/plugins.h"

namespace hb {

struct OnnxDetectorOptions {
  // The .onnx file (MMDeploy's end2end.onnx); relative: to the experiment
  // file's directory, else to the working directory.
  std::string model;
  std::string decoder = "auto";  // auto (2 outputs: simcc, 1: heatmap), simcc, heatmap
  int input_width = 256;         // network input, px (RTMPose hand: 256x256)
  int input_height = 256;
  double simcc_split_ratio = 2.0;  // SimCC bins per input pixel (RTMPose: 2.0)
  std::string heatmap_refine = "quarter_offset";  // quarter_offset, dark, none
  int dark_blur_kernel = 11;  // dark: Gaussian blur kernel size, px (MMPose's default 11)
  std::vector<double> mean = {123.675, 116.28, 103.53};  // per input channel (RGB order)
  std::vector<double> stdev = {58.395, 57.12, 57.375};  // YAML key `std`: divisor per channel
  bool bgr_to_rgb = true;  // channel order of the network input: RGB (true) or BGR
  // Names of the model's output keypoints in order ([] = hand_21's 21 names).
  std::vector<std::string> model_keypoints;
  // The box detector: `precomputed` options (detectors/precomputed.h).
  std::string box_format = "mmpose_json";
  std::string box_path;  // detections per camera, {camera} = name, relative to the trial
  std::string box_layout = "halpe_136";
  std::vector<std::string> box_file_keypoints;  // overrides box_layout
  std::string box_person = "cross_view";
  // Keypoints of the box detector (names of its layout) whose extent is the
  // box ([] = all of them).
  std::vector<std::string> box_keypoints;
  double box_min_confidence = 0.3;
  double box_dilation_px = 60;  // added on every side (paper: 60 px)
  double box_padding = 1.25;    // MMPose GetBBoxCenterScale padding
  // Where the box detector has nothing: the previous frame's 3D estimate
  // reprojected into the camera (each keypoint that at least two cameras
  // found with confidence >= box_min_confidence, at the point nearest to
  // their rays), so that a camera which lost the hand takes it from the
  // others (box_reproject); then the previous frame's own keypoints with
  // confidence >= box_min_confidence (box_track); else the frame stays
  // missing.
  bool box_reproject = false;
  bool box_track = true;
  // A box entirely outside the image: skip (the camera's frame stays
  // missing, counted in the notes) or error (naming the video and frame).
  std::string box_outside = "skip";
  int batch_size = 8;          // crops per network call
  double min_confidence = 0;   // detections below become missing
  bool progress = true;        // a progress line on a terminal (stderr)

  void Check() const;
  static const OptionFields<OnnxDetectorOptions>& Fields();
};

// A crop: image point x maps to network input (x - centre) * scale + size/2.
struct CropTransform {
  double centre_x = 0, centre_y = 0;  // image px
  double scale = 1;                   // input px per image px
  int width = 0, height = 0;          // network input, px
  double ToInputX(double x) const { return (x - centre_x) * scale + 0.5 * width; }
  double ToInputY(double y) const { return (y - centre_y) * scale + 0.5 * height; }
  double ToImageX(double x) const { return (x - 0.5 * width) / scale + centre_x; }
  double ToImageY(double y) const { return (y - 0.5 * height) / scale + centre_y; }
};
// The crop of box [x0, x1] x [y0, y1] (image px), after padding and the
// aspect ratio fix (MMPose's bbox_xyxy2cs and _fix_aspect_ratio).
CropTransform MakeCrop(double x0, double y0, double x1, double y1, double padding, int width,
                       int height);

// Decoders on one keypoint's outputs, in network input pixels; they return
// the score (<= 0: no detection).
double DecodeSimcc(const float* x_bins, int nx, const float* y_bins, int ny, double split_ratio,
                   double* x, double* y);
double DecodeHeatmap(const float* heatmap, int w, int h, const std::string& refine,
                     int blur_kernel, double* x, double* y);

class OnnxDetector : public Detector {
 public:
  explicit OnnxDetector(OnnxDetectorOptions options);
  Observations2D Detect(const DetectorInput& input) const override;
  Observations2D DetectWithNotes(const DetectorInput& input,
                                 std::vector<std::string>* notes) const override;
  // The model file and the box detector's files.
  std::vector<std::string> ResourcePaths(const DetectorInput& input) const override;
  bool ReadsFiles() const override { return true; }

 private:
  OnnxDetectorOptions options_;
};

void RegisterOnnxDetector(DetectorRegistry* registry);

}  // namespace hb
