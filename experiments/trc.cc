#include "experiments/trc.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "core/input_limits.h"
#include "core/text_file.h"

namespace hb {

namespace {

std::vector<std::string> SplitTabs(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::stringstream ss(line);
  while (std::getline(ss, cell, '\t')) {
    while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
    cells.push_back(cell);
  }
  return cells;
}

double Cell(const std::string& text, const std::string& where) {
  if (text.empty() || text == "nan" || text == "NaN")
    return std::numeric_limits<double>::quiet_NaN();
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) HB_THROW(where, ": '", text, "' is not a number");
  return v;
}

}  // namespace

TrcData ReadTrc(const std::string& path) {
  std::ifstream in(path);
  if (!in) HB_THROW(path, ": cannot open TRC file");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  if (lines.size() < 5)
    HB_THROW(path, ": a TRC file has 5 header lines, this one has ", lines.size(), " lines");
  if (lines[0].rfind("PathFileType", 0) != 0)
    HB_THROW(path, ":1: a TRC file starts with PathFileType");
  const std::vector<std::string> keys = SplitTabs(lines[1]);
  const std::vector<std::string> values = SplitTabs(lines[2]);
  TrcData trc;
  int num_frames = -1, num_markers = -1;
  for (size_t i = 0; i < keys.size() && i < values.size(); ++i) {
    const std::string where = StrCat(path, ":3: ", keys[i]);
    if (keys[i] == "DataRate") trc.data_rate_hz = Cell(values[i], where);
    // Checked: casting 1e12 or NaN to int is undefined.
    if (keys[i] == "NumFrames")
      num_frames = static_cast<int>(ParseIntegerOrThrow(values[i], 0, kMaxFrameId, where));
    if (keys[i] == "NumMarkers")
      num_markers = static_cast<int>(
          ParseIntegerOrThrow(values[i], 1, std::numeric_limits<int>::max(), where));
    if (keys[i] == "Units") trc.units = values[i];
  }
  if (num_frames < 0 || num_markers < 1 || trc.units.empty())
    HB_THROW(path, ":2-3: the header needs NumFrames, NumMarkers and Units");
  double scale;
  if (trc.units == "m")
    scale = 1;
  else if (trc.units == "mm")
    scale = 1e-3;
  else
    HB_THROW(path, ":3: Units = '", trc.units, "' (known: m, mm)");
  const std::vector<std::string> names = SplitTabs(lines[3]);
  for (size_t i = 2; i < names.size(); ++i)
    if (!names[i].empty()) trc.markers.push_back(names[i]);
  if (static_cast<int>(trc.markers.size()) != num_markers)
    HB_THROW(path, ":4: ", trc.markers.size(), " marker names, NumMarkers says ", num_markers);
  std::vector<std::vector<double>> rows;
  for (size_t l = 5; l < lines.size(); ++l) {
    if (lines[l].find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> cells = SplitTabs(lines[l]);
    const std::string where = StrCat(path, ":", l + 1);
    // Trailing empty cells of missing markers may be cut: pad.
    if (cells.size() < 2 || cells.size() > 2 + 3 * trc.markers.size())
      HB_THROW(where, ": ", cells.size(), " cells, expected ", 2 + 3 * trc.markers.size());
    std::vector<double> row(2 + 3 * trc.markers.size(), std::numeric_limits<double>::quiet_NaN());
    for (size_t i = 0; i < cells.size(); ++i)
      row[i] = Cell(cells[i], StrCat(where, ": column ", i + 1));
    rows.push_back(std::move(row));
  }
  if (static_cast<int>(rows.size()) != num_frames)
    HB_THROW(path, ": ", rows.size(), " frames, NumFrames says ", num_frames);
  trc.points = Points3D(num_frames, num_markers);
  for (int t = 0; t < num_frames; ++t) {
    trc.frame_numbers.push_back(static_cast<int>(rows[t][0]));
    trc.times_s.push_back(rows[t][1]);
    for (int m = 0; m < num_markers; ++m)
      trc.points.at(t, m) =
          scale * Eigen::Vector3d(rows[t][2 + 3 * m], rows[t][3 + 3 * m], rows[t][4 + 3 * m]);
  }
  return trc;
}

Points3D Pose2SimTrcToWorld(const Points3D& trc_points) {
  Points3D out(trc_points.num_frames(), trc_points.num_points());
  for (int t = 0; t < trc_points.num_frames(); ++t)
    for (int m = 0; m < trc_points.num_points(); ++m) {
      const Eigen::Vector3d p = trc_points.at(t, m);
      out.at(t, m) = Eigen::Vector3d(p.z(), p.x(), p.y());
    }
  return out;
}

void WriteTrc(const TrcData& trc, const std::string& name, const std::string& path) {
  double scale;
  if (trc.units == "m")
    scale = 1;
  else if (trc.units == "mm")
    scale = 1e3;
  else
    HB_THROW(path, ": TRC units '", trc.units, "' (known: m, mm)");
  const int num_frames = trc.points.num_frames();
  const int num_markers = trc.points.num_points();
  if (static_cast<int>(trc.markers.size()) != num_markers ||
      static_cast<int>(trc.frame_numbers.size()) != num_frames ||
      static_cast<int>(trc.times_s.size()) != num_frames)
    HB_THROW(path, ": ", trc.markers.size(), " marker names, ", trc.frame_numbers.size(),
             " frame numbers and ", trc.times_s.size(), " times for ", num_frames, " frames of ",
             num_markers, " markers");
  if (num_markers < 1) HB_THROW(path, ": a TRC file needs at least one marker");
  for (const std::string& m : trc.markers)
    if (m.empty() || m.find_first_of("\t\r\n") != std::string::npos)
      HB_THROW(path, ": marker name '", m, "' is empty or holds a tab or line break");
  std::ostringstream out;
  out.precision(17);
  out << "PathFileType\t4\t(X/Y/Z)\t" << name << "\n";
  out << "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t"
         "OrigDataStartFrame\tOrigNumFrames\n";
  const int first_frame = num_frames > 0 ? trc.frame_numbers[0] : 1;
  out << trc.data_rate_hz << "\t" << trc.data_rate_hz << "\t" << num_frames << "\t"
      << num_markers << "\t" << trc.units << "\t" << trc.data_rate_hz << "\t" << first_frame
      << "\t" << num_frames << "\n";
  out << "Frame#\tTime";
  for (const std::string& m : trc.markers) out << "\t" << m << "\t\t";
  out << "\n\t";
  for (int m = 1; m <= num_markers; ++m) out << "\tX" << m << "\tY" << m << "\tZ" << m;
  out << "\n";
  for (int t = 0; t < num_frames; ++t) {
    out << trc.frame_numbers[t] << "\t" << trc.times_s[t];
    for (int m = 0; m < num_markers; ++m) {
      const Eigen::Vector3d p = trc.points.at(t, m);
      for (int k = 0; k < 3; ++k) {
        out << "\t";
        if (std::isfinite(p[k])) out << scale * p[k];
      }
    }
    out << "\n";
  }
  WriteTextFileAtomically(path, out.str());
}

Points3D WorldToOpenSimTrc(const Points3D& world_points) {
  Points3D out(world_points.num_frames(), world_points.num_points());
  for (int t = 0; t < world_points.num_frames(); ++t)
    for (int m = 0; m < world_points.num_points(); ++m) {
      const Eigen::Vector3d p = world_points.at(t, m);
      out.at(t, m) = Eigen::Vector3d(p.y(), p.z(), p.x());
    }
  return out;
}

}  // namespace hb
