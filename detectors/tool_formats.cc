#include "detectors/tool_formats.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>

#include "core/error.h"
#include "core/hdf5_io.h"
#include "core/input_limits.h"

namespace hb {

namespace {

using namespace h5;  // NOLINT(build/namespaces): the toolkit of this file

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using Points = std::vector<Detection2D>;

bool AnyPoint(const Points& p) {
  return std::any_of(p.begin(), p.end(), [](const Detection2D& d) { return !d.IsMissing(); });
}

Handle OpenReadOnly(const std::string& path, const std::string& what) {
  Silence();
  std::ifstream probe(path);
  if (!probe) HB_THROW(path, ": cannot open the ", what, " (no such file, or unreadable)");
  if (H5Fis_hdf5(path.c_str()) <= 0) HB_THROW(path, ": not an HDF5 file (expected a ", what, ")");
  return Handle(Checked(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), path, "opening it"),
                H5Fclose);
}

// ---- SLEAP ------------------------------------------------------------------------

// An integer or boolean (h5py: an enum of int8) dataset as 0/1 flags.
std::vector<uint8_t> ReadFlags(hid_t file, const std::string& name, std::vector<hsize_t>* dims,
                               const std::string& path) {
  Handle ds = OpenDataset(file, name, path);
  *dims = ShapeOf(ds.get(), name, path);
  Handle type(H5Dget_type(ds.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls == H5T_INTEGER) {
    const std::vector<int64_t> v = ReadDataset<int64_t>(file, name, dims, path);
    std::vector<uint8_t> out(v.size());
    for (size_t i = 0; i < v.size(); ++i) out[i] = v[i] != 0;
    return out;
  }
  if (cls != H5T_ENUM || H5Tget_size(type.get()) != 1)
    HB_THROW(path, ": dataset '", name, "' is neither integer nor boolean");
  size_t n = 1;
  for (hsize_t d : *dims) n *= d;
  std::vector<uint8_t> out(n);
  Handle native(H5Tget_native_type(type.get(), H5T_DIR_ASCEND), H5Tclose);
  if (n > 0)
    CheckedStatus(H5Dread(ds.get(), native.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), path,
                  "reading " + name);
  for (uint8_t& f : out) f = f != 0;
  return out;
}

}  // namespace

Detection2D DetectionOrMissing(double u, double v, double confidence) {
  if (!(confidence > 0) || !std::isfinite(u) || !std::isfinite(v)) return {kNaN, kNaN, 0.0};
  return {u, v, confidence};
}

ToolCameraFile ReadSleapAnalysisFile(const std::string& path, bool clip_scores) {
  Handle file = OpenReadOnly(path, "SLEAP analysis HDF5 file");
  for (const char* name : {"tracks", "node_names", "track_occupancy"})
    if (H5Lexists(file.get(), name, H5P_DEFAULT) <= 0)
      HB_THROW(path, ": no dataset '", name,
               "': not a SLEAP analysis file (it needs tracks, node_names and track_occupancy; "
               "SLEAP writes them with sleap-convert --format analysis)");
  ToolCameraFile out;
  out.keypoints = ReadStringDataset(file.get(), "node_names", path);
  const hsize_t N = out.keypoints.size();
  if (N == 0) HB_THROW(path, ": node_names is empty");
  std::vector<hsize_t> dims;
  const std::vector<double> tracks = ReadDataset<double>(file.get(), "tracks", &dims, path);
  if (dims.size() != 4)
    HB_THROW(path, ": dataset 'tracks' has shape ", ShapeText(dims),
             ", expected (tracks, 2, nodes, frames) as SLEAP writes it");
  // SLEAP's default (transposed for MATLAB) is (tracks, 2, nodes, frames).
  bool transposed = dims[1] == 2 && dims[2] == N;
  const bool untransposed_fits = dims[2] == 2 && dims[1] == N;
  if (!transposed && !untransposed_fits)
    HB_THROW(path, ": dataset 'tracks' has shape ", ShapeText(dims), ", expected (tracks, 2, ", N,
             ", frames) or (frames, ", N, ", 2, tracks) for the ", N, " node_names");
  if (transposed && untransposed_fits) {
    // 2 nodes: (a, 2, 2, b) is both layouts. SLEAP's track_names (one per
    // track) tells them apart when a != b; else SLEAP's own layout, noted.
    std::vector<std::string> track_names;
    if (H5Lexists(file.get(), "track_names", H5P_DEFAULT) > 0)
      track_names = ReadStringDataset(file.get(), "track_names", path);
    const hsize_t n = track_names.size();
    if (n == dims[3] && n != dims[0]) {
      transposed = false;
    } else if (!(n == dims[0] && n != dims[3])) {
      out.notes.push_back(StrCat(
          path, ": dataset 'tracks' has shape ", ShapeText(dims), ": with 2 node_names, SLEAP's layout (",
          dims[0], " tracks, 2, 2 nodes, ", dims[3], " frames) and the untransposed one (", dims[0],
          " frames, 2 nodes, 2, ", dims[3], " tracks) cannot be told apart",
          track_names.empty() ? " (no track_names)" : " (track_names does not decide)",
          "; read as SLEAP writes it"));
    }
  }
  const hsize_t K = transposed ? dims[0] : dims[3], T = transposed ? dims[3] : dims[0];
  const auto xy = [&](hsize_t k, hsize_t a, hsize_t n, hsize_t t) {
    return transposed ? tracks[((k * 2 + a) * N + n) * T + t] : tracks[((t * N + n) * 2 + a) * K + k];
  };
  std::vector<hsize_t> odims;
  const std::vector<uint8_t> occupancy = ReadFlags(file.get(), "track_occupancy", &odims, path);
  const std::vector<hsize_t> want_o =
      transposed ? std::vector<hsize_t>{T, K} : std::vector<hsize_t>{K, T};
  ExpectDims(odims, want_o, path, "track_occupancy");
  std::vector<double> scores;
  if (H5Lexists(file.get(), "point_scores", H5P_DEFAULT) > 0) {
    std::vector<hsize_t> sdims;
    scores = ReadDataset<double>(file.get(), "point_scores", &sdims, path);
    ExpectDims(sdims, transposed ? std::vector<hsize_t>{K, N, T} : std::vector<hsize_t>{T, N, K},
               path, "point_scores");
  } else {
    out.notes.push_back(StrCat(path, ": no point_scores (a file of user labels): confidence 1"));
  }
  int clipped = 0;
  for (hsize_t t = 0; t < T; ++t) {
    out.ids.push_back(static_cast<long long>(t));
    std::vector<Points> persons;
    for (hsize_t k = 0; k < K; ++k) {
      if (!occupancy[transposed ? t * K + k : k * T + t]) continue;
      Points p(N);
      for (hsize_t n = 0; n < N; ++n) {
        double s = scores.empty() ? 1.0 : scores[transposed ? (k * N + n) * T + t : (t * N + n) * K + k];
        if (std::isnan(s)) s = 0;
        if (s > 1 && clip_scores) {
          s = 1;
          ++clipped;
        }
        if (s < 0 || s > 1)
          HB_THROW(path, ": point_scores of frame ", t, ", node ", out.keypoints[n], ", track ", k,
                   " = ", s, " is outside [0, 1] (clip_scores: true clips scores above 1)");
        p[n] = DetectionOrMissing(xy(k, 0, n, t), xy(k, 1, n, t), s);
      }
      if (AnyPoint(p)) persons.push_back(std::move(p));
    }
    out.persons.push_back(std::move(persons));
  }
  if (clipped > 0)
    out.notes.push_back(StrCat(path, ": ", clipped, " point scores above 1 clipped to 1"));
  return out;
}

// ---- DeepLabCut -------------------------------------------------------------------

namespace {

// Columns (x, y, likelihood) of one (individual, bodypart), in file order.
struct DlcColumns {
  std::vector<std::string> bodyparts;    // unique, in order of appearance
  std::vector<std::string> individuals;  // "" for single-animal files
  // [individual][bodypart] -> first of its three columns (-1: none).
  std::vector<std::vector<int>> first;
  bool has_single = false;  // a multi-animal file's "single" individual was left out
};

// From the column tuples (scorer, [individual,] bodypart, coord).
DlcColumns MakeDlcColumns(const std::vector<std::vector<std::string>>& cols,
                          const std::string& where) {
  DlcColumns out;
  if (cols.empty() || cols.size() % 3 != 0)
    HB_THROW(where, ": ", cols.size(),
             " data columns; DeepLabCut writes three (x, y, likelihood) per bodypart");
  const size_t levels = cols[0].size();
  if (levels != 3 && levels != 4)
    HB_THROW(where, ": ", levels,
             " column levels; DeepLabCut writes (scorer, bodyparts, coords) or (scorer, "
             "individuals, bodyparts, coords)");
  std::vector<std::pair<std::string, std::string>> groups;  // (individual, bodypart)
  for (size_t i = 0; i < cols.size(); i += 3) {
    const std::string ind = levels == 4 ? cols[i][1] : "";
    const std::string part = cols[i][levels - 2];
    static const char* kCoords[] = {"x", "y", "likelihood"};
    for (size_t a = 0; a < 3; ++a) {
      const std::vector<std::string>& c = cols[i + a];
      if (c.size() != levels || c[levels - 1] != kCoords[a] || c[levels - 2] != part ||
          (levels == 4 && c[1] != ind))
        HB_THROW(where, ": data column ", i + a, " is (", Join(c, ", "), "), expected coord '",
                 kCoords[a], "' of bodypart '", part, "'",
                 levels == 4 ? StrCat(" of individual '", ind, "'") : std::string(),
                 " (DeepLabCut writes x, y, likelihood per bodypart)");
    }
    if (levels == 4 && ind == "single") {
      out.has_single = true;
      continue;
    }
    if (std::find(out.individuals.begin(), out.individuals.end(), ind) == out.individuals.end())
      out.individuals.push_back(ind);
    if (std::find(out.bodyparts.begin(), out.bodyparts.end(), part) == out.bodyparts.end())
      out.bodyparts.push_back(part);
    groups.emplace_back(ind, part);
  }
  out.first.assign(out.individuals.size(), std::vector<int>(out.bodyparts.size(), -1));
  for (size_t i = 0, g = 0; i < cols.size(); i += 3) {
    const std::string ind = levels == 4 ? cols[i][1] : "";
    if (levels == 4 && ind == "single") continue;
    const size_t a = std::find(out.individuals.begin(), out.individuals.end(), groups[g].first) -
                     out.individuals.begin();
    const size_t b = std::find(out.bodyparts.begin(), out.bodyparts.end(), groups[g].second) -
                     out.bodyparts.begin();
    if (out.first[a][b] >= 0)
      HB_THROW(where, ": bodypart '", groups[g].second, "'",
               levels == 4 ? StrCat(" of individual '", ind, "'") : std::string(),
               " appears twice in the columns");
    out.first[a][b] = static_cast<int>(i);
    ++g;
  }
  return out;
}

// One frame's persons from its data row (values in column order).
std::vector<Points> DlcPersons(const DlcColumns& cols, const double* row,
                               const std::string& where) {
  std::vector<Points> persons;
  for (size_t a = 0; a < cols.individuals.size(); ++a) {
    Points p(cols.bodyparts.size(), Detection2D{kNaN, kNaN, 0.0});
    for (size_t b = 0; b < cols.bodyparts.size(); ++b) {
      const int i = cols.first[a][b];
      if (i < 0) continue;
      double c = row[i + 2];
      if (std::isnan(c)) c = 0;
      if (c < 0 || c > 1)
        HB_THROW(where, ": likelihood of bodypart '", cols.bodyparts[b], "' = ", c,
                 " is outside [0, 1]");
      p[b] = DetectionOrMissing(row[i], row[i + 1], c);
    }
    if (AnyPoint(p)) persons.push_back(std::move(p));
  }
  return persons;
}

ToolCameraFile DlcFile(const DlcColumns& cols, const std::vector<long long>& index,
                       const std::vector<double>& values, const std::string& path) {
  ToolCameraFile out;
  out.keypoints = cols.bodyparts;
  const size_t ncols = index.empty() ? 0 : values.size() / index.size();
  std::vector<std::pair<long long, size_t>> order;
  for (size_t r = 0; r < index.size(); ++r) order.emplace_back(index[r], r);
  std::sort(order.begin(), order.end());
  for (size_t i = 0; i < order.size(); ++i) {
    if (i > 0 && order[i].first == order[i - 1].first)
      HB_THROW(path, ": frame ", order[i].first, " appears twice in the index");
    out.ids.push_back(order[i].first);
    out.persons.push_back(DlcPersons(cols, values.data() + order[i].second * ncols,
                                     StrCat(path, ": frame ", order[i].first)));
  }
  if (out.ids.empty()) HB_THROW(path, ": no frames");
  if (cols.has_single)
    out.notes.push_back(StrCat(path, ": the unique bodyparts of individual 'single' left out"));
  if (cols.individuals.size() > 1)
    out.notes.push_back(StrCat(path, ": individuals ", Join(cols.individuals, ", ")));
  return out;
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted) {
      if (ch == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (ch == '"') {
        quoted = false;
      } else {
        out.back() += ch;
      }
    } else if (ch == '"') {
      quoted = true;
    } else if (ch == ',') {
      out.emplace_back();
    } else {
      out.back() += ch;
    }
  }
  return out;
}

double DlcNumber(const std::string& cell, const std::string& where) {
  if (cell.empty() || cell == "nan" || cell == "NaN") return kNaN;
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (end != cell.c_str() + cell.size() || !std::isfinite(v))
    HB_THROW(where, ": '", cell, "' is not a number");
  return v;
}

}  // namespace

