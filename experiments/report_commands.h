#pragma once

// Library side of `handbench report RESULTS.h5 -o DIR` (docs/reports.md): the
// paper's Table II (Markdown, LaTeX, CSV), the figures (GC curve with a 95%
// CI across subjects, joint angles over time, metrics against a swept
// detector setting; PNG and SVG) and the reprojection overlays (PNG frames
// and an MJPG video), with an index DIR/README.md of what was written.
//
// The comparison (baseline, tests) and the row/column order come from the
// experiment config recorded in the file's /meta; options override them.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/config.h"
#include "core/data.h"
#include "core/keypoint_set.h"
#include "results/plot.h"
#include "results/report.h"

namespace hb {

struct ReportOptions {
  std::string out_dir;               // created if missing
  // The comparison; "" / empty = the config's compare block. The table is
  // table2.{md,tex,csv} for the factor "method", else
  // comparison_<factor>.{md,tex,csv}. A factor other than the recorded one
  // needs its own baseline.
  std::string factor;                // method, detector or a sweep axis path
  std::string baseline;              // a level of the factor
  std::vector<std::string> tests;    // paired_t, wilcoxon, bootstrap
  std::string correction;            // holm or none
  std::vector<std::string> metrics;  // task metric names (results/report.h MetricColumn)
  // Joint-angle figure (paper Fig. 4): trial ("" = the first trial id),
  // detector ("" = the first detector label) and joints (coordinate names).
  std::string angles_trial;
  std::string angles_detector;
  std::vector<std::string> joints = {"pronation",         "thumb_mcp_flexion",
                                     "index_mcp_flexion", "middle_mcp_flexion",
                                     "ring_mcp_flexion",  "little_mcp_flexion"};
  // Reprojection overlays (paper Fig. 3).
  bool overlays = true;
  std::string overlay_trial;       // "" = the first trial id
  std::string overlay_detector;    // "" = the first detector label
  std::string overlay_method;      // "" = the first compared (non-baseline) method
  std::vector<int> overlay_frames;  // PNG frames; empty = first, middle and last
  // Each view cropped to the hand's keypoints at full resolution
  // (HandWindow); false = every view is the whole frame at 1/overlay_scale_down.
  bool overlay_crop = true;
  int overlay_scale_down = 4;       // whole-frame views = camera image / this
  bool overlay_video = true;        // also an MJPG .avi of every video_every_nth frame
  int video_every_nth_frame = 10;
  bool render = true;  // synthetic trials: render the ground-truth pose (EGL); false = blank frames
  // File name of the index in out_dir (results/published/ keeps a hand-written
  // README.md and uses "index.md").
  std::string index_name = "README.md";
  // Throws hb::Error naming a non-positive scale or frame step, a negative
  // frame, or an index name with a '/'.
  void Check() const;
};

// What a report wrote (paths relative to out_dir) and what it could not do.
struct ReportSummary {
  std::vector<std::string> files;
  std::vector<std::string> notes;
};

// Fig. 5 for one detector: the GC curve of every method of `curves` on it,
// in `methods` order (colour k = methods[k]). A method with at least
// kMinGroupsForBand subjects gets its mean and the 95% t band across
// subjects; one with fewer gets its mean and, with 2 or more trials, each
// trial's curve as a thin line and no band, and the note says so. The one
// panel has no series when no method has a curve on the detector.
Figure GcCurveFigure(const std::vector<GcCurveSummary>& curves, const std::string& detector,
                     const std::vector<std::string>& methods, const std::string& lambda_text);

// Reprojection overlay views (docs/reports.md, "Reprojection overlays").
// The camera pixels a view shows, columns [x, x + width) and rows
// [y, y + height), and the size it is drawn at.
struct OverlayWindow {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
  int out_width = 0;
  int out_height = 0;
  bool cropped = false;  // false: the whole frame (cropping off, or no hand keypoint in the view)
};
// The hand crop: the bounding box of the points, its larger side s grown by
// kOverlayCropMargin x s on every side, made a square of side
// max((1 + 2 kOverlayCropMargin) s, kOverlayMinCropPx) (cut to the image
// where the image is smaller), centred on the box and shifted to lie inside
// the image; drawn at full resolution, scaled down only to make its larger
// side kOverlayMaxViewPx.
constexpr double kOverlayCropMargin = 0.25;
constexpr int kOverlayMinCropPx = 320;
constexpr int kOverlayMaxViewPx = 800;
// The crop around `points` (camera pixels; non-finite ones and ones outside
// the image are ignored) in an image_width x image_height camera image; with
// no point left, WholeFrameWindow(image_width, image_height, scale_down).
OverlayWindow HandWindow(const std::vector<Eigen::Vector2d>& points, int image_width,
                         int image_height, int scale_down);
// The whole image at 1/scale_down (at least 1 x 1 px), cropped = false.
OverlayWindow WholeFrameWindow(int image_width, int image_height, int scale_down);
// The hand keypoints (keypoints.hand_indices()) of camera c at frame t that a
// view draws: the reconstruction's points projected through the camera, and
// the detections with confidence > lambda. Camera pixels.
std::vector<Eigen::Vector2d> HandPoints(const Camera& camera, const KeypointSet& keypoints,
                                        const Reconstruction& rec, const Observations2D& obs, int t,
                                        int c, double lambda);
// One camera's overlay view: `frame` (BGR, the camera's size; or already
// out_width x out_height for a whole-frame window; empty = a blank grey
// frame) cut to `window`, resized to its output size, with the
// reconstruction (blue dots, white skeleton edges), the detections with
// confidence > lambda (green crosses) and `caption` (parts joined by two
// spaces, wrapped to the view width) drawn on it. Size out_width x out_height.
cv::Mat OverlayView(const cv::Mat& frame, const OverlayWindow& window, const Camera& camera,
                    const KeypointSet& keypoints, const Reconstruction& rec,
                    const Observations2D& obs, int t, int c, double lambda,
                    const std::vector<std::string>& caption);

// What a results file's recorded experiment config (its /meta `config`,
// `meta`) says about the comparison and the report's order; all optional: a
// file written without a config gives these defaults and reports with
// options given explicitly. `tests` is CompareOptions' default when the
// config has a compare block without tests, empty without a compare block.
// Throws hb::Error for a config that is not YAML (naming the file).
struct RecordedConfig {
  ConfigNode root;
  std::string factor = "method";
  std::string baseline;
  std::vector<std::string> tests;
  std::string correction = "holm";
  std::vector<std::string> metrics;
  std::vector<std::string> methods;    // the methods' names, in order
  std::vector<std::string> detectors;  // the detectors' names, in order
  double confidence_threshold = 0.5;   // metrics.confidence_threshold
};
RecordedConfig ReadRecordedConfig(const ResultFile& file, const RunMetadata& meta);

// The stem of the table files a report (and `handbench compare`) writes:
// "table2" for the factor "method" (Table II), else "comparison_" +
// IdentifierKey(factor) ("comparison_detector",
// "comparison_data_anatomy_variation").
std::string ReportTableStem(const std::string& factor);

// Writes the whole report. Throws hb::Error for an unreadable results file
// (naming it), a baseline or method not in the file (naming the known ones),
// an unknown trial, detector, method or joint named in the options (listing
// the known ones), or an unwritable output directory.
ReportSummary WriteReport(const std::string& results_path, const ReportOptions& options,
                          std::ostream& log);

// Only the three table files (table2.md/.tex/.csv) into out_dir, for the
// regeneration of results/published/; same errors.
ReportSummary WriteReportTables(const std::string& results_path, const ReportOptions& options,
                                std::ostream& log);

}  // namespace hb
