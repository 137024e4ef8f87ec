#pragma once

// Headless rendering of a MuJoCo model through a camera's lens model
// (docs/architecture.md s.7 "rendered images"; docs/synthetic.md "Renders").
//
// How: an EGL context on Mesa (surfaceless platform, else an EGL device; no X
// server needed, llvmpipe on CPU), MuJoCo's own renderer (mjr_render) into its
// offscreen buffer through a PINHOLE "source" camera whose field of view covers
// the lens model's with a margin, then every output pixel is mapped through the
// mrcal lens model: ray = Unproject(output pixel), source pixel = pinhole
// projection of the ray, bilinear resampling (cv::remap). Any lens model mrcal
// can unproject works (PINHOLE, OPENCV4/5/8/12, STEREOGRAPHIC, splined), as
// long as its rays stay within max_half_fov_deg of the optical axis.
//
// Frames: the camera's cam_from_world (x right, y down, z forward) is turned
// into OpenGL's eye frame (looks down -z, y up) by setting MuJoCo's scene
// camera directly (position, forward = +z_cam, up = -y_cam, frustum from the
// source pinhole), after mjv_updateScene; the headlight is moved with it.
//
// Determinism: the same model, pose, camera and options give byte-identical
// images whatever the number of threads of OpenCV or llvmpipe
// (tests/synthetic/render_test.cc).

#include <memory>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>
#include <opencv2/core.hpp>

#include "core/camera.h"
#include "core/options.h"

namespace hb {

// Options of Renderer and RenderTrial.
struct RenderOptions {
  int scale_down = 1;          // output image = camera image size / scale_down (rounded down)
  int every_nth_frame = 1;     // RenderTrial renders frames 0, n, 2n, ...
  double oversample = 1.0;     // source pinhole focal = oversample * camera fx / scale_down
  double ray_grid_px = 4;      // spacing of exact mrcal unprojections, camera pixels (LensRays)
  double margin_px = 4;        // border added around the source pinhole image, source pixels
  double max_half_fov_deg = 75;  // widest ray angle off the optical axis one pinhole covers, degrees
  int max_source_px = 8192;    // largest source image side; the focal shrinks to fit, pixels
  int multisamples = 4;        // MSAA samples of MuJoCo's offscreen buffer (0 = none)
  double near_m = 0.01;        // near clipping distance, metres
  double far_m = 50;           // far clipping distance, metres
  bool show_sites = false;     // draw the model's sites (keypoint markers)
  bool write_png = true;       // RenderTrial: write DIR/<camera>/frame_<index>.png
  bool write_video = true;     // RenderTrial: write DIR/<camera>.avi
  std::string video_fourcc = "MJPG";  // four-character code of cv::VideoWriter (MJPG in .avi works
                                      // with Debian's OpenCV; see docs/synthetic.md)
  double video_fps_hz = 30;    // frame rate written into the video, Hz

  // Throws "RenderOptions::field = value. Violated constraint: rule".
  void Check() const;
  static const OptionFields<RenderOptions>& Fields();
};

// Whether an EGL display and OpenGL context can be made here (Mesa's
// surfaceless platform or an EGL device). On false, *why (if given) says what
// failed. Tests skip rendering when this is false.
bool EglAvailable(std::string* why = nullptr);

// The pinhole source view of one camera and the map from it to the output.
struct LensRemap {
  int output_width = 0;   // output image size (camera size / scale_down), pixels
  int output_height = 0;
  int source_width = 0;   // pinhole source image size, pixels
  int source_height = 0;
  double source_f_px = 0;   // pinhole focal length (fx = fy), source pixels
  double source_cx_px = 0;  // pinhole principal point, source pixels
  double source_cy_px = 0;
  // Per output pixel, the source pixel it samples (CV_32FC1 each, output
  // size); -16 (off the source, so black) where the ray cannot be rendered
  // (unprojection failed or the ray points sideways or backwards).
  cv::Mat map_x;
  cv::Mat map_y;
};

// Builds the remap of `camera` at `scale_down`: output pixel (u, v) stands for
// camera pixel ((u + 0.5) s - 0.5, (v + 0.5) s - 0.5) (pixel centres, s =
// scale_down). Throws hb::Error naming the camera when a ray is further than
// max_half_fov_deg off axis, or when mrcal cannot unproject the lens model.
LensRemap MakeLensRemap(const Camera& camera, const RenderOptions& options);

// Renders one model through the cameras of a rig. Owns an EGL context and a
// MuJoCo render context (one per Renderer; use one Renderer per thread). The
// lens remaps of the rig's cameras are computed once, in the constructor.
class Renderer {
 public:
  // `model` is copied (the copy's offscreen buffer is resized to the largest
  // source image). Throws hb::Error when no EGL display or context can be
  // made, when options fail Check(), or as MakeLensRemap.
  Renderer(const mjModel* model, const Rig& rig, const RenderOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // The image of the model in pose `qpos` (model->nq numbers, MuJoCo's
  // generalised coordinates) seen by camera `camera_index` of the rig: 8-bit
  // BGR (OpenCV's order), camera size / scale_down; black where nothing is
  // drawn. Throws hb::Error for a wrong qpos size or camera index.
  cv::Mat Render(const std::vector<double>& qpos, size_t camera_index);

  // The lens remap of camera `camera_index`.
  const LensRemap& remap(size_t camera_index) const;
  const Rig& rig() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// What RenderTrial wrote.
struct RenderTrialSummary {
  std::vector<std::string> png_files;    // in camera-major, frame order
  std::vector<std::string> video_files;  // one per camera
  int frames_rendered = 0;               // per camera
  double seconds = 0;                    // wall time of the whole call
};

// Renders frames 0, n, 2n, ... (n = every_nth_frame) of a trial from every
// camera of `rig`: PNG files DIR/<camera>/frame_<frame index, 6 digits>.png
// and one video DIR/<camera>.avi per camera (camera names with characters
// other than letters, digits, '_', '-', '.' have them replaced by '_').
// Creates DIR. Throws hb::Error for an unloadable model (with MuJoCo's
// message), a qpos of the wrong size (naming the frame), an unwritable DIR
// or a video codec OpenCV cannot open (naming the fourcc).
RenderTrialSummary RenderTrial(const mjModel* model,
                               const std::vector<std::vector<double>>& qpos_per_frame,
                               const Rig& rig, const std::string& output_dir,
                               const RenderOptions& options = {});
RenderTrialSummary RenderTrial(const std::string& model_path,
                               const std::vector<std::vector<double>>& qpos_per_frame,
                               const Rig& rig, const std::string& output_dir,
                               const RenderOptions& options = {});

}  // namespace hb
