#include "experiments/report_command_internal.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "experiments/builtin_plugins.h"
#include "experiments/experiment.h"
#include "experiments/synthetic_source.h"
#include "synthetic/motions.h"
#include "synthetic/render.h"

namespace hb {

namespace fs = std::filesystem;

namespace {

// Draws the reconstruction (keypoints, skeleton) and the detections of one
// camera and frame onto `image`, the view of `window`.
void DrawMarks(const OverlayWindow& window, const Camera& camera, const KeypointSet& keypoints,
               const Reconstruction& rec, const Observations2D& obs, int t, int c, double lambda,
               cv::Mat* image) {
  // Camera pixel centres -> view pixel centres (the view may be scaled down).
  const double sx = static_cast<double>(window.width) / image->cols;
  const double sy = static_cast<double>(window.height) / image->rows;
  auto to_image = [&window, sx, sy](const Eigen::Vector2d& p) {
    return cv::Point2d((p.x() - window.x + 0.5) / sx - 0.5, (p.y() - window.y + 0.5) / sy - 0.5);
  };
  const int J = std::min(keypoints.size(), rec.keypoints_in_world.num_points());
  std::vector<std::optional<cv::Point2d>> px(J);
  for (int j = 0; j < J && t < rec.keypoints_in_world.num_frames(); ++j) {
    const Eigen::Vector3d p = rec.keypoints_in_world.at(t, j);
    if (!p.allFinite() || !camera.InFront(p)) continue;
    const Eigen::Vector2d q = camera.Project(p);
    if (q.allFinite()) px[j] = to_image(q);
  }
  constexpr int kShift = 4;  // sub-pixel drawing: coordinates x 16
  auto fixed = [](const cv::Point2d& p) { return cv::Point(cvRound(p.x * 16), cvRound(p.y * 16)); };
  // Detections: small green crosses (confident ones only).
  if (c < obs.num_cameras() && t < obs.num_frames()) {
    for (int j = 0; j < std::min(J, obs.num_keypoints()); ++j) {
      const Detection2D& d = obs.at(t, c, j);
      if (d.IsMissing() || !(d.confidence > lambda)) continue;
      const cv::Point2d p = to_image({d.u, d.v});
      cv::drawMarker(*image, p, cv::Scalar(60, 200, 60), cv::MARKER_CROSS, 7, 1, cv::LINE_AA);
    }
  }
  for (const auto& [a, b] : keypoints.edges()) {
    if (a < J && b < J && px[a] && px[b]) {
      cv::line(*image, fixed(*px[a]), fixed(*px[b]), cv::Scalar(230, 230, 230), 1, cv::LINE_AA,
               kShift);
    }
  }
  for (int j = 0; j < J; ++j) {
    if (px[j]) cv::circle(*image, fixed(*px[j]), 3 * 16, cv::Scalar(255, 90, 20), cv::FILLED, cv::LINE_AA, kShift);
  }
}

// The caption parts joined by two spaces, as many per line as fit the width.
void DrawCaption(const std::vector<std::string>& parts, cv::Mat* image) {
  constexpr double kScale = 0.45;
  std::vector<std::string> lines;
  for (const std::string& part : parts) {
    const std::string longer = lines.empty() ? part : lines.back() + "  " + part;
    int baseline = 0;
    const int width = cv::getTextSize(longer, cv::FONT_HERSHEY_SIMPLEX, kScale, 1, &baseline).width;
    if (lines.empty()) {
      lines.push_back(part);
    } else if (width <= image->cols - 12) {
      lines.back() = longer;
    } else {
      lines.push_back(part);
    }
  }
  // White on a dark outline: readable on bright and dark frames.
  for (size_t i = 0; i < lines.size(); ++i) {
    const cv::Point at(6, 16 + 16 * static_cast<int>(i));
    cv::putText(*image, lines[i], at, cv::FONT_HERSHEY_SIMPLEX, kScale, cv::Scalar(0, 0, 0), 3,
                cv::LINE_AA);
    cv::putText(*image, lines[i], at, cv::FONT_HERSHEY_SIMPLEX, kScale, cv::Scalar(255, 255, 255),
                1, cv::LINE_AA);
  }
}

// The frames of one camera's video, as the overlays ask for them: in
// increasing order, with one jump back (the PNG frames, then the MJPG
// video). Frames are grabbed one after another and the file is reopened to go
// back, because seeking with CAP_PROP_POS_FRAMES lands on a key frame rather
// than the frame asked for with some codecs and containers.
class VideoFrames {
 public:
  // `width` x `height`: the camera's calibrated image size, px.
  VideoFrames(std::string path, int width, int height)
      : path_(std::move(path)), width_(width), height_(height), capture_(path_) {}
  bool IsOpened() const { return capture_.isOpened(); }
  int video_width() const { return static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_WIDTH)); }
  int video_height() const { return static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_HEIGHT)); }
  // Video frame t (0-based) on a canvas of the calibrated size: a larger
  // frame is cropped, a smaller one padded, at the right and bottom, so that
  // pixel (0, 0) stays the centre of the top-left pixel. Empty when the video
  // has no frame t.
  cv::Mat Frame(int t) {
    if (t >= end_) return cv::Mat();
    if (t < next_) {
      capture_.release();
      capture_.open(path_);
      next_ = 0;
    }
    while (next_ < t) {
      if (!capture_.grab()) {
        end_ = next_;
        return cv::Mat();
      }
      ++next_;
    }
    cv::Mat raw;
    if (!capture_.read(raw) || raw.empty()) {
      end_ = next_;
      return cv::Mat();
    }
    ++next_;
    if (raw.channels() == 1) cv::cvtColor(raw, raw, cv::COLOR_GRAY2BGR);
    if (raw.channels() == 4) cv::cvtColor(raw, raw, cv::COLOR_BGRA2BGR);
    if (raw.depth() != CV_8U) raw.convertTo(raw, CV_8U);
    cv::Mat canvas(height_, width_, CV_8UC3, cv::Scalar(40, 40, 40));
    const cv::Rect roi(0, 0, std::min(width_, raw.cols), std::min(height_, raw.rows));
    raw(roi).copyTo(canvas(roi));
    return canvas;
  }
  // The number of frames the video turned out to have (-1 until its end was hit).
  int frames_found() const { return end_ == std::numeric_limits<int>::max() ? -1 : end_; }

 private:
  std::string path_;
  int width_;
  int height_;
  cv::VideoCapture capture_;
  int next_ = 0;                                // index of the frame read() returns next
  int end_ = std::numeric_limits<int>::max();  // first index past the video's end
};