ToolCameraFile ReadDlcCsvFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) HB_THROW(path, ": cannot open the DeepLabCut CSV file (no such file, or unreadable)");
  std::vector<std::vector<std::string>> header;  // rows scorer, [individuals,] bodyparts, coords
  std::vector<long long> index;
  std::vector<double> values;
  std::string line;
  int line_no = 0;
  size_t width = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    if (line.empty()) continue;
    const std::vector<std::string> cells = SplitCsvLine(line);
    const std::string where = StrCat(path, ":", line_no);
    const bool in_header = header.empty() || header.back()[0] != "coords";
    if (in_header) {
      static const std::vector<std::string> kRows = {"scorer", "individuals", "bodyparts",
                                                     "coords"};
      const std::string& label = cells[0];
      const bool ok = header.empty() ? label == "scorer"
                                     : (label == "individuals" && header.size() == 1) ||
                                           label == "bodyparts" || label == "coords";
      if (!ok)
        HB_THROW(where, ": header row '", label, "', expected ",
                 header.empty() ? "'scorer'" : "'individuals', 'bodyparts' or 'coords'",
                 " (DeepLabCut's header rows: scorer, [individuals,] bodyparts, coords)");
      if (!header.empty() && cells.size() != header[0].size())
        HB_THROW(where, ": ", cells.size(), " cells, the scorer row has ", header[0].size());
      header.push_back(cells);
      width = cells.size();
      continue;
    }
    if (cells.size() != width)
      HB_THROW(where, ": ", cells.size(), " cells, the header has ", width);
    index.push_back(ParseIntegerOrThrow(cells[0], 0, kMaxFrameId, where + ": frame index",
                                        "a frame number (DeepLabCut's analysis index)"));
    for (size_t i = 1; i < cells.size(); ++i)
      values.push_back(DlcNumber(cells[i], StrCat(where, ", column ", i + 1)));
  }
  if (header.empty() || header.back()[0] != "coords")
    HB_THROW(path, ": no DeepLabCut header (rows scorer, [individuals,] bodyparts, coords)");
  if (header.size() == 4 && header[1][0] != "individuals")
    HB_THROW(path, ": the second of four header rows must be 'individuals'");
  std::vector<std::vector<std::string>> cols(width - 1);
  for (size_t i = 1; i < width; ++i)
    for (const auto& row : header) cols[i - 1].push_back(row[i]);
  return DlcFile(MakeDlcColumns(cols, path), index, values, path);
}

