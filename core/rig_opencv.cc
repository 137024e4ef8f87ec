#include "core/rig_opencv.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <opencv2/core.hpp>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/input_limits.h"
#include "core/rig_toml.h"
#include "core/text_file.h"

namespace hb::rig_internal {

namespace {

// ---------------------------------------------------------------------------
// OpenCV FileStorage YAML
// ---------------------------------------------------------------------------

std::string CvTypeName(const cv::FileNode& n) {
  if (n.isInt()) return "integer";
  if (n.isReal()) return "real";
  if (n.isString()) return "string";
  if (n.isSeq()) return "sequence";
  if (n.isMap()) return "map";
  return "empty value";
}

const cv::FileNode& Required(const cv::FileNode& node, const std::string& field,
                             const std::string& meaning) {
  if (node.empty() || node.isNone()) HB_THROW(field, ": missing (", meaning, ")");
  return node;
}

double CvNumber(const cv::FileNode& node, const std::string& field) {
  if (!node.isInt() && !node.isReal())
    HB_THROW(field, ": expected a number, got a ", CvTypeName(node));
  const double v = node.isInt() ? static_cast<double>(static_cast<int>(node)) : static_cast<double>(node);
  if (!std::isfinite(v)) HB_THROW(field, " = ", v, " is not finite");
  return v;
}

void CheckCvArraySize(size_t n, const std::string& field) {
  if (n > static_cast<size_t>(kMaxRigArrayNumbers))
    HB_THROW(field, ": ", n, " entries; a rig field holds at most ", kMaxRigArrayNumbers);
}

// A sequence of numbers or an !!opencv-matrix, flattened row-major.
std::vector<double> CvNumbers(const cv::FileNode& node, const std::string& field,
                              const std::string& meaning) {
  Required(node, field, meaning);
  std::vector<double> values;
  if (node.isSeq()) {
    CheckCvArraySize(node.size(), field);
    // An iterator: node[i] walks the sequence from its start (quadratic).
    int i = 0;
    for (cv::FileNodeIterator it = node.begin(); it != node.end(); ++it, ++i)
      values.push_back(CvNumber(*it, StrCat(field, "[", i, "]")));
    return values;
  }
  if (node.isMap() && !node["data"].empty()) {
    CheckCvArraySize(node["data"].size(), field + ".data");
    // OpenCV converts the data to the element type dt: an integer dt would
    // wrap or truncate a camera's numbers (dt: u moves -1 to 255).
    const cv::FileNode dt = node["dt"];
    const std::string dt_name = dt.isString() ? static_cast<std::string>(dt) : "";
    if (dt_name != "d" && dt_name != "f")
      HB_THROW(field, ".dt = '", dt_name, "': expected d or f (a floating-point matrix)");
    // OpenCV allocates rows x cols before it reads the data: check the
    // shape against the data first (a damaged `rows` would allocate GBs).
    const cv::FileNode rows = node["rows"], cols = node["cols"];
    if (!rows.isInt() || !cols.isInt())
      HB_THROW(field, ": rows and cols of an !!opencv-matrix must be integers");
    const int64_t r = static_cast<int>(rows), c = static_cast<int>(cols);
    if (r < 0 || c < 0 || r * c != static_cast<int64_t>(node["data"].size()))
      HB_THROW(field, ": rows x cols = ", r, " x ", c, " does not match the ", node["data"].size(),
               " numbers of data");
    cv::Mat m;
    try {
      node >> m;
    } catch (const cv::Exception& e) {
      HB_THROW(field, ": not a valid !!opencv-matrix: ", e.err);
    }
    if (m.empty() && node["data"].size() != 0)
      HB_THROW(field, ": not a valid !!opencv-matrix (rows, cols, dt, data)");
    cv::Mat d;
    m.convertTo(d, CV_64F);
    d = d.reshape(1, 1);
    for (int i = 0; i < d.cols; ++i) {
      if (!std::isfinite(d.at<double>(0, i)))
        HB_THROW(field, ".data[", i, "] = ", d.at<double>(0, i), " is not finite");
      values.push_back(d.at<double>(0, i));
    }
    return values;
  }
  HB_THROW(field, ": expected a sequence of numbers or an !!opencv-matrix (", meaning,
           "), got a ", CvTypeName(node));
}

std::string CvString(const cv::FileNode& node, const std::string& field,
                     const std::string& meaning) {
  Required(node, field, meaning);
  if (!node.isString()) HB_THROW(field, ": expected a string (", meaning, "), got a ", CvTypeName(node));
  return static_cast<std::string>(node);
}

int CvPositiveInt(const cv::FileNode& node, const std::string& field) {
  Required(node, field, "pixels");
  if (!node.isInt()) HB_THROW(field, ": expected an integer (pixels), got a ", CvTypeName(node));
  const int v = static_cast<int>(node);
  if (v <= 0 || v > kMaxImageSidePx)
    HB_THROW(field, " = ", v, ": expected pixels, a whole number in [1, ", kMaxImageSidePx, "]");
  return v;
}

// OpenCV's YAML reader keeps the first of two equal keys and ignores the
// second: refuse them, in every map of the file.
void CheckCvDuplicateKeys(const cv::FileNode& node, const std::string& path,
                          const std::string& field) {
  if (node.isMap()) {
    std::set<std::string> seen;
    for (cv::FileNodeIterator it = node.begin(); it != node.end(); ++it) {
      const std::string key = (*it).name();
      const std::string sub = field.empty() ? key : field + "." + key;
      if (!seen.insert(key).second)
        HB_THROW(path, ": ", sub, ": duplicate key '", key,
                 "' (OpenCV would use the first one silently)");
      CheckCvDuplicateKeys(*it, path, sub);
    }
  } else if (node.isSeq()) {
    int i = 0;
    for (cv::FileNodeIterator it = node.begin(); it != node.end(); ++it, ++i)
      CheckCvDuplicateKeys(*it, path, StrCat(field, "[", i, "]"));
  }
}

// OpenCV's YAML reader narrows every integer to 32 bits without a word
// (99999999999 reads as 1215752191): find such literals in the text first.
void CheckCvIntegerLiterals(const std::string& path, const std::string& text) {
  std::istringstream in(text);
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    size_t i = 0;
    while (i < line.size()) {
      const auto delimiter = [](char c) {
        return c == ' ' || c == '\t' || c == ',' || c == '[' || c == ']' || c == '{' ||
               c == '}' || c == ':' || c == '\r';
      };
      while (i < line.size() && delimiter(line[i])) ++i;
      size_t j = i;
      while (j < line.size() && !delimiter(line[j])) ++j;
      const std::string token = line.substr(i, j - i);
      const bool integer = token.find_first_not_of("+-0123456789") == std::string::npos &&
                           token.find_first_of("0123456789") != std::string::npos;
      if (integer && !ParseInteger(token, std::numeric_limits<int32_t>::min(),
                                   std::numeric_limits<int32_t>::max()))
        HB_THROW(path, ":", line_no, ": integer ", token,
                 " does not fit in 32 bits (OpenCV would read it wrapped around)");
      i = j;
    }
  }
}

void CheckSame(const std::vector<double>& a, const std::vector<double>& b, size_t offset,
               const std::string& field, const std::string& other) {
  for (size_t i = 0; i < b.size(); ++i) {
    const double x = a[offset + i], y = b[i];
    if (std::abs(x - y) > 1e-12 * std::max({1.0, std::abs(x), std::abs(y)}))
      HB_THROW(field, " disagrees with ", other, " (", Repr(y), " vs ", Repr(x),
               "); remove one of them or make them equal");
  }
}

Camera ParseCvCamera(const cv::FileNode& node, const std::string& where) {
  if (!node.isMap()) HB_THROW(where, ": expected a map (name, image_width, ...), got a ", CvTypeName(node));
  const std::string name = CvString(node["name"], where + ".name", "camera name");
  const int width = CvPositiveInt(node["image_width"], where + ".image_width");
  const int height = CvPositiveInt(node["image_height"], where + ".image_height");
  const cv::FileNode& lens_node = node["lens_model"];
  const cv::FileNode& in_node = node["intrinsics"];
  const cv::FileNode& K_node = node["camera_matrix"];
  const cv::FileNode& d_node = node["distortion_coefficients"];

  std::vector<double> K, dist;
  if (!K_node.empty()) {
    K = CvNumbers(K_node, where + ".camera_matrix", "3x3 [fx 0 cx; 0 fy cy; 0 0 1]");
    if (K.size() != 9)
      HB_THROW(where, ".camera_matrix: expected 3x3 = 9 numbers, got ", K.size());
    if (K[1] != 0 || K[3] != 0 || K[6] != 0 || K[7] != 0 || K[8] != 1)
      HB_THROW(where, ".camera_matrix: expected [fx 0 cx; 0 fy cy; 0 0 1] (mrcal's models have "
               "no skew)");
  }
  if (!d_node.empty())
    dist = CvNumbers(d_node, where + ".distortion_coefficients",
                     "OpenCV's k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4]]]");

  std::string lens_name;
  std::vector<double> intrinsics;
  if (!lens_node.empty()) {
    lens_name = CvString(lens_node, where + ".lens_model", "mrcal lens model name");
    try {
      lens_name = LensModel::FromName(lens_name).Name();
    } catch (const Error& e) {
      RethrowWithContext(where + ".lens_model", e);
    }
  }
  if (!in_node.empty()) {
    if (lens_name.empty())
      HB_THROW(where, ".lens_model: missing (intrinsics are given in the order of a mrcal lens "
               "model, so its name is needed)");
    intrinsics = CvNumbers(in_node, where + ".intrinsics", "mrcal order: fx fy cx cy ...");
    if (!K.empty()) CheckSame(intrinsics, {K[0], K[4], K[2], K[5]}, 0, where + ".camera_matrix",
                              where + ".intrinsics");
    if (!dist.empty()) {
      if (intrinsics.size() != 4 + dist.size())
        HB_THROW(where, ".distortion_coefficients: ", dist.size(),
                 " numbers disagree with .intrinsics (", intrinsics.size(), " numbers)");
      CheckSame(intrinsics, dist, 4, where + ".distortion_coefficients", where + ".intrinsics");
    }
  } else {
    // An OpenCV-only entry: camera_matrix + distortion_coefficients.
    if (K.empty())
      HB_THROW(where, ": missing intrinsics: give lens_model + intrinsics, or camera_matrix (+ "
               "distortion_coefficients)");
    if (dist.size() == 1) dist.resize(4, 0.0);
    static const std::vector<size_t> kCounts = {0, 4, 5, 8, 12};
    if (std::find(kCounts.begin(), kCounts.end(), dist.size()) == kCounts.end())
      HB_THROW(where, ".distortion_coefficients: ", dist.size(),
               " numbers; allowed: 0, 1, 4, 5, 8, 12 (OpenCV's models)");
    const std::string implied = dist.empty() ? "LENSMODEL_PINHOLE" : StrCat("LENSMODEL_OPENCV", dist.size());
    if (!lens_name.empty() && lens_name != implied)
      HB_THROW(where, ".lens_model = ", lens_name, " disagrees with ", dist.size(),
               " distortion_coefficients (", implied, ")");
    lens_name = implied;
    intrinsics = {K[0], K[4], K[2], K[5]};
    intrinsics.insert(intrinsics.end(), dist.begin(), dist.end());
  }
  const auto vec3 = [&](const char* key, const std::string& meaning) {
    const std::vector<double> v = CvNumbers(node[key], where + "." + key, meaning);
    if (v.size() != 3) HB_THROW(where, ".", key, ": expected 3 numbers (", meaning, "), got ", v.size());
    return Eigen::Vector3d(v[0], v[1], v[2]);
  };
  const Eigen::Vector3d r = vec3("rvec", "Rodrigues rotation of cam_from_world, radians");
  const Eigen::Vector3d t =
      vec3("tvec", "translation of cam_from_world, in `units` (metres by default)");
  return MakeCamera(where, name, width, height, lens_name, std::move(intrinsics), r, t);
}

Rig ParseCvRig(const cv::FileStorage& storage, const std::string& path, std::string* units);

// The YAML file's top-level `units` ("" when absent).
std::string CvUnits(const cv::FileStorage& storage, const std::string& path) {
  const cv::FileNode node = storage["units"];
  if (node.empty() || node.isNone()) return "";
  const std::vector<std::string> allowed = {"m", "cm", "mm"};
  const std::string value = node.isString() ? static_cast<std::string>(node) : "";
  if (std::find(allowed.begin(), allowed.end(), value) == allowed.end())
    HB_THROW(path, ": units: ", node.isString() ? "'" + value + "'" : "a " + CvTypeName(node),
             ": expected m, cm or mm (the unit of every camera's tvec)");
  return value;
}

// Every flow sequence or map ('[' ... ']', '{' ... '}') closed, outside
// quotes and comments: OpenCV 4.6's YAML parser loops for ever on one left
// open at the end of the text (found by the rig_opencv fuzzer).
void CheckCvFlowBrackets(const std::string& path, const std::string& text) {
  int depth = 0, line = 1;
  char quote = 0;
  char previous = '\n';  // the last character that is not a space or tab on this line
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      if (quote == 0) {
        previous = '\n';
        continue;
      }
    }
    if (quote != 0) {
      if (c == quote) quote = 0;
      continue;
    }
    if (c == ' ' || c == '\t') continue;
    const char before = previous;
    previous = c;
    // A quote opens a quoted scalar only where a scalar starts (an
    // apostrophe inside a plain scalar is text).
    if ((c == '"' || c == '\'') && std::string("\n:[{,-").find(before) != std::string::npos) {
      quote = c;
    } else if (c == '#' && (i == 0 || text[i - 1] == ' ' || text[i - 1] == '\t' || text[i - 1] == '\n')) {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
    } else if (c == '[' || c == '{') {
      ++depth;
    } else if (c == ']' || c == '}') {
      if (--depth < 0) HB_THROW(path, ":", line, ": malformed YAML: '", c, "' closes nothing");
    }
  }
  if (depth > 0 || quote != 0)
    HB_THROW(path, ": malformed or truncated YAML: ",
             quote != 0 ? "a quoted string" : "a '[' or '{' flow collection",
             " is not closed at the end of the file");
}

}  // namespace

