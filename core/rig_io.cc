// Rig files: mrcal .cameramodel, OpenCV FileStorage YAML, and the dispatch to
// calibration.toml (core/rig_toml.cc). Layouts and conventions:
// docs/rig_formats.md.

#include "core/rig_io.h"

#include <glog/logging.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <opencv2/core.hpp>
#include <sstream>

#include "core/angles.h"
#include "core/error.h"
#include "core/input_limits.h"
#include "core/rig_toml.h"
#include "core/text_file.h"

namespace hb {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------
// Shared helpers (declared in core/rig_toml.h)
// ---------------------------------------------------------------------------

namespace rig_internal {

void RethrowWithContext(const std::string& where, const std::exception& e) {
  throw Error(where + ": " + e.what());
}

}  // namespace rig_internal

using rig_internal::RethrowWithContext;

namespace {

// A double as text that reads back bit-identical (shortest of 15..17 digits).
std::string Repr(double v) {
  for (int precision = 15; precision < 17; ++precision) {
    std::ostringstream os;
    os << std::setprecision(precision) << v;
    if (std::strtod(os.str().c_str(), nullptr) == v) return os.str();
  }
  std::ostringstream os;
  os << std::setprecision(17) << v;
  return os.str();
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// File-name order with digit runs compared as numbers ("cam_2" < "cam_10"),
// like `ls -v`.
bool NaturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) &&
        std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      std::string da = a.substr(i, ie - i), db = b.substr(j, je - j);
      da.erase(0, std::min(da.find_first_not_of('0'), da.size()));
      db.erase(0, std::min(db.find_first_not_of('0'), db.size()));
      if (da.size() != db.size()) return da.size() < db.size();
      if (da != db) return da < db;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  if ((a.size() - i) != (b.size() - j)) return a.size() - i < b.size() - j;
  return a < b;  // e.g. "cam_01" vs "cam_1": any fixed order
}

Camera MakeCamera(const std::string& where, std::string name, int width, int height,
                  const std::string& lens_name, std::vector<double> intrinsics,
                  const Eigen::Vector3d& r, const Eigen::Vector3d& t) {
  try {
    return Camera(std::move(name), width, height, LensModel::FromName(lens_name),
                  std::move(intrinsics), RigidTransform(r, t));
  } catch (const Error& e) {
    RethrowWithContext(where, e);
  }
}

// ---------------------------------------------------------------------------
// mrcal .cameramodel
// ---------------------------------------------------------------------------

struct MrcalModelDeleter {
  void operator()(mrcal_cameramodel_t* m) const { mrcal_free_cameramodel(&m); }
};
using MrcalModelPtr = std::unique_ptr<mrcal_cameramodel_t, MrcalModelDeleter>;

int LineOf(const std::string& text, size_t offset) {
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + std::min(offset, text.size()),
                                         '\n'));
}

