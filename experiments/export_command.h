#pragma once

// `handbench export RESULTS.h5 -o DIR`: a run's reconstructions in the formats
// biomechanists open elsewhere (docs/export.md):
//   DIR/<trial>/<detector>/<method>.trc   keypoint trajectories (OpenSim TRC)
//   DIR/<trial>/<detector>/<method>.mot   joint angles (OpenSim motion file),
//                                          for methods that fit a model
//   DIR/<trial>/ground_truth.trc / .mot   synthetic trials
//   DIR/reconstructions.csv               one row per frame x keypoint x
//                                          detector x method (tidy)

#include <ostream>
#include <string>
#include <vector>

#include "core/data.h"

namespace hb {

struct ExportOptions {
  // Any of "trc", "mot", "csv".
  std::vector<std::string> formats = {"trc", "mot", "csv"};
  // TRC axes: "opensim" = OpenSim's Y-up from handbench's Z-up world,
  // (X, Y, Z)_trc = (Y, Z, X)_world (as Pose2Sim writes); "world" = as stored.
  std::string axes = "opensim";
  std::string trc_units = "mm";  // "m" or "mm"
  // Only these trials / detectors / methods ("" = all); a name the file does
  // not hold is an error listing the names it holds.
  std::string trial;
  std::string detector;
  std::string method;
};

// An OpenSim motion file (.mot, "Coordinates" header, inDegrees=yes): the
// hinge coordinates in degrees, slides and free-joint positions in metres,
// one row per frame. Coordinates in `leave_out` are not written. Rotation-
// vector components (ball and free joints) are not OpenSim coordinates and
// are left out too; their names are appended to `left_out`. Unobserved
// coordinates (joint determinacy kUnobserved) are left out likewise.
struct MotCoordinates {
  std::vector<std::string> names;      // [Q]
  std::vector<CoordinateKind> kinds;   // [Q]
  std::vector<Determinacy> determinacy;  // [Q] or empty (= all determined)
  std::vector<double> values;          // [T][Q], SI (rad, m)
};
void WriteMot(const MotCoordinates& coordinates, const std::vector<double>& times_s,
              const std::string& name, const std::string& path,
              std::vector<std::string>* left_out);

// Writes the files above; one line per file written (and per coordinate
// left out, with why) to `log`. Throws hb::Error naming the file, option or
// value on a bad option, a results file without reconstructions, or a
// reconstruction whose sizes do not match its trial.
void ExportResults(const std::string& results_path, const std::string& out_dir,
                   const ExportOptions& options, std::ostream& log);

}  // namespace hb
