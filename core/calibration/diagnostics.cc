#include "core/calibration/diagnostics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "core/median.h"

namespace hb {

namespace calibration_internal {

namespace {

void AddWarnings(const BoardObservations& obs, const DiagnosticsOptions& options,
                 CalibrationResult* r) {
  std::vector<double> rms;
  for (const CameraFit& f : r->cameras) rms.push_back(f.rms_px);
  const double median_rms = MedianInPlace(&rms);
  for (const CameraFit& f : r->cameras) {
    if (f.coverage < kMinCoverage)
      r->warnings.push_back(StrCat(
          "camera ", f.name, ": the board's corners cover only ", std::lround(100 * f.coverage),
          "% of the image; its distortion is poorly determined near the edges. Record more "
          "views with the board near the image corners and edges."));
    if (r->cameras.size() > 1 && f.rms_px > kRmsRatioWarning * median_rms)
      r->warnings.push_back(StrCat(
          "camera ", f.name, ": RMS ", FormatDouble(std::round(f.rms_px * 1000) / 1000),
          " px is more than ", kRmsRatioWarning, "x the median of the cameras (",
          FormatDouble(std::round(median_rms * 1000) / 1000),
          " px). Check its focus and motion blur, that the lens model fits it, and that "
          "its frames are in sync with the others."));
    if (f.tilt_range_deg < kMinTiltRangeDeg)
      r->warnings.push_back(StrCat(
          "camera ", f.name, ": the board is seen at too few angles (tilts span ",
          std::lround(f.tilt_range_deg), " deg); focal length and distance are then confounded. "
          "Tilt the board by 30-45 deg towards and away from the camera."));
    if (f.corners > 0 && f.outliers > kMaxOutlierFraction * f.corners)
      r->warnings.push_back(StrCat("camera ", f.name, ": ", f.outliers, " of ", f.corners,
                                   " corners are outliers; check the detections (blur, "
                                   "reflections) and the board description."));
  }
  const ProjectionUncertainty& u = r->uncertainty;
  if (!u.skipped.empty() || u.cameras.size() != obs.cameras.size()) return;
  for (size_t c = 0; c < u.cameras.size(); ++c) {
    const CameraUncertainty& cu = u.cameras[c];
    if (!(cu.worst_px > options.uncertainty_warning_px)) continue;
    r->warnings.push_back(StrCat(
        "camera ", obs.cameras[c], ": its projection uncertainty at the working distance (",
        FormatDouble(std::round(u.distance_m * 100) / 100), " m) reaches ",
        FormatDouble(std::round(cu.worst_px * 100) / 100), " px (1-sigma) near ",
        ImageRegionName(cu.worst_pixel, obs.image_sizes[c].x(), obs.image_sizes[c].y()),
        " (", FormatDouble(std::round(cu.centre_px * 1000) / 1000),
        " px at the centre): from the calibration alone, a point seen there projects that "
        "uncertainly. Record more board views at about that distance with the board "
        "covering that part of the image, tilted 30-45 deg; more views overall shrink it "
        "everywhere. See the uncertainty heat map."));
  }
}

}  // namespace

std::string ImageRegionName(const Eigen::Vector2d& pixel, int width, int height) {
  const int col = std::clamp(static_cast<int>(3 * pixel.x() / width), 0, 2);
  const int row = std::clamp(static_cast<int>(3 * pixel.y() / height), 0, 2);
  static const char* kRows[] = {"top", "middle", "bottom"};
  static const char* kCols[] = {"left", "centre", "right"};
  if (row == 1 && col == 1) return "the image centre";
  if (row == 1) return StrCat("the ", kCols[col], " edge");
  if (col == 1) return StrCat("the ", kRows[row], " edge");
  return StrCat("the ", kRows[row], "-", kCols[col], " corner");
}

void FillDiagnostics(const BoardObservations& obs, const std::vector<std::vector<bool>>& usable,
                     const std::vector<std::vector<double>>& tilts_deg,
                     const DiagnosticsOptions& options, CalibrationResult* r) {
  const int C = obs.NumCameras();
  r->cameras.assign(C, CameraFit());
  std::vector<double> sum2(C, 0.0);
  std::vector<std::vector<bool>> cells(C, std::vector<bool>(100, false));
  for (const CornerResidual& e : r->residuals) {
    CameraFit& f = r->cameras[e.camera];
    ++f.corners;
    const int cx = std::clamp(static_cast<int>(10 * (e.pixel.x() + 0.5) / obs.image_sizes[e.camera].x()), 0, 9);
    const int cy = std::clamp(static_cast<int>(10 * (e.pixel.y() + 0.5) / obs.image_sizes[e.camera].y()), 0, 9);
    cells[e.camera][cy * 10 + cx] = true;
    if (e.outlier) {
      ++f.outliers;
      continue;
    }
    sum2[e.camera] += e.error_px.squaredNorm();
    f.worst_px = std::max(f.worst_px, e.error_px.norm());
  }
  for (int c = 0; c < C; ++c) {
    CameraFit& f = r->cameras[c];
    f.name = obs.cameras[c];
    f.views = static_cast<int>(std::count(usable[c].begin(), usable[c].end(), true));
    const int inliers = f.corners - f.outliers;
    f.rms_px = inliers > 0 ? std::sqrt(sum2[c] / (2.0 * inliers)) : 0;  // per coordinate, as mrcal
    f.coverage = std::count(cells[c].begin(), cells[c].end(), true) / 100.0;
    if (!tilts_deg[c].empty()) {
      const auto [lo, hi] = std::minmax_element(tilts_deg[c].begin(), tilts_deg[c].end());
      f.tilt_range_deg = *hi - *lo;
    }
  }
  AddWarnings(obs, options, r);
}

}  // namespace calibration_internal

std::string CalibrationReportMarkdown(const BoardObservations& obs, const CalibrationResult& r,
                                      const std::vector<std::string>& figures) {
  std::ostringstream os;
  char buf[256];
  os << "# Calibration report\n\n";
  os << "- board: " << obs.board.Describe() << "\n";
  os << "- lens model: " << (r.rig.empty() ? "" : r.rig[0].lens().Name()) << "\n";
  os << "- cameras: " << obs.NumCameras() << ", frames with a usable view: " << r.frames_used
     << " of " << obs.NumFrames() << "\n";
  std::snprintf(buf, sizeof(buf), "- RMS reprojection error (mrcal): %.3f px; outliers: %d\n",
                r.rms_px, r.outliers);
  os << buf;
  if (r.board_warp.size() == 2) {
    std::snprintf(buf, sizeof(buf), "- board warp (mrcal calobject_warp x2, y2): %.2f, %.2f mm\n",
                  r.board_warp[0] * 1e3, r.board_warp[1] * 1e3);
    os << buf;
  }
  os << "\n## Cameras\n\n";
  os << "| camera | views | corners | outliers | RMS px | worst px | coverage | tilt range deg "
        "| fx px | fy px | cx px | cy px |\n";
  os << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (size_t c = 0; c < r.cameras.size(); ++c) {
    const CameraFit& f = r.cameras[c];
    const std::vector<double>& in = r.rig[c].intrinsics();
    std::snprintf(buf, sizeof(buf),
                  "| %s | %d | %d | %d | %.3f | %.2f | %.0f%% | %.0f | %.1f | %.1f | %.1f | %.1f |\n",
                  f.name.c_str(), f.views, f.corners, f.outliers, f.rms_px, f.worst_px,
                  100 * f.coverage, f.tilt_range_deg, in[0], in[1], in[2], in[3]);
    os << buf;
  }
  os << "\n## Projection uncertainty\n\n";
  const ProjectionUncertainty& u = r.uncertainty;
  if (!u.computed()) {
    os << "Not computed: " << u.skipped << ".\n";
  } else {
    char text[1024];
    std::snprintf(text, sizeof(text),
                  "mrcal's method: the observed corner noise (%.3f px, the standard deviation of "
                  "the inlier residuals) propagated through the solve (%d state variables) to "
                  "the projection of a point %.3f m from the camera (the working distance), "
                  "1-sigma in the worst direction.\n\n",
                  u.observed_sigma_px, u.num_states, u.distance_m);
    os << text;
    os << "| camera | centre px | worst px | worst at (u, v) px |\n|---|---:|---:|---|\n";
    for (size_t c = 0; c < u.cameras.size(); ++c) {
      const CameraUncertainty& cu = u.cameras[c];
      std::snprintf(buf, sizeof(buf), "| %s | %.3f | %.3f | (%.0f, %.0f) |\n",
                    obs.cameras[c].c_str(), cu.centre_px, cu.worst_px, cu.worst_pixel.x(),
                    cu.worst_pixel.y());
      os << buf;
    }
  }
  os << "\n## Warnings\n\n";
  if (r.warnings.empty()) os << "None.\n";
  for (const std::string& w : r.warnings) os << "- " << w << "\n";
  os << "\n## Seed: spanning tree of the camera graph\n\n";
  for (const auto& e : r.tree)
    os << "- " << obs.cameras[e[0]] << " -> " << obs.cameras[e[1]] << ": " << e[2]
       << " co-visible frames\n";
  if (!figures.empty()) {
    os << "\n## Figures\n\n";
    for (const std::string& f : figures) os << "![" << f << "](" << f << ")\n";
  }
  return os.str();
}

}  // namespace hb