// mrcal's parser says only "Incomplete cameramodel" or "Error parsing ... at
// 57" on stderr and returns NULL. This scan of the text (a Python dict
// literal) finds what is wrong first, so that the error names the file, line
// and field. The text mrcal then parses is the same.
void PrecheckCameramodel(const std::string& path, const std::string& text) {
  // Blank out comments (outside quotes) and check quotes and brackets.
  std::string code = text;
  std::vector<std::pair<char, size_t>> open;
  std::map<std::string, size_t> value_at;  // top-level key -> offset just after its ':'
  char quote = 0;
  size_t quote_at = 0;
  for (size_t i = 0; i < code.size(); ++i) {
    const char c = code[i];
    if (quote) {
      if (c == '\\') {
        ++i;
      } else if (c == quote) {
        quote = 0;
        // A quoted string directly in the outer dict followed by ':' is a key.
        if (open.size() == 1 && open[0].first == '{') {
          size_t j = i + 1;
          while (j < code.size() && std::isspace(static_cast<unsigned char>(code[j]))) ++j;
          if (j < code.size() && code[j] == ':')
            value_at[code.substr(quote_at + 1, i - quote_at - 1)] = j + 1;
        }
      }
      continue;
    }
    if (c == '#') {
      while (i < code.size() && code[i] != '\n') code[i++] = ' ';
    } else if (c == '\'' || c == '"') {
      quote = c;
      quote_at = i;
    } else if (c == '{' || c == '[' || c == '(') {
      open.emplace_back(c, i);
    } else if (c == '}' || c == ']' || c == ')') {
      const char want = c == '}' ? '{' : c == ']' ? '[' : '(';
      if (open.empty() || open.back().first != want)
        HB_THROW(path, ":", LineOf(text, i), ": malformed .cameramodel: unexpected '", c, "'");
      open.pop_back();
    }
  }
  const size_t first = code.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) HB_THROW(path, ": empty file, expected a .cameramodel");
  if (code[first] != '{')
    HB_THROW(path, ":", LineOf(text, first),
             ": malformed .cameramodel: expected a Python dict starting with '{'");
  if (quote)
    HB_THROW(path, ":", LineOf(text, quote_at),
             ": truncated or malformed .cameramodel: unterminated string");
  if (!open.empty())
    HB_THROW(path, ":", LineOf(text, open.back().second),
             ": truncated .cameramodel: '", open.back().first, "' is never closed");

  // The keys mrcal needs.
  for (const char* key : {"lensmodel", "intrinsics", "imagersize", "extrinsics"})
    if (!value_at.count(key))
      HB_THROW(path, ": missing key '", key,
               "' (a .cameramodel needs lensmodel, intrinsics, imagersize, extrinsics)");

  const auto skip_space = [&](size_t i) {
    while (i < code.size() && std::isspace(static_cast<unsigned char>(code[i]))) ++i;
    return i;
  };
  // lensmodel: a quoted name mrcal knows.
  size_t i = skip_space(value_at["lensmodel"]);
  if (i >= code.size() || (code[i] != '\'' && code[i] != '"'))
    HB_THROW(path, ":", LineOf(text, i), ": lensmodel: expected a quoted lens model name");
  const size_t end = code.find(code[i], i + 1);
  const std::string lens_name = code.substr(i + 1, end - i - 1);
  int num_params = 0;
  try {
    num_params = LensModel::FromName(lens_name).NumParams();
  } catch (const Error& e) {
    RethrowWithContext(StrCat(path, ":", LineOf(text, i), ": lensmodel"), e);
  }

  // A flat list of numbers [a, b, ...] or (a, b, ...).
  const auto numbers = [&](const std::string& key, size_t expected, const std::string& meaning) {
    size_t at = skip_space(value_at[key]);
    const int line = LineOf(text, at);
    if (at >= code.size() || (code[at] != '[' && code[at] != '('))
      HB_THROW(path, ":", line, ": ", key, ": expected a list of numbers (", meaning, ")");
    const char close = code[at] == '[' ? ']' : ')';
    const size_t stop = code.find(close, at);
    std::vector<std::string> items;
    std::stringstream ss(code.substr(at + 1, stop - at - 1));
    std::string item;
    while (std::getline(ss, item, ',')) {
      const size_t a = item.find_first_not_of(" \t\r\n");
      if (a == std::string::npos) continue;  // trailing comma
      items.push_back(item.substr(a, item.find_last_not_of(" \t\r\n") - a + 1));
    }
    if (items.size() != expected)
      HB_THROW(path, ":", line, ": ", key, ": expected ", expected, " numbers (", meaning,
               "), got ", items.size());
    std::vector<double> values;
    for (size_t k = 0; k < items.size(); ++k) {
      char* e = nullptr;
      const double v = std::strtod(items[k].c_str(), &e);
      if (*e != '\0' || items[k].empty())
        HB_THROW(path, ":", line, ": ", key, "[", k, "] = '", items[k], "' is not a number");
      if (!std::isfinite(v))
        HB_THROW(path, ":", line, ": ", key, "[", k, "] = ", items[k], " is not finite");
      values.push_back(v);
    }
    return values;
  };
  numbers("intrinsics", static_cast<size_t>(num_params),
          "lens model " + lens_name + " has " + std::to_string(num_params) + " parameters");
  numbers("extrinsics", 6, "rt_cam_ref: Rodrigues rotation, radians, then translation, metres");
  const std::vector<double> size = numbers("imagersize", 2, "width, height in pixels");
  for (double v : size)
    if (v < 1 || v != std::floor(v) || v > kMaxImageSidePx)
      HB_THROW(path, ":", LineOf(text, value_at["imagersize"]), ": imagersize = [", Repr(size[0]),
               ", ", Repr(size[1]), "]: width and height must be whole numbers of pixels in [1, ",
               kMaxImageSidePx, "]");
}