// The mosaic of the camera views: up to 3 views in one row, else (C + 1) / 2
// per row; every cell as large as the largest view, views at its top-left,
// black around them.
int MosaicColumns(int views) { return views <= 3 ? views : (views + 1) / 2; }

cv::Size MosaicSize(const std::vector<OverlayWindow>& windows) {
  int w = 0, h = 0;
  for (const OverlayWindow& v : windows)
    w = std::max(w, v.out_width), h = std::max(h, v.out_height);
  const int n = static_cast<int>(windows.size());
  const int cols = MosaicColumns(n);
  return cv::Size(cols * w, (n + cols - 1) / cols * h);
}

cv::Mat Mosaic(const std::vector<cv::Mat>& views) {
  int w = 0, h = 0;
  for (const cv::Mat& v : views) w = std::max(w, v.cols), h = std::max(h, v.rows);
  const int n = static_cast<int>(views.size());
  const int cols = MosaicColumns(n);
  cv::Mat mosaic((n + cols - 1) / cols * h, cols * w, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int c = 0; c < n; ++c)
    views[c].copyTo(mosaic(cv::Rect((c % cols) * w, (c / cols) * h, views[c].cols, views[c].rows)));
  return mosaic;
}

}  // namespace

OverlayWindow WholeFrameWindow(int image_width, int image_height, int scale_down) {
  OverlayWindow w;
  w.width = image_width;
  w.height = image_height;
  w.out_width = std::max(1, image_width / std::max(1, scale_down));
  w.out_height = std::max(1, image_height / std::max(1, scale_down));
  return w;
}

