#pragma once

// Calibration diagnostics (docs/calibration.md "Diagnostics"): per camera the
// RMS and worst residual, outliers, corner coverage of the image and the spread
// of board tilts; plain-language warnings with advice; a Markdown report.

#include <string>
#include <vector>

#include "core/calibration/calibrate.h"

namespace hb {

// Thresholds of the warnings.
constexpr double kMinCoverage = 0.3;         // fraction of 10x10 image cells with a corner
constexpr double kRmsRatioWarning = 2.0;     // camera RMS / median camera RMS
constexpr double kMinTiltRangeDeg = 20;      // spread of board tilts over a camera's views
constexpr double kMaxOutlierFraction = 0.05;

// Markdown: summary, per-camera table, warnings, the seed's spanning tree;
// `figures` (relative paths) are linked under "Figures".
std::string CalibrationReportMarkdown(const BoardObservations& observations,
                                      const CalibrationResult& result,
                                      const std::vector<std::string>& figures = {});

namespace calibration_internal {
// Fills result->cameras and result->warnings from result->residuals (and
// result->uncertainty).
void FillDiagnostics(const BoardObservations& obs, const std::vector<std::vector<bool>>& usable,
                     const std::vector<std::vector<double>>& tilts_deg,
                     const DiagnosticsOptions& options, CalibrationResult* result);
// "the top-left corner", "the image centre", ... for a pixel of a w x h image.
std::string ImageRegionName(const Eigen::Vector2d& pixel, int width, int height);
}  // namespace calibration_internal

}  // namespace hb
