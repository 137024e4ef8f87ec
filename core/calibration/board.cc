#include "core/calibration/board.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <regex>
#include <sstream>

#include "core/calibration/aruco_adapter.h"
#include "core/error.h"
#include "core/text_file.h"

namespace hb {

const OptionFields<BoardOptions>& BoardOptions::Fields() {
  using O = BoardOptions;
  static const auto* f =
      &(*new OptionFields<O>("BoardOptions"))
           .Add("type", &O::type, "", "board kind", Rule::OneOf({"charuco", "checkerboard"}))
           // At most 1000 per side (a million corners): more is a typo, and
           // NumCorners() must not overflow.
           .Add("squares_x", &O::squares_x, "", "squares along the board's x (inner corners + 1)",
                Rule::Range(3, 1000))
           .Add("squares_y", &O::squares_y, "", "squares along the board's y (inner corners + 1)",
                Rule::Range(3, 1000))
           .Add("square_m", &O::square_m, "m", "square side", Rule::Positive())
           .Add("marker_m", &O::marker_m, "m", "(charuco) marker side, < square_m",
                Rule::Positive())
           .Add("dictionary", &O::dictionary, "", "(charuco) OpenCV predefined ArUco dictionary",
                Rule::OneOf(ArucoDictionaryNames()));
  return *f;
}

void BoardOptions::Check() const {
  Fields().Check(*this);
  if (IsCharuco() && !(marker_m < square_m))
    HB_THROW("BoardOptions::marker_m = ", FormatDouble(marker_m),
             ". Violated constraint: marker_m < square_m (", FormatDouble(square_m), ")");
}

std::vector<Eigen::Vector3d> BoardOptions::Corners() const {
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < CornersY(); ++i)
    for (int j = 0; j < CornersX(); ++j) out.emplace_back(j * square_m, i * square_m, 0.0);
  return out;
}

std::string BoardOptions::Describe() const {
  return StrCat(squares_x, "x", squares_y, " ", type, " board (", CornersX(), "x", CornersY(),
                " inner corners, ", FormatDouble(square_m * 1000), " mm squares)");
}

int BoardView::Count() const {
  return static_cast<int>(
      std::count_if(grid.begin(), grid.end(), [](const Eigen::Vector3d& p) { return p.z() > 0; }));
}

void BoardObservations::CheckConsistent() const {
  board.Check();
  if (cameras.empty()) HB_THROW("board observations: no cameras");
  if (image_sizes.size() != cameras.size() || views.size() != cameras.size())
    HB_THROW("board observations: ", cameras.size(), " cameras but ", image_sizes.size(),
             " image sizes and ", views.size(), " view lists");
  for (size_t c = 0; c < cameras.size(); ++c) {
    if (views[c].size() != frame_names.size())
      HB_THROW("board observations: camera ", cameras[c], " has ", views[c].size(),
               " frames, expected ", frame_names.size());
    for (const BoardView& v : views[c])
      if (!v.empty() && static_cast<int>(v.grid.size()) != board.NumCorners())
        HB_THROW("board observations: camera ", cameras[c], " has a view of ", v.grid.size(),
                 " corners; the ", board.Describe(), " has ", board.NumCorners());
  }
}

// ---------------------------------------------------------------------------
// corners.vnl
// ---------------------------------------------------------------------------

std::string CornersVnlGlob(const std::string& camera) { return "frame*-" + camera + ".png"; }

void WriteCornersVnl(const BoardObservations& obs, const std::string& path) {
  obs.CheckConsistent();
  std::ostringstream os;
  os << "# filename x y level\n";
  char buf[96];
  for (int f = 0; f < obs.NumFrames(); ++f) {
    for (int c = 0; c < obs.NumCameras(); ++c) {
      const BoardView& v = obs.views[c][f];
      if (v.empty()) continue;
      const std::string name = "frame" + obs.frame_names[f] + "-" + obs.cameras[c] + ".png";
      for (const Eigen::Vector3d& p : v.grid) {
        if (p.z() > 0) {
          const int level = static_cast<int>(std::lround(-std::log2(p.z())));
          std::snprintf(buf, sizeof(buf), " %.6f %.6f %d\n", p.x(), p.y(), std::max(level, 0));
          os << name << buf;
        } else {
          os << name << " - - -\n";
        }
      }
    }
  }
  WriteTextFileAtomically(path, os.str());
}