// ---- pickle (protocol 0) ------------------------------------------------------------

namespace {

struct PickleItem {
  enum Kind { kMark, kString, kList, kTuple } kind;
  std::string text;
  std::vector<PickleItem> items;
  size_t size = 1;   // items in this one, itself included
  size_t depth = 1;  // nesting: 1 for a string, 3 for a list of tuples of strings
};

// Bounds that a list of column-name tuples never reaches but a hostile pickle
// (a memo GET of a growing list, repeated) would pass exponentially fast.
constexpr size_t kMaxPickleItems = size_t{1} << 20;
constexpr size_t kMaxPickleDepth = 3;

PickleItem MakeContainer(PickleItem::Kind kind, std::vector<PickleItem> items,
                         const std::string& where) {
  PickleItem c{kind, "", std::move(items)};
  for (const PickleItem& i : c.items) {
    c.size += i.size;
    c.depth = std::max(c.depth, i.depth + 1);
  }
  if (c.depth > kMaxPickleDepth || c.size > kMaxPickleItems)
    HB_THROW(where, ": the pickle nests deeper than a list of tuples or holds more than ",
             kMaxPickleItems, " items");
  return c;
}

// raw-unicode-escape (Latin-1 bytes plus \uXXXX / \UXXXXXXXX) to UTF-8.
std::string RawUnicodeToUtf8(const std::string& s, const std::string& where) {
  std::string out;
  const auto put = [&](uint32_t cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  };
  for (size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = s[i];
    if (c == '\\' && i + 1 < s.size() && (s[i + 1] == 'u' || s[i + 1] == 'U')) {
      const size_t n = s[i + 1] == 'u' ? 4 : 8;
      if (i + 2 + n > s.size()) HB_THROW(where, ": truncated \\u escape in a pickled string");
      uint32_t cp = 0;
      for (size_t k = 0; k < n; ++k) {
        const char h = s[i + 2 + k];
        const int d = std::isdigit(static_cast<unsigned char>(h)) ? h - '0'
                      : (h >= 'a' && h <= 'f')                    ? h - 'a' + 10
                      : (h >= 'A' && h <= 'F')                    ? h - 'A' + 10
                                                                  : -1;
        if (d < 0) HB_THROW(where, ": bad \\u escape in a pickled string");
        cp = cp * 16 + static_cast<uint32_t>(d);
      }
      if (cp > 0x10FFFF) HB_THROW(where, ": bad code point in a pickled string");
      put(cp);
      i += 1 + n;
    } else {
      put(c);
    }
  }
  return out;
}

}  // namespace