Rig ReadOpenCvRig(const std::string& path, std::string* units) {
  const std::string text = ReadTextFile(path);
  if (text.rfind("%YAML", 0) != 0)
    HB_THROW(path, ": not an OpenCV FileStorage YAML file: it must start with \"%YAML:1.0\"");
  CheckCvFlowBrackets(path, text);
  cv::FileStorage storage;
  try {
    storage.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    std::string what = e.what();
    while (!what.empty() && what.back() == '\n') what.pop_back();
    HB_THROW(path, ": malformed or truncated YAML (OpenCV: ", what, ")");
  }
  if (!storage.isOpened()) HB_THROW(path, ": OpenCV cannot open it as FileStorage YAML");
  if (!storage.root().isMap())
    HB_THROW(path, ": expected a YAML map with key 'cameras', got a ", CvTypeName(storage.root()));
  try {
    CheckCvIntegerLiterals(path, text);
    CheckCvDuplicateKeys(storage.root(), path, "");
    return ParseCvRig(storage, path, units);
  } catch (const cv::Exception& e) {
    // OpenCV asserts on misuse of a node; that is bad input here.
    HB_THROW(path, ": malformed rig YAML (OpenCV: ", e.err, ")");
  }
}

namespace {

Rig ParseCvRig(const cv::FileStorage& storage, const std::string& path, std::string* units) {
  *units = CvUnits(storage, path);
  const cv::FileNode cameras = storage["cameras"];
  if (cameras.empty() || cameras.isNone())
    HB_THROW(path, ": missing key 'cameras' (a sequence of camera maps)");
  if (!cameras.isSeq())
    HB_THROW(path, ": cameras: expected a sequence of camera maps, got a ", CvTypeName(cameras));
  if (cameras.size() == 0) HB_THROW(path, ": empty rig: 'cameras' has no entries");
  std::vector<Camera> out;
  int i = 0;
  for (cv::FileNodeIterator it = cameras.begin(); it != cameras.end(); ++it, ++i)
    out.push_back(ParseCvCamera(*it, StrCat(path, ": cameras[", i, "]")));
  try {
    return Rig(std::move(out));
  } catch (const Error& e) {
    RethrowWithContext(path, e);
  }
}

}  // namespace

