// anipose / Pose2Sim calibration.toml (docs/rig_formats.md) and anipose's
// board description (ReadAniposeBoard, core/calibration/board.h). The only
// file that includes toml++.

#include <glog/logging.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <sstream>
#include <toml++/toml.h>
#include <utility>
#include <vector>

#include "core/calibration/aruco_adapter.h"
#include "core/calibration/board.h"
#include "core/error.h"
#include "core/input_limits.h"
#include "core/rig_toml.h"
#include "core/text_file.h"

namespace hb::rig_internal {
namespace {

// Keys of one camera table, as anipose and Pose2Sim write them.
const std::vector<std::string> kCameraKeys = {"name",     "size",        "matrix", "distortions",
                                              "rotation", "translation", "fisheye"};

std::string TypeName(const toml::node& node) { return StrCat(node.type()); }

// A finite number (TOML integer or float) at `field`.
double Number(const toml::node* node, const std::string& field) {
  if (!node) HB_THROW(field, ": missing");
  double value;
  if (const auto* i = node->as_integer()) {
    value = static_cast<double>(i->get());
  } else if (const auto* f = node->as_floating_point()) {
    value = f->get();
  } else {
    HB_THROW(field, ": expected a number, got a ", TypeName(*node));
  }
  if (!std::isfinite(value)) HB_THROW(field, " = ", value, " is not finite");
  return value;
}

// An array of numbers at `field`, of one of the lengths in `allowed` (any
// length when `allowed` is empty).
std::vector<double> Numbers(const toml::node* node, const std::string& field,
                            const std::vector<size_t>& allowed, const std::string& meaning) {
  if (!node) HB_THROW(field, ": missing (", meaning, ")");
  const toml::array* array = node->as_array();
  if (!array) HB_THROW(field, ": expected an array (", meaning, "), got a ", TypeName(*node));
  if (!allowed.empty() &&
      std::find(allowed.begin(), allowed.end(), array->size()) == allowed.end()) {
    std::vector<std::string> sizes;
    for (size_t n : allowed) sizes.push_back(std::to_string(n));
    HB_THROW(field, ": expected ", Join(sizes, " or "), " numbers (", meaning, "), got ",
             array->size());
  }
  std::vector<double> values;
  for (size_t i = 0; i < array->size(); ++i)
    values.push_back(Number(array->get(i), StrCat(field, "[", i, "]")));
  return values;
}

Camera ParseCamera(const std::string& key, const toml::table& table, const std::string& where) {
  for (auto&& [k, v] : table) {
    const std::string name(k.str());
    if (std::find(kCameraKeys.begin(), kCameraKeys.end(), name) == kCameraKeys.end())
      LOG(WARNING) << where << "." << name << ": unknown key, ignored (known: "
                   << Join(kCameraKeys, ", ") << ")";
  }

  // name: optional, defaults to the table's key.
  std::string name = key;
  if (const toml::node* n = table.get("name")) {
    const auto* s = n->as_string();
    if (!s) HB_THROW(where, ".name: expected a string, got a ", TypeName(*n));
    name = s->get();
  }

  if (const toml::node* n = table.get("fisheye")) {
    const auto* b = n->as_boolean();
    if (!b) HB_THROW(where, ".fisheye: expected true or false, got a ", TypeName(*n));
    if (b->get())
      HB_THROW(where, ".fisheye = true: fisheye (Kannala-Brandt, cv::fisheye) cameras are not "
               "supported: mrcal 2.2 has no such lens model. Calibrate with a mrcal model "
               "(e.g. LENSMODEL_OPENCV8 or LENSMODEL_SPLINED_STEREOGRAPHIC_...) instead");
  }

  const std::vector<double> size =
      Numbers(table.get("size"), where + ".size", {2}, "[width, height] in pixels");
  for (int i = 0; i < 2; ++i)
    if (size[i] != std::floor(size[i]) || size[i] < 1 || size[i] > kMaxImageSidePx)
      HB_THROW(where, ".size = [", size[0], ", ", size[1],
               "]: width and height must be positive whole numbers of pixels");

  // matrix: [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (mrcal's models have no skew).
  const toml::node* m = table.get("matrix");
  const std::string mfield = where + ".matrix";
  if (!m) HB_THROW(mfield, ": missing (3x3 camera matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]])");
  const toml::array* rows = m->as_array();
  if (!rows || rows->size() != 3)
    HB_THROW(mfield, ": expected 3 rows [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], got ",
             rows ? StrCat(rows->size(), " elements") : "a " + TypeName(*m));
  double K[3][3];
  for (int r = 0; r < 3; ++r) {
    const std::vector<double> row =
        Numbers(rows->get(r), StrCat(mfield, "[", r, "]"), {3}, "a row of the camera matrix");
    for (int c = 0; c < 3; ++c) K[r][c] = row[c];
  }
  if (K[0][1] != 0)
    HB_THROW(mfield, "[0][1] (skew) = ", K[0][1], ": must be 0 (mrcal's lens models have no skew)");
  if (K[1][0] != 0 || K[2][0] != 0 || K[2][1] != 0 || K[2][2] != 1)
    HB_THROW(mfield, ": expected [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], got last rows [", K[1][0],
             ", ", K[1][1], ", ", K[1][2], "], [", K[2][0], ", ", K[2][1], ", ", K[2][2], "]");

  // distortions: OpenCV's order (k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4]]]);
  // anipose's default fit writes k1 only.
  std::vector<double> dist =
      Numbers(table.get("distortions"), where + ".distortions", {0, 1, 4, 5, 8, 12},
              "OpenCV distortion coefficients k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4]]]");
  std::string lens_name = "LENSMODEL_PINHOLE";
  if (dist.size() == 1) dist.resize(4, 0.0);
  if (!dist.empty()) lens_name = StrCat("LENSMODEL_OPENCV", dist.size());

  const std::vector<double> r = Numbers(table.get("rotation"), where + ".rotation", {3},
                                        "Rodrigues vector of cam_from_world, radians");
  const std::vector<double> t = Numbers(table.get("translation"), where + ".translation", {3},
                                        "translation of cam_from_world, in [metadata].units "
                                        "(metres by default)");

  std::vector<double> intrinsics = {K[0][0], K[1][1], K[0][2], K[1][2]};
  intrinsics.insert(intrinsics.end(), dist.begin(), dist.end());
  try {
    return Camera(name, static_cast<int>(size[0]), static_cast<int>(size[1]),
                  LensModel::FromName(lens_name), std::move(intrinsics),
                  RigidTransform(Eigen::Vector3d(r[0], r[1], r[2]),
                                 Eigen::Vector3d(t[0], t[1], t[2])));
  } catch (const Error& e) {
    RethrowWithContext(where, e);
  }
}

// [metadata].units: "m", "cm" or "mm" ("" when absent).
std::string MetadataUnits(const toml::table& root, const std::string& source) {
  const toml::table* metadata = root["metadata"].as_table();
  const toml::node* node = metadata ? metadata->get("units") : nullptr;
  if (!node) return "";
  const auto* s = node->as_string();
  const std::vector<std::string> allowed = {"m", "cm", "mm"};
  if (!s || std::find(allowed.begin(), allowed.end(), s->get()) == allowed.end())
    HB_THROW(source, ":", node->source().begin.line,
             ": [metadata].units = ", s ? "\"" + s->get() + "\"" : "a " + TypeName(*node),
             ": expected \"m\", \"cm\" or \"mm\" (the unit of every camera's translation)");
  return s->get();
}

}  // namespace

Rig ParseTomlRig(std::string_view text, const std::string& source, std::string* units) {
  toml::table root;
  try {
    root = toml::parse(text, std::string_view(source));
  } catch (const toml::parse_error& e) {
    HB_THROW(source, ":", e.source().begin.line, ":", e.source().begin.column,
             ": TOML syntax error: ", e.description());
  }

  const std::string file_units = MetadataUnits(root, source);
  if (units) *units = file_units;

  // Cameras are the top-level tables other than [metadata], in file order
  // (toml++ keeps keys sorted; Pose2Sim reads them in file order).
  std::vector<std::pair<toml::source_index, Camera>> cameras;
  for (auto&& [k, v] : root) {
    const std::string key(k.str());
    if (key == "metadata") continue;
    const toml::table* table = v.as_table();
    if (!table && key == "units")
      HB_THROW(source, ":", v.source().begin.line,
               ": top-level key 'units': write it in the "
               "[metadata] table (units = \"mm\" under [metadata]), where anipose and Pose2Sim "
               "ignore it; at the top level they would take it for a camera");
    if (!table)
      HB_THROW(source, ": top-level key '", key, "' is a ", TypeName(v),
               "; expected a camera table [", key, "] (or [metadata])");
    cameras.emplace_back(v.source().begin.line,
                         ParseCamera(key, *table, StrCat(source, ": [", key, "]")));
  }
  if (cameras.empty())
    HB_THROW(source, ": no cameras: expected [cam_N] tables with name, size, matrix, "
             "distortions, rotation, translation");
  std::stable_sort(cameras.begin(), cameras.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Camera> ordered;
  for (auto& [line, camera] : cameras) ordered.push_back(std::move(camera));
  try {
    return Rig(std::move(ordered));
  } catch (const Error& e) {
    RethrowWithContext(source, e);
  }
}

namespace {

// A TOML float that reads back bit-identical, in its shortest form
// (toml++'s own writer always prints 17 digits: 532.97369384374997).
std::string Float(double v) {
  std::string s;
  for (int precision = 15; precision <= 17; ++precision) {
    std::ostringstream os;
    os << std::setprecision(precision) << v;
    s = os.str();
    if (std::strtod(s.c_str(), nullptr) == v) break;
  }
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string FloatArray(const std::vector<double>& values) {
  std::string s = "[";
  for (size_t i = 0; i < values.size(); ++i) s += (i ? ", " : " ") + Float(values[i]);
  return s + " ]";
}

}  // namespace

std::string FormatTomlRig(const Rig& rig, const std::string& destination) {
  if (rig.empty()) HB_THROW(destination, ": cannot write an empty rig");
  const int digits = static_cast<int>(std::to_string(rig.size()).size());
  std::ostringstream out;
  out << "# Camera rig written by handbench (docs/rig_formats.md): anipose/Pose2Sim layout.\n"
      << "# size = [width, height] px; matrix = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] px with\n"
      << "# pixel (0,0) at the centre of the top-left pixel; distortions in OpenCV's order;\n"
      << "# rotation (Rodrigues, rad) and translation (m) map world to camera (cam_from_world).\n";
  // What reading the text back must give: PINHOLE becomes OPENCV4 with zeros.
  std::vector<std::vector<double>> expected_intrinsics;
  for (size_t i = 0; i < rig.size(); ++i) {
    const Camera& cam = rig[i];
    const LensModel& lens = cam.lens();
    if (!lens.IsOpenCv() && !lens.IsPinhole())
      HB_THROW(destination, ": camera '", cam.name(), "' has lens model ", lens.Name(),
               ", which calibration.toml cannot carry (it holds OpenCV's models: "
               "LENSMODEL_PINHOLE, LENSMODEL_OPENCV4/5/8/12); write .cameramodel or .yml");
    const std::vector<double>& in = cam.intrinsics();
    // anipose and Pose2Sim expect OpenCV coefficients; zeros are a pinhole.
    std::vector<double> dist(in.begin() + 4, in.end());
    if (lens.IsPinhole()) dist.assign(4, 0.0);
    expected_intrinsics.push_back({in[0], in[1], in[2], in[3]});
    expected_intrinsics.back().insert(expected_intrinsics.back().end(), dist.begin(), dist.end());

    // Keys in Pose2Sim's order; the name quoted by toml++.
    const Eigen::Vector3d& r = cam.cam_from_world().r();
    const Eigen::Vector3d& t = cam.cam_from_world().t();
    out << "\n[cam_" << std::setw(digits) << std::setfill('0') << i + 1 << "]\n"
        << "name = " << toml::value<std::string>(cam.name()) << "\n"
        << "size = [ " << cam.width() << ", " << cam.height() << " ]\n"
        << "matrix = [ " << FloatArray({in[0], 0.0, in[2]}) << ", "
        << FloatArray({0.0, in[1], in[3]}) << ", " << FloatArray({0.0, 0.0, 1.0}) << " ]\n"
        << "distortions = " << FloatArray(dist) << "\n"
        << "rotation = " << FloatArray({r[0], r[1], r[2]}) << "\n"
        << "translation = " << FloatArray({t[0], t[1], t[2]}) << "\n"
        << "fisheye = false\n";
  }
  // Pose2Sim writes this table; handbench keeps no calibration error, so it
  // writes Pose2Sim's value for an unadjusted calibration.
  out << "\n[metadata]\nadjusted = false\nerror = 0.0\n";
  const std::string text = out.str();

  // Self-check through toml++: the text parses back to the same cameras.
  const Rig back = ParseTomlRig(text, destination);
  HB_CHECK(back.size() == rig.size());
  for (size_t i = 0; i < rig.size(); ++i) {
    HB_CHECK(back[i].name() == rig[i].name() && back[i].width() == rig[i].width() &&
                 back[i].height() == rig[i].height(),
             "camera ", i);
    HB_CHECK(back[i].intrinsics() == expected_intrinsics[i], "camera ", i, " intrinsics");
    HB_CHECK(back[i].cam_from_world().r() == rig[i].cam_from_world().r() &&
                 back[i].cam_from_world().t() == rig[i].cam_from_world().t(),
             "camera ", i, " cam_from_world");
  }
  return text;
}

}  // namespace hb::rig_internal

namespace hb {

BoardOptions ReadAniposeBoard(const std::string& path, double unit_m) {
  using rig_internal::Number;
  using rig_internal::TypeName;
  if (!(unit_m > 0) || !std::isfinite(unit_m))
    HB_THROW(path, ": anipose board unit ", unit_m, " m: must be > 0");
  const std::string text = ReadTextFile(path);
  toml::table root;
  try {
    root = toml::parse(text, std::string_view(path));
  } catch (const toml::parse_error& e) {
    HB_THROW(path, ":", e.source().begin.line, ":", e.source().begin.column,
             ": TOML syntax error: ", e.description());
  }
  // anipose's config.toml has the fields in [calibration]; a board-only file
  // may have them at the top level.
  const toml::table* calib = root["calibration"].as_table();
  const std::string prefix = calib ? "[calibration]." : "";
  if (!calib) calib = &root;
  auto where = [&](const std::string& key) {
    const toml::node* n = calib->get(key);
    return n ? StrCat(path, ":", n->source().begin.line, ": ", prefix, key)
             : StrCat(path, ": ", prefix, key);
  };
  auto integer = [&](const std::string& key) {
    const toml::node* n = calib->get(key);
    if (!n) HB_THROW(where(key), ": missing");
    const auto* i = n->as_integer();
    if (!i) HB_THROW(where(key), ": expected an integer, got a ", TypeName(*n));
    return i->get();
  };
  auto length_m = [&](const std::string& key) {
    const double v = Number(calib->get(key), where(key));
    if (!(v > 0)) HB_THROW(where(key), " = ", v, ": must be > 0");
    return v * unit_m;
  };

  BoardOptions board;
  const toml::node* type = calib->get("board_type");
  if (!type) HB_THROW(where("board_type"), ": missing (\"charuco\" or \"checkerboard\")");
  if (!type->as_string())
    HB_THROW(where("board_type"), ": expected a string, got a ", TypeName(*type));
  std::string kind = type->as_string()->get();
  std::transform(kind.begin(), kind.end(), kind.begin(), [](unsigned char c) { return std::tolower(c); });
  if (kind != "charuco" && kind != "checkerboard")
    HB_THROW(where("board_type"), " = \"", type->as_string()->get(), "\": handbench reads "
             "\"charuco\" and \"checkerboard\" boards", kind == "aruco" ? " (not ArUco grids)" : "");
  board.type = kind;

  const toml::node* size = calib->get("board_size");
  if (!size) HB_THROW(where("board_size"), ": missing ([x, y])");
  const toml::array* xy = size->as_array();
  if (!xy || xy->size() != 2)
    HB_THROW(where("board_size"), ": expected [x, y], two integers");
  int counts[2];
  for (size_t k = 0; k < 2; ++k) {
    const auto* i = xy->get(k)->as_integer();
    if (!i) HB_THROW(where("board_size"), "[", k, "]: expected an integer, got a ", TypeName(*xy->get(k)));
    if (i->get() > 1000)
      HB_THROW(where("board_size"), "[", k, "] = ", i->get(), ": at most 1000");
    counts[k] = static_cast<int>(i->get());
  }
  // anipose: squares for charuco, inner corners for a checkerboard.
  const int extra = kind == "checkerboard" ? 1 : 0;
  const int minimum = kind == "checkerboard" ? 2 : 3;
  for (int k = 0; k < 2; ++k)
    if (counts[k] < minimum)
      HB_THROW(where("board_size"), "[", k, "] = ", counts[k], ": at least ", minimum,
               kind == "checkerboard" ? " inner corners" : " squares", " are needed");
  board.squares_x = counts[0] + extra;
  board.squares_y = counts[1] + extra;
  board.square_m = length_m("board_square_side_length");
  if (kind == "charuco") {
    board.marker_m = length_m("board_marker_length");
    if (!(board.marker_m < board.square_m))
      HB_THROW(where("board_marker_length"), " = ", board.marker_m / unit_m,
               ": must be less than board_square_side_length (", board.square_m / unit_m, ")");
    const int64_t bits = integer("board_marker_bits");
    const int64_t number = integer("board_marker_dict_number");
    board.dictionary = StrCat("DICT_", bits, "X", bits, "_", number);
    const std::vector<std::string> known = ArucoDictionaryNames();
    if (std::find(known.begin(), known.end(), board.dictionary) == known.end())
      HB_THROW(where("board_marker_bits"), " = ", bits, ", board_marker_dict_number = ", number,
               ": no OpenCV dictionary ", board.dictionary, " (bits 4-7, numbers 50, 100, 250, 1000)");
  }
  try {
    board.Check();
  } catch (const Error& e) {
    HB_THROW(path, ": ", e.what());
  }
  return board;
}

}  // namespace hb