OverlayWindow HandWindow(const std::vector<Eigen::Vector2d>& points, int image_width,
                         int image_height, int scale_down) {
  // Pixel centres are integers: the image covers [-0.5, size - 0.5).
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const Eigen::Vector2d& p : points) {
    if (!p.allFinite() || p.x() < -0.5 || p.y() < -0.5 || p.x() >= image_width - 0.5 ||
        p.y() >= image_height - 0.5)
      continue;
    x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
  }
  if (!(x0 <= x1)) return WholeFrameWindow(image_width, image_height, scale_down);
  const double side = std::max(x1 - x0, y1 - y0);
  const int crop =
      std::max(kOverlayMinCropPx, static_cast<int>(std::ceil((1 + 2 * kOverlayCropMargin) * side)));
  OverlayWindow w;
  w.cropped = true;
  w.width = std::min(crop, image_width);
  w.height = std::min(crop, image_height);
  // Centred on the box (the centre of columns x .. x + width - 1 is
  // x + (width - 1) / 2), then shifted inside the image.
  w.x = std::clamp(static_cast<int>(std::lround((x0 + x1 - (w.width - 1)) / 2)), 0,
                   image_width - w.width);
  w.y = std::clamp(static_cast<int>(std::lround((y0 + y1 - (w.height - 1)) / 2)), 0,
                   image_height - w.height);
  const double f =
      std::min(1.0, static_cast<double>(kOverlayMaxViewPx) / std::max(w.width, w.height));
  w.out_width = std::max(1, static_cast<int>(std::lround(w.width * f)));
  w.out_height = std::max(1, static_cast<int>(std::lround(w.height * f)));
  return w;
}

std::vector<Eigen::Vector2d> HandPoints(const Camera& camera, const KeypointSet& keypoints,
                                        const Reconstruction& rec, const Observations2D& obs, int t,
                                        int c, double lambda) {
  std::vector<Eigen::Vector2d> points;
  const Points3D& world = rec.keypoints_in_world;
  for (int j : keypoints.hand_indices()) {
    if (t < world.num_frames() && j < world.num_points()) {
      const Eigen::Vector3d p = world.at(t, j);
      if (p.allFinite() && camera.InFront(p)) points.push_back(camera.Project(p));
    }
    if (c < obs.num_cameras() && t < obs.num_frames() && j < obs.num_keypoints()) {
      const Detection2D& d = obs.at(t, c, j);
      if (!d.IsMissing() && d.confidence > lambda) points.emplace_back(d.u, d.v);
    }
  }
  return points;
}

cv::Mat OverlayView(const cv::Mat& frame, const OverlayWindow& window, const Camera& camera,
                    const KeypointSet& keypoints, const Reconstruction& rec,
                    const Observations2D& obs, int t, int c, double lambda,
                    const std::vector<std::string>& caption) {
  const cv::Size out(window.out_width, window.out_height);
  cv::Mat view;
  if (frame.empty()) {
    view = cv::Mat(out, CV_8UC3, cv::Scalar(40, 40, 40));
  } else if (!window.cropped && frame.size() == out) {
    view = frame.clone();
  } else if (frame.cols == camera.width() && frame.rows == camera.height()) {
    const cv::Mat part = frame(cv::Rect(window.x, window.y, window.width, window.height));
    if (part.size() == out) {
      view = part.clone();
    } else {
      cv::resize(part, view, out, 0, 0, cv::INTER_AREA);
    }
  } else {
    HB_THROW("OverlayView: camera '", camera.name(), "': the frame is ", frame.cols, "x",
             frame.rows, " px; expected the camera's ", camera.width(), "x", camera.height(), " px",
             window.cropped ? std::string()
                            : StrCat(" or the view's ", out.width, "x", out.height, " px"));
  }
  DrawMarks(window, camera, keypoints, rec, obs, t, c, lambda, &view);
  DrawCaption(caption, &view);
  return view;
}

