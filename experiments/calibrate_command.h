#pragma once

// `handbench calibrate CONFIG.yaml -o OUT_DIR` (docs/calibration.md): reads the
// calibration config (core/calibration/config.h), detects or reads the board
// corners, calibrates (core/calibration/calibrate.h) and writes to OUT_DIR:
//   corners.vnl           the corners used (mrcal-calibrate-cameras reads it)
//   cameramodels/         one NAME.cameramodel per camera (mrcal)
//   calibration.toml      the rig (anipose / Pose2Sim; OpenCV and pinhole lens models only)
//   calibration.yml       the rig (OpenCV FileStorage)
//   report.md             diagnostics and warnings, with the figures:
//   residual_histograms.{png,svg}, residual_fields.{png,svg}, coverage.{png,svg}

#include <ostream>
#include <string>

#include "core/calibration/calibrate.h"

namespace hb {

// Prints progress, the per-camera summary and the warnings to `log`; returns
// the result. Throws hb::Error for config, input and calibration errors.
CalibrationResult RunCalibrate(const std::string& config_path, const std::string& out_dir,
                               std::ostream& log);

// The three diagnostic figures of report.md; returns their file names
// (relative to out_dir).
std::vector<std::string> WriteCalibrationFigures(const BoardObservations& observations,
                                                 const CalibrationResult& result,
                                                 const std::string& out_dir);

}  // namespace hb
