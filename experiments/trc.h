#pragma once

// TRC marker files (OpenSim / Pose2Sim): a tab-separated text format.
//   line 1: PathFileType  4  (X/Y/Z)  <name>
//   line 2: DataRate CameraRate NumFrames NumMarkers Units OrigDataRate ...
//   line 3: their values (Units "m" or "mm")
//   line 4: Frame#  Time  <marker>  (two empty cells)  <marker> ...
//   line 5: (empty) (empty) X1 Y1 Z1 X2 Y2 Z2 ...
//   then one row per frame: frame number, time in seconds, X Y Z per marker;
//   empty cells (or nan) are missing markers.
// Read for comparisons against other tools (docs/recordings.md), e.g.
// Pose2Sim's own triangulation of its demo; written by `handbench export`
// (docs/export.md) for OpenSim and other tools.

#include <string>
#include <vector>

#include "core/data.h"

namespace hb {

struct TrcData {
  double data_rate_hz = 0;
  std::string units;                 // as written ("m" or "mm")
  std::vector<std::string> markers;  // M names, file order
  std::vector<int> frame_numbers;    // [T], as written (Pose2Sim counts from 1)
  std::vector<double> times_s;       // [T]
  Points3D points;                   // [T][M] in the file's axes, metres; NaN where missing
};

// Throws hb::Error naming the file and line for a malformed header, unknown
// units, a row with the wrong number of cells or a cell that is not a number,
// and a frame count different from the header's NumFrames.
TrcData ReadTrc(const std::string& path);

// Writes `trc` to `path` (atomically) in the layout above, coordinates in
// trc.units ("m" or "mm"; the points are metres), one row per frame with
// trc.frame_numbers and trc.times_s; NaN coordinates are written as empty
// cells (OpenSim's missing marker). `name` is line 1's file name field.
// CameraRate and OrigDataRate are DataRate; OrigDataStartFrame is the first
// frame number and OrigNumFrames the frame count. Throws hb::Error for units
// other than m / mm, marker names with tabs or line breaks, sizes that do not
// match, and when the file cannot be written.
void WriteTrc(const TrcData& trc, const std::string& name, const std::string& path);

// The inverse of Pose2SimTrcToWorld: a Z-up world's points in OpenSim's
// Y-up axes, (X, Y, Z)_trc = (Y, Z, X)_world (a rotation, right-handed).
Points3D WorldToOpenSimTrc(const Points3D& world_points);

// Pose2Sim writes TRC in OpenSim's Y-up axes from its Z-up world:
// (X, Y, Z)_trc = (Y, Z, X)_world. This returns the points in that Z-up world.
Points3D Pose2SimTrcToWorld(const Points3D& trc_points);

}  // namespace hb