namespace report_command {

namespace {

// The (trial, detector, method) the overlays show: the options', else the
// first trial, the first detector of the report and the first compared
// method of a method table (else the experiment's last method).
struct OverlayTask {
  std::string trial_id, detector, method;
};

// nullopt (with a note) when the file has no trials; throws hb::Error for a
// trial, detector or method the options name and the file lacks.
std::optional<OverlayTask> ChooseOverlayTask(const Context& ctx, const ReportOptions& options,
                                             ReportSummary* summary) {
  const std::vector<std::string> trials = ctx.file->TrialIds();
  if (trials.empty()) {
    summary->notes.push_back("overlays: the file has no trials: none written");
    return std::nullopt;
  }
  const std::string trial_id = options.overlay_trial.empty() ? trials.front() : options.overlay_trial;
  if (std::find(trials.begin(), trials.end(), trial_id) == trials.end()) {
    HB_THROW(ctx.path, ": --overlay-trial: ", UnknownNameMessage("trial", trial_id, trials));
  }
  const std::vector<std::string> dets = ctx.file->Detectors(trial_id);
  std::string det = options.overlay_detector;
  if (det.empty() && !ctx.detectors.empty()) det = ctx.detectors.front();
  if (std::find(dets.begin(), dets.end(), det) == dets.end()) {
    if (!options.overlay_detector.empty() || dets.empty()) {
      HB_THROW(ctx.path, ": --overlay-detector: ", UnknownNameMessage("detector", det, dets));
    }
    det = dets.front();
  }
  const std::vector<std::string> methods = ctx.file->Methods(trial_id, det);
  // The first compared method of a method table; else the experiment's last method.
  std::string method = !options.overlay_method.empty()  ? options.overlay_method
                       : ctx.table.factor == "method" ? ctx.table.others.front()
                                                      : ctx.methods.back();
  if (std::find(methods.begin(), methods.end(), method) == methods.end()) {
    if (!options.overlay_method.empty() || methods.empty()) {
      HB_THROW(ctx.path, ": --overlay-method: no reconstruction of trial ", trial_id, ", detector ", det, ": ",
               UnknownNameMessage("method", method, methods));
    }
    method = methods.front();
  }
  return OverlayTask{trial_id, det, method};
}

// The frame images behind the overlays, per camera: the trial's videos
// (recordings), renders of the ground-truth pose (synthetic), else blank.
class OverlayBackground {
 public:
  // Opens what the trial has; every fallback to blank frames is a note in
  // `summary`.
  OverlayBackground(const Context& ctx, const ReportOptions& options, const std::string& trial_id,
                    const Trial& trial, int T, ReportSummary* summary)
      : videos_(trial.rig.size()), short_video_(trial.rig.size(), {-1, 0}) {
    if (!trial.video_paths.empty()) {
      OpenVideos(trial, summary);
    } else if (!trial.ground_truth) {
      summary->notes.push_back("overlays: trial " + trial_id +
                               " is a recording and the results file records no video paths for it "
                               "(data.videos was empty, or the file predates video paths): "
                               "overlays are drawn on blank frames");
    } else if (!options.render) {
      summary->notes.push_back("overlays: rendering off (--no-render): drawn on blank frames");
    } else {
      OpenRenderer(ctx, options, trial_id, trial, T, summary);
    }
  }

  // What the frames are, for the notes.
  const std::string& description() const { return description_; }

  // Camera c's background at frame t: camera size (renders: the size they
  // are made at), empty for a blank frame.
  cv::Mat Frame(int t, int c) {
    cv::Mat frame;
    if (videos_[c]) {
      frame = videos_[c]->Frame(t);
      if (frame.empty() && (short_video_[c].second++ == 0 || t < short_video_[c].first))
        short_video_[c].first = t;
    } else if (renderer_) {
      frame = renderer_->Render(
          std::vector<double>(qpos_.begin() + t * nq_, qpos_.begin() + (t + 1) * nq_), c);
    }
    return frame;
  }