Camera ReadCameramodel(const std::string& path) {
  const std::string text = ReadTextFile(path);
  PrecheckCameramodel(path, text);
  MrcalModelPtr model(mrcal_read_cameramodel_string(text.c_str(), static_cast<int>(text.size())));
  if (!model)
    HB_THROW(path, ": mrcal cannot parse this .cameramodel (mrcal's reason is printed above)");
  const int n = mrcal_lensmodel_num_params(&model->lensmodel);
  char lens_name[256];
  if (!mrcal_lensmodel_name(lens_name, sizeof(lens_name), &model->lensmodel))
    HB_THROW(path, ": lensmodel: mrcal cannot name it");
  const double* rt = model->rt_cam_ref;
  return MakeCamera(path, fs::path(path).stem().string(), static_cast<int>(model->imagersize[0]),
                    static_cast<int>(model->imagersize[1]), lens_name,
                    std::vector<double>(model->intrinsics, model->intrinsics + n),
                    Eigen::Vector3d(rt[0], rt[1], rt[2]), Eigen::Vector3d(rt[3], rt[4], rt[5]));
}

// The .cameramodel text for one camera, in the layout mrcal's Python writer
// uses, with numbers that read back bit-identical. (mrcal 2.2's C writer,
// mrcal_write_cameramodel_file, prints "%f": 6 decimals, which would turn a
// distortion of 9.5e-06 into 0.000010.) Checked by parsing it back with
// mrcal_read_cameramodel_string.
std::string FormatCameramodel(const Camera& cam) {
  const std::vector<double> rt = cam.cam_from_world().ToRt();
  const auto list = [](const std::vector<double>& v) {
    std::string s = "[";
    for (double x : v) s += " " + Repr(x) + ",";
    return s + " ]";
  };
  std::ostringstream os;
  os << "# Camera '" << cam.name() << "' written by handbench (docs/rig_formats.md)\n"
     << "{\n"
     << "    'lensmodel':  '" << cam.lens().Name() << "',\n\n"
     << "    # intrinsics are fx,fy,cx,cy,distortion0,distortion1,....\n"
     << "    'intrinsics': " << list(cam.intrinsics()) << ",\n\n"
     << "    # extrinsics are rt_fromref (rt_cam_ref = cam_from_world)\n"
     << "    'extrinsics': " << list(rt) << ",\n\n"
     << "    'imagersize': [ " << cam.width() << ", " << cam.height() << ", ],\n"
     << "}\n";
  const std::string text = os.str();

  // Self-check through mrcal's own parser.
  MrcalModelPtr back(mrcal_read_cameramodel_string(text.c_str(), static_cast<int>(text.size())));
  HB_CHECK(back, "mrcal cannot read the .cameramodel handbench wrote:\n", text);
  HB_CHECK(mrcal_lensmodel_num_params(&back->lensmodel) == cam.lens().NumParams());
  HB_CHECK(back->imagersize[0] == static_cast<unsigned>(cam.width()) &&
           back->imagersize[1] == static_cast<unsigned>(cam.height()));
  for (int k = 0; k < cam.lens().NumParams(); ++k)
    HB_CHECK(back->intrinsics[k] == cam.intrinsics()[k], "intrinsics[", k, "]");
  for (int k = 0; k < 6; ++k) HB_CHECK(back->rt_cam_ref[k] == rt[k], "extrinsics[", k, "]");
  return text;
}

bool HasExtension(const std::string& path, const std::string& ext) {
  return Lower(fs::path(path).extension().string()) == ext;
}

