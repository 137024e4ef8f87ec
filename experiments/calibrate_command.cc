#include "experiments/calibrate_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "core/calibration/config.h"
#include "core/calibration/diagnostics.h"
#include "core/error.h"
#include "core/rig_io.h"
#include "core/text_file.h"
#include "experiments/yaml_config.h"
#include "results/plot.h"

namespace hb {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Figure PerCameraFigure(const std::string& title, int cameras) {
  Figure fig;
  fig.title = title;
  fig.columns = std::min(cameras, 4);
  const int rows = (cameras + fig.columns - 1) / fig.columns;
  fig.width_px = 300 * fig.columns;
  fig.height_px = 60 + 260 * rows;
  return fig;
}

// A panel over camera c's image: u right, -v up (image v grows downwards, so
// the picture is upright); series y values must be -v.
Panel ImagePanel(const BoardObservations& obs, int c, std::string title) {
  Panel p;
  p.title = std::move(title);
  p.x_axis = {"u (px)", 0.0, static_cast<double>(obs.image_sizes[c].x()), std::nullopt};
  p.y_axis = {"-v (px)", -static_cast<double>(obs.image_sizes[c].y()), 0.0, std::nullopt};
  p.legend = "none";
  return p;
}

// Histogram of the inlier residual norms per camera (counts per 0.05 px bin, as a step line).
Figure HistogramFigure(const BoardObservations& obs, const CalibrationResult& r) {
  Figure fig = PerCameraFigure("Reprojection error per camera (inliers)", obs.NumCameras());
  double hi = 0;
  for (const CornerResidual& e : r.residuals)
    if (!e.outlier) hi = std::max(hi, e.error_px.norm());
  const int bins = 30;
  const double width = std::max(hi, 1e-3) / bins;
  for (int c = 0; c < obs.NumCameras(); ++c) {
    std::vector<double> counts(bins, 0);
    for (const CornerResidual& e : r.residuals)
      if (e.camera == c && !e.outlier)
        counts[std::min(bins - 1, static_cast<int>(e.error_px.norm() / width))] += 1;
    Series s;
    s.color = PaletteColor(c);
    for (int b = 0; b < bins; ++b) {
      s.x.insert(s.x.end(), {b * width, (b + 1) * width});
      s.y.insert(s.y.end(), {counts[b], counts[b]});
    }
    Panel p;
    p.title = obs.cameras[c];
    p.x_axis.label = "error (px)";
    p.y_axis.label = "corners";
    p.legend = "none";
    p.series.push_back(std::move(s));
    fig.panels.push_back(std::move(p));
  }
  return fig;
}

// Residual vectors over the image (scaled so that the largest is 5% of the width), per camera.
Figure FieldFigure(const BoardObservations& obs, const CalibrationResult& r) {
  Figure fig = PerCameraFigure("Reprojection error vectors over the image (scaled)", obs.NumCameras());
  for (int c = 0; c < obs.NumCameras(); ++c) {
    double worst = 1e-9;
    for (const CornerResidual& e : r.residuals)
      if (e.camera == c && !e.outlier) worst = std::max(worst, e.error_px.norm());
    const double scale = 0.05 * obs.image_sizes[c].x() / worst;
    Series s;
    s.color = PaletteColor(c);
    s.line_width_px = 1;
    for (const CornerResidual& e : r.residuals) {
      if (e.camera != c || e.outlier) continue;
      s.x.insert(s.x.end(), {e.pixel.x(), e.pixel.x() + scale * e.error_px.x(), kNaN});
      s.y.insert(s.y.end(), {-e.pixel.y(), -e.pixel.y() - scale * e.error_px.y(), kNaN});
    }
    Panel p = ImagePanel(obs, c, obs.cameras[c]);
    char note[96];
    std::snprintf(note, sizeof(note), "longest arrow = %.2f px", worst);
    p.note = note;
    p.series.push_back(std::move(s));
    fig.panels.push_back(std::move(p));
  }
  return fig;
}

// Every observed corner per camera (outliers in a second colour).
Figure CoverageFigure(const BoardObservations& obs, const CalibrationResult& r) {
  Figure fig = PerCameraFigure("Board corners seen per camera", obs.NumCameras());
  for (int c = 0; c < obs.NumCameras(); ++c) {
    Series in, out;
    in.label = "inlier";
    out.label = "outlier";
    in.color = PaletteColor(0);
    out.color = PaletteColor(5);
    in.markers = out.markers = true;
    for (const CornerResidual& e : r.residuals) {
      if (e.camera != c) continue;
      Series& s = e.outlier ? out : in;
      s.x.insert(s.x.end(), {e.pixel.x(), kNaN});
      s.y.insert(s.y.end(), {-e.pixel.y(), kNaN});
    }
    Panel p = ImagePanel(obs, c, obs.cameras[c] + " (" +
                                     std::to_string(std::lround(100 * r.cameras[c].coverage)) +
                                     "% of cells)");
    p.series.push_back(std::move(in));
    if (!out.x.empty()) p.series.push_back(std::move(out));
    fig.panels.push_back(std::move(p));
  }
  return fig;
}

// Per camera, the 1-sigma projection uncertainty at the working distance over
// the image: one colour scale for all cameras (the last panel) from 0 to the
// largest value, clamped at 3 px (mrcal-show-projection-uncertainty's default
// --cbmax) so that a few extrapolated image corners do not darken the rest.
Figure UncertaintyFigure(const BoardObservations& obs, const CalibrationResult& r) {
  const ProjectionUncertainty& u = r.uncertainty;
  char title[160];
  std::snprintf(title, sizeof(title),
                "Projection uncertainty (1-sigma, worst direction) at %.2f m, mrcal's method",
                u.distance_m);
  Figure fig = PerCameraFigure(title, obs.NumCameras() + 1);
  double top = 0;
  for (const CameraUncertainty& c : u.cameras) top = std::max(top, c.worst_px);
  top = top > 0 ? std::min(top, 3.0) : 1;
  for (int c = 0; c < obs.NumCameras(); ++c) {
    const CameraUncertainty& cu = u.cameras[c];
    Panel p = ImagePanel(obs, c, obs.cameras[c]);
    HeatMap& h = p.heat_map;
    h.nx = cu.grid_x;
    h.ny = cu.grid_y;
    h.x_min = 0;
    h.x_max = obs.image_sizes[c].x() - 1.0;
    h.y_min = -(obs.image_sizes[c].y() - 1.0);  // -v: heat-map row 0 is the image's last row
    h.y_max = 0;
    for (int j = cu.grid_y - 1; j >= 0; --j)
      for (int i = 0; i < cu.grid_x; ++i) h.values.push_back(cu.grid_px[j * cu.grid_x + i]);
    h.v_min = 0;
    h.v_max = top;
    Series worst;
    worst.color = Color{1, 0.2, 0.2};
    worst.markers = true;
    worst.x = {cu.worst_pixel.x()};
    worst.y = {-cu.worst_pixel.y()};
    p.series.push_back(std::move(worst));
    char note[120];
    std::snprintf(note, sizeof(note), "centre %.3f px, worst %.3f px (red dot)", cu.centre_px,
                  cu.worst_px);
    p.note = note;
    fig.panels.push_back(std::move(p));
  }
  Panel scale;
  scale.title = "colour scale (yellow: this or more)";
  scale.x_axis = {"", 0.0, 1.0, 1.0};
  scale.y_axis = {"1-sigma (px)", 0.0, top, std::nullopt};
  scale.legend = "none";
  scale.heat_map.nx = 2;
  scale.heat_map.ny = 64;
  scale.heat_map.y_max = top;
  for (int j = 0; j < 64; ++j) scale.heat_map.values.insert(scale.heat_map.values.end(), 2, top * j / 63);
  scale.heat_map.v_max = top;
  fig.panels.push_back(std::move(scale));
  return fig;
}

void PrintSummary(const CalibrationResult& r, std::ostream& log) {
  char buf[200];
  std::snprintf(buf, sizeof(buf), "RMS reprojection error %.3f px, %d outlier corners, %d frames\n",
                r.rms_px, r.outliers, r.frames_used);
  log << buf;
  for (const CameraFit& f : r.cameras) {
    std::snprintf(buf, sizeof(buf),
                  "  %-12s %4d views  RMS %.3f px  worst %.2f px  outliers %d  coverage %.0f%%\n",
                  f.name.c_str(), f.views, f.rms_px, f.worst_px, f.outliers, 100 * f.coverage);
    log << buf;
  }
  const ProjectionUncertainty& u = r.uncertainty;
  if (u.computed()) {
    std::snprintf(buf, sizeof(buf),
                  "projection uncertainty (mrcal's method, 1-sigma) at %.2f m, corner noise %.3f "
                  "px:\n",
                  u.distance_m, u.observed_sigma_px);
    log << buf;
    for (size_t c = 0; c < u.cameras.size(); ++c) {
      std::snprintf(buf, sizeof(buf), "  %-12s centre %.3f px  worst %.3f px at (%.0f, %.0f)\n",
                    r.cameras[c].name.c_str(), u.cameras[c].centre_px, u.cameras[c].worst_px,
                    u.cameras[c].worst_pixel.x(), u.cameras[c].worst_pixel.y());
      log << buf;
    }
  } else {
    log << "projection uncertainty not computed: " << u.skipped << "\n";
  }
  for (const std::string& w : r.warnings) log << "warning: " << w << "\n";
}

}  // namespace