  // The note about camera c's video when it ended before frames asked for
  // ("" when it did not).
  std::string ShortVideoNote(const Trial& trial, int c) const {
    if (short_video_[c].second == 0) return "";
    return StrCat("overlays: camera '", trial.rig[c].name(), "': video ", trial.video_paths[c],
                  " ends after ", videos_[c]->frames_found(), " frames; ", short_video_[c].second,
                  " overlay frame(s) from frame ", short_video_[c].first, " on are drawn on blank frames");
  }

 private:
  // Recordings: the videos recorded with the trial (data.videos), one per
  // camera; a camera whose video is gone or unreadable gets blank frames.
  void OpenVideos(const Trial& trial, ReportSummary* summary) {
    std::vector<std::string> with, without;
    for (size_t c = 0; c < trial.rig.size(); ++c) {
      const Camera& cam = trial.rig[c];
      const std::string& path = trial.video_paths[c];
      std::error_code ec;
      if (path.empty()) {
        summary->notes.push_back(StrCat("overlays: camera '", cam.name(),
                                        "' has no video: drawn on blank frames"));
      } else if (!fs::is_regular_file(path, ec)) {
        summary->notes.push_back(StrCat("overlays: camera '", cam.name(), "': video ", path,
                                        " no longer exists (moved or deleted since the run?): "
                                        "this camera is drawn on blank frames"));
      } else {
        auto v = std::make_unique<VideoFrames>(path, cam.width(), cam.height());
        if (!v->IsOpened()) {
          summary->notes.push_back(StrCat("overlays: camera '", cam.name(), "': OpenCV cannot open video ",
                                          path, ": this camera is drawn on blank frames"));
        } else {
          if (v->video_width() != cam.width() || v->video_height() != cam.height()) {
            summary->notes.push_back(StrCat(
                "overlays: camera '", cam.name(), "': video ", path, " is ", v->video_width(), "x",
                v->video_height(), " px but the calibration says ", cam.width(), "x", cam.height(),
                " px: its frames are cropped or padded (grey) at the right and bottom to the calibrated "
                "size, pixel (0, 0) kept at the top-left"));
          }
          videos_[c] = std::move(v);
        }
      }
      (videos_[c] ? with : without).push_back(cam.name());
    }
    if (without.empty()) {
      description_ = "video frames (data.videos; frame t of each camera's video)";
    } else if (!with.empty()) {
      description_ = StrCat("video frames (data.videos) for ", Join(with, ", "), ", blank frames for ",
                            Join(without, ", "));
    } else {
      description_ = "blank frames (none of the trial's videos could be read)";
    }
  }

