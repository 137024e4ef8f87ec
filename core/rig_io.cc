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
#include "core/rig_opencv.h"
#include "core/rig_toml.h"
#include "core/text_file.h"

namespace hb {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------
// Shared helpers (declared in core/rig_toml.h and core/rig_opencv.h)
// ---------------------------------------------------------------------------

namespace rig_internal {

void RethrowWithContext(const std::string& where, const std::exception& e) {
  throw Error(where + ": " + e.what());
}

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

}  // namespace rig_internal

using rig_internal::FormatOpenCvRig;
using rig_internal::MakeCamera;
using rig_internal::ReadOpenCvRig;
using rig_internal::Repr;
using rig_internal::RethrowWithContext;

namespace {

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

// The text with its comments blanked out, and where each top-level key's
// value starts.
struct CameramodelScan {
  std::string code;
  std::map<std::string, size_t> value_at;  // top-level key -> offset just after its ':'

  size_t SkipSpace(size_t i) const {
    while (i < code.size() && std::isspace(static_cast<unsigned char>(code[i]))) ++i;
    return i;
  }
};

// Blanks out comments (outside quotes) and checks quotes and brackets.
CameramodelScan ScanCameramodel(const std::string& path, const std::string& text) {
  CameramodelScan scan;
  std::string& code = scan.code;
  code = text;
  std::vector<std::pair<char, size_t>> open;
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
            scan.value_at[code.substr(quote_at + 1, i - quote_at - 1)] = j + 1;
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
  return scan;
}

// The value of top-level `key` as a flat list of numbers [a, b, ...] or
// (a, b, ...) of `expected` finite numbers (`meaning` says what they are).
std::vector<double> CameramodelNumbers(const std::string& path, const std::string& text,
                                       const CameramodelScan& scan, const std::string& key,
                                       size_t expected, const std::string& meaning) {
  const std::string& code = scan.code;
  size_t at = scan.SkipSpace(scan.value_at.at(key));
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
}

// mrcal's parser says only "Incomplete cameramodel" or "Error parsing ... at
// 57" on stderr and returns NULL. This scan of the text (a Python dict
// literal) finds what is wrong first, so that the error names the file, line
// and field. The text mrcal then parses is the same.
void PrecheckCameramodel(const std::string& path, const std::string& text) {
  const CameramodelScan scan = ScanCameramodel(path, text);
  const std::string& code = scan.code;

  // The keys mrcal needs.
  for (const char* key : {"lensmodel", "intrinsics", "imagersize", "extrinsics"})
    if (!scan.value_at.count(key))
      HB_THROW(path, ": missing key '", key,
               "' (a .cameramodel needs lensmodel, intrinsics, imagersize, extrinsics)");

  // lensmodel: a quoted name mrcal knows.
  size_t i = scan.SkipSpace(scan.value_at.at("lensmodel"));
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

  CameramodelNumbers(path, text, scan, "intrinsics", static_cast<size_t>(num_params),
                     "lens model " + lens_name + " has " + std::to_string(num_params) + " parameters");
  CameramodelNumbers(path, text, scan, "extrinsics", 6,
                     "rt_cam_ref: Rodrigues rotation, radians, then translation, metres");
  const std::vector<double> size =
      CameramodelNumbers(path, text, scan, "imagersize", 2, "width, height in pixels");
  for (double v : size)
    if (v < 1 || v != std::floor(v) || v > kMaxImageSidePx)
      HB_THROW(path, ":", LineOf(text, scan.value_at.at("imagersize")), ": imagersize = [",
               Repr(size[0]), ", ", Repr(size[1]),
               "]: width and height must be whole numbers of pixels in [1, ", kMaxImageSidePx, "]");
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