Rig ReadMrcalRig(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) HB_THROW(path, ": no such file or directory");
  std::vector<Camera> cameras;
  if (fs::is_directory(path, ec)) {
    std::vector<std::string> files;
    for (const fs::directory_entry& e : fs::directory_iterator(path, ec))
      if (e.is_regular_file() && HasExtension(e.path().string(), ".cameramodel"))
        files.push_back(e.path().filename().string());
    if (ec) HB_THROW(path, ": cannot list the directory: ", ec.message());
    if (files.empty())
      HB_THROW(path, ": empty rig: the directory holds no .cameramodel files (a mrcal rig is a "
               "directory of NAME.cameramodel files, one per camera)");
    std::sort(files.begin(), files.end(), NaturalLess);
    for (const std::string& f : files) cameras.push_back(ReadCameramodel((fs::path(path) / f).string()));
  } else {
    cameras.push_back(ReadCameramodel(path));
  }
  try {
    return Rig(std::move(cameras));
  } catch (const Error& e) {
    RethrowWithContext(path, e);
  }
}

void CheckFileName(const std::string& dir, const std::string& name) {
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos ||
      name.find('\0') != std::string::npos)
    HB_THROW(dir, ": camera name '", name, "' cannot be a file name (NAME.cameramodel)");
}

void WriteMrcalRig(const Rig& rig, const std::string& path) {
  if (rig.empty()) HB_THROW(path, ": cannot write an empty rig");
  std::error_code ec;
  if (HasExtension(path, ".cameramodel") && !fs::is_directory(path, ec)) {
    if (rig.size() != 1)
      HB_THROW(path, ": a .cameramodel file holds one camera and this rig has ", rig.size(),
               " (", Join(rig.Names(), ", "), "); write to a directory instead (a path without "
               "extension), which gets one NAME.cameramodel per camera");
    WriteTextFileAtomically(path, FormatCameramodel(rig[0]));
    return;
  }
  // A directory of NAME.cameramodel files, read back in natural file-name order.
  std::vector<std::string> names = rig.Names();
  for (const std::string& name : names) CheckFileName(path, name);
  fs::create_directories(path, ec);
  if (!fs::is_directory(path, ec)) HB_THROW(path, ": cannot create the directory");
  for (const fs::directory_entry& e : fs::directory_iterator(path, ec)) {
    if (!HasExtension(e.path().string(), ".cameramodel")) continue;
    const std::string stem = e.path().stem().string();
    if (std::find(names.begin(), names.end(), stem) == names.end())
      HB_THROW(path, ": the directory already holds ", e.path().filename().string(),
               ", which is not a camera of this rig (", Join(names, ", "),
               "); reading the directory back would include it. Remove it or write elsewhere");
  }
  std::vector<std::string> sorted = names;
  std::sort(sorted.begin(), sorted.end(), NaturalLess);
  if (sorted != names)
    LOG(WARNING) << path << ": cameras are read back from a directory in file-name order ("
                 << Join(sorted, ", ") << "), not in this rig's order (" << Join(names, ", ")
                 << ")";
  for (const Camera& cam : rig.cameras())
    WriteTextFileAtomically((fs::path(path) / (cam.name() + ".cameramodel")).string(),
                            FormatCameramodel(cam));
}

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

Rig ReadOpenCvRig(const std::string& path, std::string* units) {
  const std::string text = ReadTextFile(path);
  if (text.rfind("%YAML", 0) != 0)
    HB_THROW(path, ": not an OpenCV FileStorage YAML file: it must start with \"%YAML:1.0\"");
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

}  // namespace

// ---------------------------------------------------------------------------
// Public API
// ---------------------------------------------------------------------------

RigFormat RigFormatFromName(const std::string& name) {
  if (name == "auto") return RigFormat::kAuto;
  if (name == "mrcal") return RigFormat::kMrcal;
  if (name == "toml") return RigFormat::kToml;
  if (name == "opencv") return RigFormat::kOpenCvYaml;
  HB_THROW(UnknownNameMessage("rig format", name, RigFormatNames()));
}

const char* RigFormatName(RigFormat format) {
  switch (format) {
    case RigFormat::kAuto: return "auto";
    case RigFormat::kMrcal: return "mrcal";
    case RigFormat::kToml: return "toml";
    case RigFormat::kOpenCvYaml: return "opencv";
  }
  return "?";
}