std::vector<std::string> WriteCalibrationFigures(const BoardObservations& obs,
                                                 const CalibrationResult& r,
                                                 const std::string& out_dir) {
  std::vector<std::string> names;
  std::vector<std::pair<std::string, Figure>> figures = {
      {"residual_histograms", HistogramFigure(obs, r)},
      {"residual_fields", FieldFigure(obs, r)},
      {"coverage", CoverageFigure(obs, r)}};
  if (r.uncertainty.computed() && r.uncertainty.cameras.size() == obs.cameras.size())
    figures.emplace_back("uncertainty", UncertaintyFigure(obs, r));
  for (const auto& [stem, fig] : figures) {
    WriteFigure(fig, (fs::path(out_dir) / stem).string());
    names.push_back(stem + ".png");
  }
  return names;
}

CalibrationResult RunCalibrate(const std::string& config_path, const std::string& out_dir,
                               std::ostream& log) {
  const CalibrationConfig config = ParseCalibrationConfig(
      LoadYamlFile(config_path), fs::path(config_path).parent_path().string());
  const BoardObservations obs = LoadBoardObservations(config, &log);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (!fs::is_directory(out_dir)) HB_THROW(out_dir, ": cannot create the output directory");
  if (config.corners.empty()) WriteCornersVnl(obs, (fs::path(out_dir) / "corners.vnl").string());
  const CalibrationResult r = Calibrate(obs, config.solve, config.diagnostics);
  WriteRig(r.rig, (fs::path(out_dir) / "cameramodels").string(), RigFormat::kMrcal);
  std::vector<std::string> written = {"cameramodels/"};
  const LensModel& lens = r.rig[0].lens();
  if (lens.IsOpenCv() || lens.IsPinhole()) {
    WriteRig(r.rig, (fs::path(out_dir) / "calibration.toml").string(), RigFormat::kToml);
    written.push_back("calibration.toml");
  } else {
    log << "calibration.toml not written: it holds OpenCV's lens models only, not "
        << lens.Name() << "\n";
  }
  WriteRig(r.rig, (fs::path(out_dir) / "calibration.yml").string(), RigFormat::kOpenCvYaml);
  written.push_back("calibration.yml");
  written.push_back("report.md");
  const std::vector<std::string> figures = WriteCalibrationFigures(obs, r, out_dir);
  WriteTextFileAtomically((fs::path(out_dir) / "report.md").string(),
                          CalibrationReportMarkdown(obs, r, figures));
  PrintSummary(r, log);
  log << "wrote " << out_dir << "/{" << Join(written, ", ") << "}\n";
  return r;
}

}  // namespace hb
