// The `precomputed` detector's CSV reader (detectors/precomputed_internal.h):
// one or more files of rows frame,camera,keypoint,u,v,confidence.

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "core/error.h"
#include "core/input_limits.h"
#include "detectors/precomputed_internal.h"
#include "detectors/tool_formats.h"

namespace hb::precomputed_internal {

namespace fs = std::filesystem;

namespace {

std::string_view Trim(std::string_view s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

// The comma-separated cells of a line, trimmed, into `out` (views into line;
// a trailing comma gives a last empty cell).
void SplitComma(std::string_view line, std::vector<std::string_view>* out) {
  out->clear();
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      if (start < line.size() || (!line.empty() && line.back() == ',')) out->push_back(Trim(line.substr(start)));
      return;
    }
    out->push_back(Trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

// `where()` names the file and line, built only for an error.
template <typename Where>
double CsvNumber(std::string_view cell, const Where& where, const char* column) {
  if (cell.empty() || cell == "nan" || cell == "NaN" || cell == "NAN") return kNaN;
  double v = 0;
  const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
  if (ec == std::errc() && end == cell.data() + cell.size()) return v;
  // What from_chars does not take but strtod does ("+1.5", hex floats, a
  // value out of range): the slow path decides.
  const std::string copy(cell);
  char* stop = nullptr;
  v = std::strtod(copy.c_str(), &stop);
  if (stop != copy.c_str() + copy.size())
    HB_THROW(where(), ": column ", column, " = '", copy, "' is not a number");
  return v;
}

template <typename Where>
int64_t CsvFrame(std::string_view cell, const Where& where) {
  int64_t v = 0;
  const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
  if (ec == std::errc() && end == cell.data() + cell.size() && v >= 0 && v <= kMaxFrameId) return v;
  return ParseIntegerOrThrow(cell, 0, kMaxFrameId, where() + ": frame", "a frame index");
}

// One camera's rows as read: a person per frame id, and which of its
// keypoints have a row (a second row for one is an error).
struct CsvCamera {
  std::map<long long, size_t> index;  // frame id -> position in persons
  std::vector<Person> persons;
  std::vector<std::vector<uint8_t>> seen;
  long long last_frame = -1;  // rows mostly come in frame order: the last one's position
  size_t last_index = 0;
  size_t At(long long frame, size_t num_keypoints) {
    if (frame == last_frame) return last_index;
    auto [it, added] = index.emplace(frame, persons.size());
    if (added) {
      persons.emplace_back(num_keypoints, Detection2D{kNaN, kNaN, 0.0});
      seen.emplace_back(num_keypoints, 0);
    }
    last_frame = frame;
    last_index = it->second;
    return last_index;
  }
};

// The header's columns (the last of a repeated name counts), their positions.
struct CsvColumns {
  size_t frame = 0, camera = 0, keypoint = 0, u = 0, v = 0, confidence = 0;
  size_t count = 0;  // distinct names in the header
};

CsvColumns ReadCsvHeader(const std::vector<std::string_view>& cells, std::string_view line,
                         const std::string& where) {
  std::map<std::string_view, size_t> col;
  for (size_t i = 0; i < cells.size(); ++i) col[cells[i]] = i;
  const std::vector<std::string> needed = {"frame", "camera", "keypoint", "u", "v", "confidence"};
  for (const std::string& n : needed)
    if (!col.count(n))
      HB_THROW(where, ": the header '", std::string(line), "' lacks the column '", n,
               "' (needed: ", Join(needed, ","), ")");
  CsvColumns c;
  c.frame = col["frame"];
  c.camera = col["camera"];
  c.keypoint = col["keypoint"];
  c.u = col["u"];
  c.v = col["v"];
  c.confidence = col["confidence"];
  c.count = col.size();
  return c;
}

// The rows of one CSV file into `cams`.
void ReadCsvFile(const std::string& file, const Rig& rig,
                 const std::vector<std::string>& file_keypoints,
                 const std::unordered_map<std::string_view, size_t>& keypoint_index,
                 std::vector<CsvCamera>* cams) {
  std::error_code ec;
  if (fs::is_directory(file, ec))
    HB_THROW("precomputed: CSV file ", file, ": is a directory, expected a file");
  std::ifstream in(file);
  if (!in) HB_THROW("precomputed: cannot open CSV file ", file, ParentListing(file));
  const std::vector<std::string> names = rig.Names();
  std::string line;
  int line_no = 0;
  std::optional<CsvColumns> col;
  std::vector<std::string_view> cells;
  const auto where = [&] { return StrCat(file, ":", line_no); };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // A UTF-8 byte-order mark (spreadsheet programs write one).
    if (line_no == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    const std::string_view t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    SplitComma(t, &cells);
    if (!col) {
      col = ReadCsvHeader(cells, t, where());
      continue;
    }
    if (cells.size() != col->count)
      HB_THROW(where(), ": ", cells.size(), " columns, the header has ", col->count);
    const long long frame = CsvFrame(cells[col->frame], where);
    const std::string_view camera = cells[col->camera];
    size_t c = 0;
    while (c < names.size() && names[c] != camera) ++c;
    if (c == names.size())
      HB_THROW(where(), ": ", UnknownNameMessage("camera", camera, names), " (the rig's cameras)");
    const std::string_view kp = cells[col->keypoint];
    const auto kit = keypoint_index.find(kp);
    if (kit == keypoint_index.end())
      HB_THROW(where(), ": ", UnknownNameMessage("keypoint", kp, file_keypoints));
    const size_t j = kit->second;
    CsvCamera& cam = (*cams)[c];
    const size_t i = cam.At(frame, file_keypoints.size());
    if (cam.seen[i][j])
      HB_THROW(where(), ": a second row for frame ", frame, ", camera ", camera, ", keypoint ", kp);
    cam.seen[i][j] = 1;
    const double u = CsvNumber(cells[col->u], where, "u");
    const double v = CsvNumber(cells[col->v], where, "v");
    double conf = CsvNumber(cells[col->confidence], where, "confidence");
    if (std::isnan(conf)) conf = 0;
    if (conf < 0 || conf > 1)
      HB_THROW(where(), ": confidence = ", cells[col->confidence], " is outside [0, 1]");
    cam.persons[i][j] = DetectionOrMissing(u, v, conf);
  }
  if (!col)
    HB_THROW(file, ": empty CSV file (needs the header frame,camera,keypoint,u,v,confidence)");
}

}  // namespace

std::vector<CameraFrames> ReadCsv(const std::vector<std::string>& files, const Rig& rig,
                                  const std::vector<std::string>& file_keypoints) {
  const size_t C = rig.size();
  std::unordered_map<std::string_view, size_t> keypoint_index;
  for (size_t j = 0; j < file_keypoints.size(); ++j) keypoint_index.emplace(file_keypoints[j], j);
  std::vector<CsvCamera> cams(C);
  for (const std::string& file : files) ReadCsvFile(file, rig, file_keypoints, keypoint_index, &cams);
  std::vector<CameraFrames> out(C);
  for (size_t c = 0; c < C; ++c) {
    if (cams[c].persons.empty())
      HB_THROW("precomputed: ", Join(files, ", "), " has no rows for camera '", rig[c].name(), "'");
    for (const auto& [t, i] : cams[c].index) {
      out[c].ids.push_back(t);
      out[c].persons.push_back({std::move(cams[c].persons[i])});
    }
  }
  return out;
}

}  // namespace hb::precomputed_internal