std::vector<std::string> RigFormatNames() { return {"auto", "mrcal", "toml", "opencv"}; }

RigFormat DetectRigFormat(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return RigFormat::kMrcal;
  const std::string ext = Lower(fs::path(path).extension().string());
  if (ext == ".cameramodel") return RigFormat::kMrcal;
  if (ext == ".toml") return RigFormat::kToml;
  if (ext == ".yml" || ext == ".yaml") return RigFormat::kOpenCvYaml;
  // No extension and not an existing file: a directory of .cameramodel files.
  if (ext.empty() && !fs::exists(path, ec)) return RigFormat::kMrcal;
  HB_THROW(path, ": cannot tell the rig format from the path (",
           ext.empty() ? std::string("an existing file without extension") : "extension " + ext,
           "). Known: .cameramodel or a directory of them (mrcal), .toml (anipose/Pose2Sim), "
           ".yml/.yaml (OpenCV FileStorage); or name the format: ",
           Join(RigFormatNames(), ", "));
}

std::vector<std::string> RigUnitNames() { return {"auto", "m", "cm", "mm"}; }

double MetresPerRigUnit(const std::string& units) {
  if (units == "m") return 1;
  if (units == "cm") return 0.01;
  if (units == "mm") return 0.001;
  HB_THROW(UnknownNameMessage("rig unit", units, {"m", "cm", "mm"}));
}

namespace {

// The rig with every translation (and so every camera centre) multiplied by
// `factor`; rotations and intrinsics unchanged.
Rig ScaleTranslations(const Rig& rig, double factor) {
  std::vector<Camera> cameras;
  for (const Camera& c : rig.cameras())
    cameras.emplace_back(c.name(), c.width(), c.height(), c.lens(), c.intrinsics(),
                         RigidTransform(c.cam_from_world().r(), factor * c.cam_from_world().t()));
  return Rig(std::move(cameras));
}

// `rig` as read from `path` (whose own `units_key` said `file_units`, "" =
// nothing), in metres, given the caller's `units`.
Rig InMetres(const Rig& rig, const std::string& path, const std::string& units_key,
             const std::string& file_units, const std::string& units) {
  if (units != "auto" && !file_units.empty() && units != file_units)
    HB_THROW(path, ": ", units_key, " = ", file_units, " but the rig was read with units ", units,
             " (data.rig_units or --units): remove one of them or make them agree");
  const std::string unit = units != "auto" ? units : file_units.empty() ? "m" : file_units;
  return unit == "m" ? rig : ScaleTranslations(rig, MetresPerRigUnit(unit));
}

}  // namespace

Rig ReadRig(const std::string& path, RigFormat format, const std::string& units) {
  const std::vector<std::string> unit_names = RigUnitNames();
  if (std::find(unit_names.begin(), unit_names.end(), units) == unit_names.end())
    HB_THROW(path, ": ", UnknownNameMessage("rig units", units, unit_names));
  if (format == RigFormat::kAuto) format = DetectRigFormat(path);
  return ReadingInput(path, [&] {
    std::string file_units;
    switch (format) {
      case RigFormat::kMrcal:
        return InMetres(ReadMrcalRig(path), path, "", "", units);
      case RigFormat::kToml: {
        const Rig rig = rig_internal::ParseTomlRig(ReadTextFile(path), path, &file_units);
        return InMetres(rig, path, "[metadata].units", file_units, units);
      }
      case RigFormat::kOpenCvYaml: {
        const Rig rig = ReadOpenCvRig(path, &file_units);
        return InMetres(rig, path, "units", file_units, units);
      }
      case RigFormat::kAuto: break;
    }
    HB_CHECK(false, "unreachable");
    return Rig();
  });
}

void WriteRig(const Rig& rig, const std::string& path, RigFormat format) {
  if (format == RigFormat::kAuto) format = DetectRigFormat(path);
  switch (format) {
    case RigFormat::kMrcal: return WriteMrcalRig(rig, path);
    case RigFormat::kToml:
      return WriteTextFileAtomically(path, rig_internal::FormatTomlRig(rig, path));
    case RigFormat::kOpenCvYaml:
      return WriteTextFileAtomically(path, FormatOpenCvRig(rig, path));
    case RigFormat::kAuto: break;
  }
  HB_CHECK(false, "unreachable");
}