std::string FormatOpenCvRig(const Rig& rig, const std::string& path) {
  if (rig.empty()) HB_THROW(path, ": cannot write an empty rig");
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY |
                                 cv::FileStorage::FORMAT_YAML);
  fs.writeComment(" Camera rig written by handbench (docs/rig_formats.md). Pixel (0,0) is the\n"
                  " centre of the top-left pixel; rvec (Rodrigues, rad) and tvec (m) map world\n"
                  " to camera (cam_from_world); intrinsics are in mrcal's order for lens_model.");
  fs << "cameras" << "[";
  for (const Camera& cam : rig.cameras()) {
    const std::vector<double>& in = cam.intrinsics();
    fs << "{";
    fs << "name" << cam.name();
    fs << "image_width" << cam.width() << "image_height" << cam.height();
    fs << "lens_model" << cam.lens().Name();
    fs << "intrinsics" << in;
    if (cam.lens().IsOpenCv() || cam.lens().IsPinhole()) {
      const cv::Mat K = (cv::Mat_<double>(3, 3) << in[0], 0, in[2], 0, in[1], in[3], 0, 0, 1);
      fs << "camera_matrix" << K;
      if (cam.lens().IsOpenCv())
        fs << "distortion_coefficients"
           << cv::Mat(std::vector<double>(in.begin() + 4, in.end()), true).reshape(1, 1);
    }
    const Eigen::Vector3d& r = cam.cam_from_world().r();
    const Eigen::Vector3d& t = cam.cam_from_world().t();
    fs << "rvec" << cv::Mat(cv::Vec3d(r[0], r[1], r[2]), true);
    fs << "tvec" << cv::Mat(cv::Vec3d(t[0], t[1], t[2]), true);
    fs << "}";
  }
  fs << "]";
  return fs.releaseAndGetString();
}

}  // namespace hb::rig_internal