std::vector<std::vector<std::string>> ParseProtocol0StringTuples(const std::string& pickle,
                                                                 const std::string& where) {
  std::vector<PickleItem> stack;
  std::map<long long, PickleItem> memo;
  size_t copied = 0;  // items copied by PUT and GET, bounded as a whole
  const auto count_copy = [&](const PickleItem& item) {
    copied += item.size;
    if (copied > kMaxPickleItems)
      HB_THROW(where, ": the pickle copies more than ", kMaxPickleItems,
               " items through its memo (not a list of column names)");
  };
  size_t i = 0;
  const auto read_line = [&]() {
    const size_t end = pickle.find('\n', i);
    if (end == std::string::npos) HB_THROW(where, ": truncated pickle");
    std::string s = pickle.substr(i, end - i);
    i = end + 1;
    return s;
  };
  const auto pop_to_mark = [&]() {
    std::vector<PickleItem> items;
    while (!stack.empty() && stack.back().kind != PickleItem::kMark) {
      items.insert(items.begin(), std::move(stack.back()));
      stack.pop_back();
    }
    if (stack.empty()) HB_THROW(where, ": malformed pickle (no mark)");
    stack.pop_back();
    return items;
  };
  const std::string unsupported =
      " (only protocol-0 pickles of a list of string tuples are read, as PyTables writes pandas' "
      "column names; save the DataFrame as CSV instead)";
  while (true) {
    if (i >= pickle.size()) HB_THROW(where, ": pickle without STOP", unsupported);
    const char op = pickle[i++];
    switch (op) {
      case '(':
        stack.push_back({PickleItem::kMark, "", {}});
        break;
      case 'l':
        stack.push_back(MakeContainer(PickleItem::kList, pop_to_mark(), where));
        break;
      case 't':
        stack.push_back(MakeContainer(PickleItem::kTuple, pop_to_mark(), where));
        break;
      case 'V':
        stack.push_back({PickleItem::kString, RawUnicodeToUtf8(read_line(), where), {}});
        break;
      case 'p': {
        const long long k = ParseIntegerOrThrow(read_line(), 0, 1 << 30, where, "a memo index");
        if (stack.empty()) HB_THROW(where, ": malformed pickle (PUT on an empty stack)");
        count_copy(stack.back());
        memo[k] = stack.back();
        break;
      }
      case 'g': {
        const long long k = ParseIntegerOrThrow(read_line(), 0, 1 << 30, where, "a memo index");
        const auto it = memo.find(k);
        if (it == memo.end()) HB_THROW(where, ": malformed pickle (GET of unknown memo ", k, ")");
        count_copy(it->second);
        stack.push_back(it->second);
        break;
      }
      case 'a': {
        if (stack.size() < 2 || stack[stack.size() - 2].kind != PickleItem::kList)
          HB_THROW(where, ": malformed pickle (APPEND without a list)");
        PickleItem v = std::move(stack.back());
        stack.pop_back();
        PickleItem& list = stack.back();
        list.size += v.size;
        list.depth = std::max(list.depth, v.depth + 1);
        if (list.depth > kMaxPickleDepth || list.size > kMaxPickleItems)
          HB_THROW(where, ": the pickle nests deeper than a list of tuples or holds more than ",
                   kMaxPickleItems, " items");
        list.items.push_back(std::move(v));
        break;
      }
      case '.': {
        if (stack.size() != 1 || stack[0].kind != PickleItem::kList)
          HB_THROW(where, ": the pickle is not one list", unsupported);
        std::vector<std::vector<std::string>> out;
        for (const PickleItem& t : stack[0].items) {
          if (t.kind != PickleItem::kTuple)
            HB_THROW(where, ": the pickled list holds a non-tuple", unsupported);
          std::vector<std::string> row;
          for (const PickleItem& s : t.items) {
            if (s.kind != PickleItem::kString)
              HB_THROW(where, ": a pickled tuple holds a non-string", unsupported);
            row.push_back(s.text);
          }
          out.push_back(std::move(row));
        }
        return out;
      }
      default:
        HB_THROW(where, ": pickle opcode '", std::string(1, op), "' at byte ", i - 1, unsupported);
    }
  }
}