std::string DescribeRig(const Rig& rig) {
  std::ostringstream os;
  size_t w = 6;
  for (const Camera& c : rig.cameras()) w = std::max(w, c.name().size());
  os << std::left << std::setw(static_cast<int>(w)) << "camera" << "  " << std::setw(24)
     << "lens model" << "  " << std::setw(11) << "image" << "  " << std::right << std::setw(9)
     << "fx px" << "  " << std::setw(9) << "fy px" << "  " << std::setw(26)
     << "position in world (m)" << "  " << std::setw(24) << "looking along (world)"
     << "\n";
  os << std::fixed;
  for (const Camera& c : rig.cameras()) {
    std::string lens = c.lens().Name();
    if (lens.rfind("LENSMODEL_", 0) == 0) lens = lens.substr(10);
    // No "-0.000" from rounding noise.
    const auto clean = [](Eigen::Vector3d v) {
      for (int k = 0; k < 3; ++k)
        if (std::abs(v[k]) < 5e-4) v[k] = 0;
      return v;
    };
    const Eigen::Vector3d p = clean(c.CenterInWorld());
    // The optical (+z) axis of the camera, in world.
    const Eigen::Vector3d z =
        clean(c.cam_from_world().R().transpose() * Eigen::Vector3d::UnitZ());
    std::ostringstream pos, dir, size;
    pos << std::fixed << std::setprecision(3) << "(" << std::setw(7) << p[0] << ", "
        << std::setw(7) << p[1] << ", " << std::setw(7) << p[2] << ")";
    dir << std::fixed << std::setprecision(3) << "(" << std::setw(6) << z[0] << ", "
        << std::setw(6) << z[1] << ", " << std::setw(6) << z[2] << ")";
    size << c.width() << "x" << c.height();
    os << std::left << std::setw(static_cast<int>(w)) << c.name() << "  " << std::setw(24)
       << (lens.size() > 24 ? lens.substr(0, 21) + "..." : lens) << "  " << std::setw(11)
       << size.str() << "  " << std::right << std::setprecision(2);
    if (c.lens().HasCore())
      os << std::setw(9) << c.intrinsics()[0] << "  " << std::setw(9) << c.intrinsics()[1];
    else
      os << std::setw(9) << "-" << "  " << std::setw(9) << "-";
    os << "  " << std::setw(26) << pos.str() << "  " << std::setw(24) << dir.str() << "\n";
  }
  if (rig.size() > 1) {
    os << "\nbaselines (m):\n" << std::setw(static_cast<int>(w)) << "";
    for (size_t j = 1; j < rig.size(); ++j)
      os << "  " << std::setw(static_cast<int>(std::max<size_t>(w, 7))) << rig[j].name();
    os << "\n";
    for (size_t i = 0; i + 1 < rig.size(); ++i) {
      os << std::left << std::setw(static_cast<int>(w)) << rig[i].name() << std::right;
      for (size_t j = 1; j < rig.size(); ++j) {
        os << "  " << std::setw(static_cast<int>(std::max<size_t>(w, 7)));
        if (j <= i)
          os << "";
        else
          os << std::setprecision(3)
             << (rig[i].CenterInWorld() - rig[j].CenterInWorld()).norm();
      }
      os << "\n";
    }
  }
  return os.str();
}

// ---------------------------------------------------------------------------
// Plausibility (docs/rig_formats.md, "Plausibility checks")
// ---------------------------------------------------------------------------

namespace {

std::string Fixed(double v, int digits) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << v;
  return os.str();
}

std::string PointText(const Eigen::Vector3d& p) {
  return "(" + Fixed(p.x(), 3) + ", " + Fixed(p.y(), 3) + ", " + Fixed(p.z(), 3) + ")";
}

// The optical (+z) axis of a camera in world.
Eigen::Vector3d ViewDirection(const Camera& c) {
  return c.cam_from_world().R().transpose() * Eigen::Vector3d::UnitZ();
}