  // Synthetic trials: renders of the ground-truth pose of the recorded
  // experiment's model, scaled to the subject.
  void OpenRenderer(const Context& ctx, const ReportOptions& options, const std::string& trial_id,
                    const Trial& trial, int T, ReportSummary* summary) {
    try {
      const ExperimentSpec spec = ParseExperiment(ctx.config.root, MakeBuiltinPlugins());
      // A trial made by another model (data.generator) is not the fitted
      // model in the ground truth's angles: rendering that would show a pose
      // the subject never had.
      if (!spec.data.generator.empty())
        HB_THROW("its subject was generated by ", spec.data.generator,
                 " (data.generator), which the renderer does not draw");
      std::string why;
      if (!EglAvailable(&why)) HB_THROW("no EGL display/context for rendering: ", why);
      const LoadedModel loaded = LoadExperimentModel(spec);
      const GroundTruth& gt = *trial.ground_truth;
      for (size_t i = 0; i < gt.joint_angles.size(); ++i)
        if (!std::isfinite(gt.joint_angles[i]))
          HB_THROW("the ground truth has no value for coordinate ",
                   gt.joint_names.empty() ? std::string("?")
                                          : gt.joint_names[i % gt.joint_names.size()],
                   " at frame ", gt.joint_names.empty() ? 0 : i / gt.joint_names.size());
      const Eigen::VectorXd scales = Eigen::Map<const Eigen::VectorXd>(gt.scales.data(), gt.scales.size());
      scaled_.reset(loaded.model->ScaledMjModel(scales));
      qpos_ = QposFromCoordinates(scaled_.get(), gt.joint_names, gt.joint_angles, T);
      nq_ = qpos_.size() / T;
      RenderOptions ro;
      ro.scale_down = options.overlay_crop ? 1 : options.overlay_scale_down;  // crops are drawn at full resolution
      renderer_ = std::make_unique<Renderer>(scaled_.get(), trial.rig, ro);
      description_ = "renders of the ground-truth pose (synthetic/render.h)";
    } catch (const Error& e) {
      renderer_.reset();
      summary->notes.push_back(StrCat("overlays: cannot render trial ", trial_id, " (", Short(e.what()),
                                      "): drawn on blank frames"));
    }
  }