namespace {

std::regex GlobRegex(const std::string& glob) {
  std::string re;
  for (char ch : glob) {
    if (ch == '*') re += "(.*)";
    else if (ch == '?') re += ".";
    else if (std::string("\\^$.|+()[]{}").find(ch) != std::string::npos) re += std::string("\\") + ch;
    else re += ch;
  }
  return std::regex(re);
}

struct VnlImage {
  std::string filename;
  int line = 0;
  std::vector<Eigen::Vector3d> rows;
};

Eigen::Vector3d ParseVnlRow(const std::vector<std::string>& fields, const std::string& where) {
  if (fields.size() != 2 && fields.size() != 3)
    HB_THROW(where, ": expected 'filename x y [level]', got ", fields.size() + 1, " columns");
  if (fields[0] == "-" || fields[1] == "-") return Eigen::Vector3d(-1, -1, -1);
  double x = 0, y = 0;
  try {
    x = std::stod(fields[0]);
    y = std::stod(fields[1]);
  } catch (const std::exception&) {
    HB_THROW(where, ": x and y must be numbers or '-', got '", fields[0], " ", fields[1], "'");
  }
  double weight = 1;
  if (fields.size() == 3) {
    if (fields[2] == "-") return Eigen::Vector3d(-1, -1, -1);
    double level = 0;
    try {
      level = std::stod(fields[2]);
    } catch (const std::exception&) {
      HB_THROW(where, ": level must be a number or '-', got '", fields[2], "'");
    }
    if (level < 0) return Eigen::Vector3d(-1, -1, -1);
    weight = std::pow(2.0, -std::floor(level));
  }
  if (x < 0 || y < 0) return Eigen::Vector3d(-1, -1, -1);
  return Eigen::Vector3d(x, y, weight);
}

std::vector<VnlImage> ReadVnlImages(const std::string& path) {
  std::istringstream in(ReadTextFile(path));
  std::vector<VnlImage> images;
  std::string text;
  int n = 0;
  while (std::getline(in, text)) {
    ++n;
    std::istringstream ls(text);
    std::string filename;
    if (!(ls >> filename) || filename[0] == '#') continue;
    std::vector<std::string> fields;
    for (std::string s; ls >> s;) fields.push_back(s);
    if (images.empty() || images.back().filename != filename) images.push_back({filename, n, {}});
    images.back().rows.push_back(ParseVnlRow(fields, StrCat(path, ":", n)));
  }
  return images;
}

// Frame names in order: numerically when all are digits, else as text.
bool FrameNameLess(const std::string& a, const std::string& b) {
  const auto digits = [](const std::string& s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  if (digits(a) && digits(b) && a.size() != b.size()) return a.size() < b.size();
  return a < b;
}

}  // namespace

BoardObservations ReadCornersVnl(const std::string& path, const BoardOptions& board,
                                 const std::vector<std::string>& cameras,
                                 const std::vector<std::string>& globs,
                                 const std::vector<Eigen::Vector2i>& image_sizes) {
  board.Check();
  if (globs.size() != cameras.size())
    HB_THROW(path, ": ", cameras.size(), " cameras but ", globs.size(), " filename globs");
  std::vector<std::regex> res;
  for (const std::string& g : globs) res.push_back(GlobRegex(g));
  // frame name -> camera -> view
  std::map<std::string, std::map<int, BoardView>, decltype(&FrameNameLess)> frames(&FrameNameLess);
  for (VnlImage& image : ReadVnlImages(path)) {
    for (size_t c = 0; c < cameras.size(); ++c) {
      std::smatch m;
      if (!std::regex_match(image.filename, m, res[c])) continue;
      const std::string frame = m.size() > 1 ? m[1].str() : image.filename;
      BoardView view;
      if (image.rows.size() == static_cast<size_t>(board.NumCorners())) {
        view.grid = std::move(image.rows);
      } else if (!(image.rows.size() == 1 && image.rows[0].z() <= 0)) {
        HB_THROW(path, ":", image.line, ": image ", image.filename, " has ", image.rows.size(),
                 " corner rows; the ", board.Describe(), " has ", board.NumCorners(),
                 " (or one '- - -' row when the board was not found)");
      }
      frames[frame][static_cast<int>(c)] = std::move(view);
      break;
    }
  }
  BoardObservations out;
  out.board = board;
  out.cameras = cameras;
  out.image_sizes = image_sizes;
  out.views.resize(cameras.size());
  for (auto& [name, per_camera] : frames) {
    out.frame_names.push_back(name);
    for (size_t c = 0; c < cameras.size(); ++c) {
      auto it = per_camera.find(static_cast<int>(c));
      out.views[c].push_back(it == per_camera.end() ? BoardView{} : std::move(it->second));
    }
  }
  out.CheckConsistent();
  return out;
}

}  // namespace hb