void CheckSpread(const Rig& rig, const std::string& source, std::vector<RigFinding>* out) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Camera& c : rig.cameras()) centroid += c.CenterInWorld() / rig.size();
  size_t farthest = 0, num_far = 0;
  double max_d = 0, min_d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < rig.size(); ++i) {
    const double d = (rig[i].CenterInWorld() - centroid).norm();
    min_d = std::min(min_d, d);
    num_far += d > kMaxCameraSpreadM ? 1 : 0;
    if (d > max_d) {
      max_d = d;
      farthest = i;
    }
  }
  if (!(max_d > kMaxCameraSpreadM)) return;
  out->push_back(
      {RigFindingSeverity::kError, "units",
       StrCat(source, ": camera '", rig[farthest].name(), "' is ", Fixed(max_d, 1),
              " m from the centroid of the ", rig.size(), " camera centres (", num_far,
              num_far == 1 ? " camera is" : " cameras are", " more than ", kMaxCameraSpreadM,
              " m from it, the closest ", Fixed(min_d, 1),
              " m): implausible for a human-scale capture. The translations "
              "are probably not metres: if they are millimetres give units: mm (centimetres: "
              "units: cm) - [metadata] units = \"mm\" in a .toml, units: mm in an OpenCV .yml, "
              "data.rig_units: mm in an experiment, --units mm for handbench rig")});
}

void CheckSamePoses(const Rig& rig, const std::string& source, std::vector<RigFinding>* out) {
  for (size_t i = 0; i < rig.size(); ++i) {
    for (size_t j = i + 1; j < rig.size(); ++j) {
      const Camera &a = rig[i], &b = rig[j];
      const double baseline = (a.CenterInWorld() - b.CenterInWorld()).norm();
      if (!(baseline < kSamePoseM)) continue;
      const Eigen::Matrix3d relative = a.cam_from_world().R() * b.cam_from_world().R().transpose();
      const double angle_deg = RadToDeg(Eigen::AngleAxisd(relative).angle());
      const std::string pair = StrCat(source, ": cameras '", a.name(), "' and '", b.name(), "'");
      if (angle_deg < kSamePoseDeg) {
        const bool same_intrinsics = a.lens() == b.lens() && a.intrinsics() == b.intrinsics() &&
                                     a.width() == b.width() && a.height() == b.height();
        out->push_back(
            {RigFindingSeverity::kError, "same_pose",
             StrCat(pair, " have the same pose (centres ", Fixed(baseline, 4),
                    " m apart, orientations ", Fixed(angle_deg, 3), " deg apart",
                    same_intrinsics ? ", and the same lens model, image size and intrinsics" : "",
                    "): two cameras cannot be in one place. One camera's calibration was "
                    "probably copied to the other, or the calibration did not solve for it; fix "
                    "the rig file or leave the camera out")});
      } else {
        out->push_back(
            {RigFindingSeverity::kWarning, "same_pose",
             StrCat(pair, " share a centre (", Fixed(baseline, 4), " m apart, orientations ",
                    Fixed(angle_deg, 1),
                    " deg apart): a zero baseline, nothing can be triangulated from this pair")});
      }
    }
  }
}

// Whether `p` is in front of the camera and its pinhole projection (fx, fy,
// cx, cy) lies within the image enlarged by half its size on every side
// (lenient, for lens distortion). Lens models without that core: in front.
bool LooksAt(const Camera& cam, const Eigen::Vector3d& p, std::string* why = nullptr) {
  const Eigen::Vector3d q = cam.cam_from_world() * p;
  if (!(q.z() > 0)) {
    if (why) *why = StrCat("is behind it (depth ", Fixed(q.z(), 3), " m)");
    return false;
  }
  if (!cam.lens().HasCore()) return true;
  const std::vector<double>& in = cam.intrinsics();
  const double u = in[0] * q.x() / q.z() + in[2], v = in[1] * q.y() / q.z() + in[3];
  const double w = cam.width(), h = cam.height();
  if (u >= -0.5 * w && u <= 1.5 * w && v >= -0.5 * h && v <= 1.5 * h) return true;
  if (why)
    *why = StrCat("is outside its view (it projects to pixel (", Fixed(u, 0), ", ", Fixed(v, 0),
                  ") of its ", cam.width(), "x", cam.height(), " image)");
  return false;
}