  std::vector<std::unique_ptr<VideoFrames>> videos_;  // [C], null: no video
  std::unique_ptr<mjModel, void (*)(mjModel*)> scaled_{nullptr, mj_deleteModel};
  std::unique_ptr<Renderer> renderer_;  // destroyed before the model it renders
  std::vector<double> qpos_;
  size_t nq_ = 0;
  std::string description_ = "blank frames";
  // Per camera, the video frames that were not there (first one and count).
  std::vector<std::pair<int, int>> short_video_;
};

// The overlay frames: the options', else the first, middle and last; sorted,
// each once. Throws hb::Error for one outside the trial.
std::vector<int> OverlayFrames(const std::vector<int>& requested, int T) {
  std::vector<int> frames = requested;
  if (frames.empty()) frames = {0, T / 2, T - 1};
  for (int f : frames) {
    if (f < 0 || f >= T) HB_THROW("--overlay-frames: frame ", f, " is outside the trial's 0..", T - 1);
  }
  std::sort(frames.begin(), frames.end());
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
  return frames;
}

}  // namespace

void WriteOverlays(const Context& ctx, const ReportOptions& options, const std::string& dir,
                   ReportSummary* summary, std::ostream& log) {
  const std::optional<OverlayTask> task = ChooseOverlayTask(ctx, options, summary);
  if (!task) return;
  const std::string& trial_id = task->trial_id;
  const std::string& method = task->method;
  const Trial trial = ctx.file->ReadTrial(trial_id);
  const Reconstruction rec = ctx.file->ReadReconstruction(trial_id, task->detector, method);
  const Observations2D obs = ctx.file->ReadObservations(trial_id, task->detector);
  const int T = rec.keypoints_in_world.num_frames();
  const int C = static_cast<int>(trial.rig.size());
  if (T == 0 || C == 0) {
    summary->notes.push_back("overlays: the reconstruction has no frames or the rig no cameras: none written");
    return;
  }
  const std::vector<int> frames = OverlayFrames(options.overlay_frames, T);
  const int s = options.overlay_scale_down;
  OverlayBackground background(ctx, options, trial_id, trial, T, summary);
  const double lambda = ctx.config.confidence_threshold;
  // Per camera, where the hand crop found no keypoint ("frame 0", "the video").
  std::vector<std::vector<std::string>> whole(C);
  auto windows_for = [&](const std::vector<int>& ts, const std::string& what) {
    std::vector<OverlayWindow> windows;
    for (int c = 0; c < C; ++c) {
      const Camera& cam = trial.rig[c];
      std::vector<Eigen::Vector2d> points;
      for (int t = 0; options.overlay_crop && t < static_cast<int>(ts.size()); ++t) {
        const std::vector<Eigen::Vector2d> p =
            HandPoints(cam, trial.keypoints, rec, obs, ts[t], c, lambda);
        points.insert(points.end(), p.begin(), p.end());
      }
      windows.push_back(HandWindow(points, cam.width(), cam.height(), s));
      if (options.overlay_crop && !windows.back().cropped) whole[c].push_back(what);
    }
    return windows;
  };
  auto frame_mosaic = [&](int t, const std::vector<OverlayWindow>& windows) {
    std::vector<cv::Mat> views;
    for (int c = 0; c < C; ++c) {
      const double time = t < static_cast<int>(obs.timestamps_s().size()) ? obs.timestamps_s()[t] : t;
      std::vector<std::string> caption = {trial.rig[c].name(), StrCat("frame ", t),
                                          StrCat("t=", FormatFixed(time, 2), " s"), method};
      if (options.overlay_crop && !windows[c].cropped)
        caption.push_back("no hand keypoint: whole frame");
      views.push_back(OverlayView(background.Frame(t, c), windows[c], trial.rig[c], trial.keypoints,
                                  rec, obs, t, c, lambda, caption));
    }
    return Mosaic(views);
  };
  const std::string sub =
      "overlays/" + SafeName(trial_id) + "__" + SafeName(task->detector) + "__" + SafeName(method);
  MakeDir(dir + "/" + sub);
  for (int t : frames) {
    char name[64];
    std::snprintf(name, sizeof name, "/frame_%06d.png", t);
    const std::string path = dir + "/" + sub + name;
    if (!cv::imwrite(path, frame_mosaic(t, windows_for({t}, StrCat("frame ", t))))) {
      HB_THROW(path, ": cannot write PNG");
    }
    summary->files.push_back(sub + name);
  }
  if (options.overlay_video) {
    const std::string path = dir + "/" + sub + "/overlay.avi";
    const double fps = obs.timestamps_s().size() >= 2
                           ? 1.0 / (obs.timestamps_s()[1] - obs.timestamps_s()[0]) / options.video_every_nth_frame
                           : 30.0 / options.video_every_nth_frame;
    std::vector<int> video_frames;
    for (int t = 0; t < T; t += options.video_every_nth_frame) video_frames.push_back(t);
    // One window per camera for the whole video, so that its frames keep one size.
    const std::vector<OverlayWindow> windows = windows_for(video_frames, "the video");
    cv::VideoWriter writer(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), std::max(1.0, fps),
                           MosaicSize(windows));
    if (!writer.isOpened()) HB_THROW(path, ": OpenCV cannot open an MJPG video writer");
    for (int t : video_frames) writer.write(frame_mosaic(t, windows));
    writer.release();
    summary->files.push_back(sub + "/overlay.avi");
    log << "report: overlay video of " << video_frames.size() << " frames x " << C << " cameras\n";
  }
  for (int c = 0; c < C; ++c) {
    if (!whole[c].empty()) {
      summary->notes.push_back(
          StrCat("overlays: camera '", trial.rig[c].name(),
                 "': no hand keypoint (projected or detected) inside the image in ",
                 Join(whole[c], ", "), ": drawn as the whole frame at 1/", s));
    }
    const std::string short_video = background.ShortVideoNote(trial, c);
    if (!short_video.empty()) summary->notes.push_back(short_video);
  }
  const std::string views =
      options.overlay_crop
          ? StrCat("each view cropped to the hand keypoints at full resolution (at most ",
                   kOverlayMaxViewPx, " px; docs/reports.md)")
          : StrCat("whole frames at 1/", s, " (--no-overlay-crop)");
  summary->notes.push_back(
      StrCat("overlays: trial ", trial_id, ", detector ", task->detector, ", method ", method, ", on ",
             background.description(), ", ", views,
             "; blue dots = the reconstruction's keypoints, "
             "white lines = skeleton edges, green crosses = detections with confidence > ",
             FormatDouble(ctx.config.confidence_threshold)));
}

}  // namespace report_command
}  // namespace hb