// ---- DeepLabCut HDF5 (pandas "table" format) ------------------------------------------

ToolCameraFile ReadDlcH5File(const std::string& path) {
  Handle file = OpenReadOnly(path, "DeepLabCut HDF5 file");
  std::string key = "df_with_missing";
  if (!Exists(file.get(), "/" + key)) {
    const std::vector<std::string> keys = ChildNames(file.get(), "/", path);
    if (keys.size() != 1)
      HB_THROW(path, ": no key 'df_with_missing' (DeepLabCut's) and ", keys.size(),
               " keys (", Join(keys, ", "), "): expected one pandas DataFrame");
    key = keys[0];
  }
  const std::string table = "/" + key + "/table";
  if (!Exists(file.get(), table))
    HB_THROW(path, ": /", key, " has no 'table': not a pandas DataFrame in \"table\" format "
             "(DeepLabCut writes format=\"table\"; a \"fixed\" one can be saved as CSV instead)");
  Handle ds(Checked(H5Dopen2(file.get(), table.c_str(), H5P_DEFAULT), path, "opening " + table),
            H5Dclose);
  Handle ftype(H5Dget_type(ds.get()), H5Tclose);
  if (H5Tget_class(ftype.get()) != H5T_COMPOUND)
    HB_THROW(path, ": ", table, " is not a table of records");
  const int nmembers = H5Tget_nmembers(ftype.get());
  std::vector<std::string> members;
  for (int m = 0; m < nmembers; ++m) {
    char* name = H5Tget_member_name(ftype.get(), static_cast<unsigned>(m));
    members.emplace_back(name ? name : "");
    H5free_memory(name);
  }
  if (members != std::vector<std::string>{"index", "values_block_0"})
    HB_THROW(path, ": ", table, " has the columns (", Join(members, ", "),
             "), expected (index, values_block_0): one block of float values, as DeepLabCut "
             "writes");
  Handle vtype(H5Tget_member_type(ftype.get(), 1), H5Tclose);
  if (H5Tget_class(vtype.get()) != H5T_ARRAY || H5Tget_array_ndims(vtype.get()) != 1)
    HB_THROW(path, ": ", table, " values_block_0 is not an array of values");
  hsize_t ncols = 0;
  H5Tget_array_dims2(vtype.get(), &ncols);
  Handle base(H5Tget_super(vtype.get()), H5Tclose);
  if (H5Tget_class(base.get()) != H5T_FLOAT)
    HB_THROW(path, ": ", table, " values_block_0 does not hold floating-point values");
  const std::vector<hsize_t> dims = ShapeOf(ds.get(), table, path);
  if (dims.size() != 1) HB_THROW(path, ": ", table, " is not one-dimensional");
  const hsize_t rows = dims[0];
  if (ncols == 0 || rows > (hsize_t{1} << 31) / ncols)
    HB_THROW(path, ": ", table, " has ", rows, " rows of ", ncols, " values: not plausible");
  // Memory layout: int64 index, then ncols doubles.
  const size_t row_bytes = sizeof(int64_t) + ncols * sizeof(double);
  Handle mem(H5Tcreate(H5T_COMPOUND, row_bytes), H5Tclose);
  Handle marr(H5Tarray_create2(H5T_NATIVE_DOUBLE, 1, &ncols), H5Tclose);
  H5Tinsert(mem.get(), "index", 0, H5T_NATIVE_INT64);
  H5Tinsert(mem.get(), "values_block_0", sizeof(int64_t), marr.get());
  std::vector<unsigned char> buffer(std::max<size_t>(rows * row_bytes, 1));
  if (rows > 0)
    CheckedStatus(H5Dread(ds.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()), path,
                  "reading " + table);
  std::vector<long long> index(rows);
  std::vector<double> values(rows * ncols);
  for (hsize_t r = 0; r < rows; ++r) {
    int64_t id;
    std::memcpy(&id, buffer.data() + r * row_bytes, sizeof id);
    if (id < 0 || id > kMaxFrameId)
      HB_THROW(path, ": ", table, " row ", r, ": index ", id, " is not a frame number in [0, ",
               kMaxFrameId, "]");
    index[r] = id;
    std::memcpy(values.data() + r * ncols, buffer.data() + r * row_bytes + sizeof(int64_t),
                ncols * sizeof(double));
  }
  const std::string where = StrCat(path, ": ", table, " attribute values_block_0_kind");
  const std::vector<std::vector<std::string>> cols =
      ParseProtocol0StringTuples(ReadString(ds.get(), "values_block_0_kind", path), where);
  if (cols.size() != ncols)
    HB_THROW(where, ": ", cols.size(), " column names for ", ncols, " values per row");
  return DlcFile(MakeDlcColumns(cols, path), index, values, path);
}

}  // namespace hb