// Points where cameras' views may overlap: the least-squares intersection of
// all optical axes (when they are not all nearly parallel) and, per pair, the
// middle of the shortest segment between the two axes when it lies in front
// of both, and the point two baselines ahead of the pair's midpoint along
// their mean viewing direction when they face the same way.
std::vector<Eigen::Vector3d> CommonRegionCandidates(const Rig& rig) {
  std::vector<Eigen::Vector3d> out;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const Camera& c : rig.cameras()) {
    const Eigen::Vector3d d = ViewDirection(c);
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    b += P * c.CenterInWorld();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  if (eig.eigenvalues()[0] > 1e-3 * rig.size()) out.push_back(A.ldlt().solve(b));
  for (size_t i = 0; i < rig.size(); ++i) {
    for (size_t j = i + 1; j < rig.size(); ++j) {
      const Eigen::Vector3d ci = rig[i].CenterInWorld(), cj = rig[j].CenterInWorld();
      const Eigen::Vector3d di = ViewDirection(rig[i]), dj = ViewDirection(rig[j]);
      const Eigen::Vector3d w0 = ci - cj;
      const double cos = di.dot(dj), denom = 1 - cos * cos;
      if (denom > 1e-6) {
        const double s = (cos * dj.dot(w0) - di.dot(w0)) / denom;
        const double t = (dj.dot(w0) - cos * di.dot(w0)) / denom;
        if (s > 0 && t > 0) out.push_back(0.5 * (ci + s * di + cj + t * dj));
      }
      const double baseline = w0.norm();
      if (cos > 0 && baseline > 0)
        out.push_back(0.5 * (ci + cj) + 2 * baseline * (di + dj).normalized());
    }
  }
  return out;
}

void CheckCommonRegion(const Rig& rig, const std::string& source, std::vector<RigFinding>* out) {
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  size_t best_count = 0;
  for (const Eigen::Vector3d& p : CommonRegionCandidates(rig)) {
    size_t count = 0;
    for (const Camera& c : rig.cameras()) count += LooksAt(c, p) ? 1 : 0;
    if (count > best_count) {
      best_count = count;
      best = p;
    }
  }
  if (best_count < 2) {
    std::vector<std::string> axes;
    for (const Camera& c : rig.cameras())
      axes.push_back(StrCat(c.name(), " at ", PointText(c.CenterInWorld()), " looking along ",
                            PointText(ViewDirection(c))));
    out->push_back(
        {RigFindingSeverity::kError, "common_region",
         StrCat(source,
                ": no two cameras look at a common region (for no pair do the optical "
                "axes meet, or run side by side, in front of both cameras and within both "
                "views): ",
                Join(axes, "; "),
                ". Check that rotation and translation are "
                "cam_from_world (world to camera), not the cameras' poses in the world")});
    return;
  }
  for (const Camera& c : rig.cameras()) {
    std::string why;
    if (LooksAt(c, best, &why)) continue;
    out->push_back({RigFindingSeverity::kWarning, "common_region",
                    StrCat(source, ": camera '", c.name(),
                           "' does not look at the region the other cameras look at: the point ",
                           PointText(best), " m, seen by ", best_count, " of the ", rig.size(),
                           " cameras, ", why)});
  }
}

}  // namespace

std::vector<RigFinding> CheckRigPlausible(const Rig& rig, const std::string& source) {
  std::vector<RigFinding> findings;
  if (rig.size() < 2) return findings;
  CheckSpread(rig, source, &findings);
  CheckSamePoses(rig, source, &findings);
  CheckCommonRegion(rig, source, &findings);
  return findings;
}

std::vector<std::string> RequirePlausibleRig(const Rig& rig, const std::string& source) {
  std::vector<std::string> errors, warnings;
  for (const RigFinding& f : CheckRigPlausible(rig, source))
    (f.severity == RigFindingSeverity::kError ? errors : warnings).push_back(f.message);
  if (!errors.empty()) HB_THROW(Join(errors, "; "));
  return warnings;
}

}  // namespace hb
