#include "detectors/detections_h5.h"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "core/error.h"

namespace hb {

namespace {

constexpr const char* kFormat = "handbench detections";
constexpr int64_t kVersion = 1;

// An HDF5 id closed when it goes out of scope.
class Id {
 public:
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  Id(Id&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  hid_t get() const { return id_; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

void Quiet() {
  static const bool once = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)once;
}

hid_t Check(hid_t id, const std::string& file, const std::string& what) {
  if (id < 0) HB_THROW(file, ": HDF5 error while ", what);
  return id;
}

hid_t StringType() {
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  return t;
}

template <typename T>
void WriteNumberAttr(hid_t obj, const std::string& name, T value, hid_t mem, hid_t disk,
                     const std::string& file) {
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(Check(H5Acreate2(obj, name.c_str(), disk, space.get(), H5P_DEFAULT, H5P_DEFAULT), file,
             "creating attribute " + name),
       H5Aclose);
  if (H5Awrite(a.get(), mem, &value) < 0) HB_THROW(file, ": HDF5 error while writing ", name);
}

void WriteStringsAttr(hid_t obj, const std::string& name, const std::vector<std::string>& values,
                      const std::string& file) {
  Id t(StringType(), H5Tclose);
  std::vector<const char*> ptrs;
  for (const std::string& s : values) ptrs.push_back(s.c_str());
  const hsize_t n = values.size();
  // An empty list: `<name>_count` = 0 instead (docs/hdf5_schema.md "Rules").
  if (n == 0) {
    WriteNumberAttr<int64_t>(obj, name + "_count", 0, H5T_NATIVE_INT64, H5T_STD_I64LE, file);
    return;
  }
  Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Id a(Check(H5Acreate2(obj, name.c_str(), t.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), file,
             "creating attribute " + name),
       H5Aclose);
  if (H5Awrite(a.get(), t.get(), ptrs.data()) < 0)
    HB_THROW(file, ": HDF5 error while writing attribute ", name);
}

void WriteStringAttr(hid_t obj, const std::string& name, const std::string& value,
                     const std::string& file) {
  Id t(StringType(), H5Tclose);
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(Check(H5Acreate2(obj, name.c_str(), t.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), file,
             "creating attribute " + name),
       H5Aclose);
  const char* p = value.c_str();
  if (H5Awrite(a.get(), t.get(), &p) < 0) HB_THROW(file, ": HDF5 error while writing ", name);
}

std::vector<std::string> ReadStringsAttr(hid_t obj, const std::string& name,
                                         const std::string& where) {
  if (H5Aexists(obj, (name + "_count").c_str()) > 0) return {};
  if (H5Aexists(obj, name.c_str()) <= 0) HB_THROW(where, ": missing attribute '", name, "'");
  Id a(Check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), where, "opening attribute " + name),
       H5Aclose);
  Id space(H5Aget_space(a.get()), H5Sclose);
  Id ftype(H5Aget_type(a.get()), H5Tclose);
  if (H5Tget_class(ftype.get()) != H5T_STRING || !H5Tis_variable_str(ftype.get()))
    HB_THROW(where, ": attribute '", name, "' is not a variable-length string");
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  Id t(StringType(), H5Tclose);
  std::vector<char*> ptrs(std::max<hssize_t>(n, 1), nullptr);
  if (H5Aread(a.get(), t.get(), ptrs.data()) < 0)
    HB_THROW(where, ": HDF5 error while reading attribute ", name);
  std::vector<std::string> out;
  for (hssize_t i = 0; i < n; ++i) out.emplace_back(ptrs[i] ? ptrs[i] : "");
  H5Dvlen_reclaim(t.get(), space.get(), H5P_DEFAULT, ptrs.data());
  return out;
}

double ReadDoubleAttr(hid_t obj, const std::string& name, const std::string& where) {
  if (H5Aexists(obj, name.c_str()) <= 0) HB_THROW(where, ": missing attribute '", name, "'");
  Id a(Check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), where, "opening attribute " + name),
       H5Aclose);
  Id space(H5Aget_space(a.get()), H5Sclose);
  Id ftype(H5Aget_type(a.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(ftype.get());
  if ((cls != H5T_FLOAT && cls != H5T_INTEGER) || H5Sget_simple_extent_npoints(space.get()) != 1)
    HB_THROW(where, ": attribute '", name, "' is not one number");
  double v = 0;
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0)
    HB_THROW(where, ": HDF5 error while reading attribute ", name);
  return v;
}

void WriteDataset(hid_t group, const std::string& name, const std::vector<hsize_t>& dims,
                  const double* data, const std::string& units, const std::string& file) {
  Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_obj_track_times(dcpl.get(), 0);
  Id d(Check(H5Dcreate2(group, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, dcpl.get(),
                        H5P_DEFAULT),
             file, "creating dataset " + name),
       H5Dclose);
  if (H5Dwrite(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    HB_THROW(file, ": HDF5 error while writing dataset ", name);
  WriteStringAttr(d.get(), "units", units, file);
}

std::vector<double> ReadDataset(hid_t group, const std::string& name,
                                const std::vector<hsize_t>& want, const std::string& where) {
  if (H5Lexists(group, name.c_str(), H5P_DEFAULT) <= 0)
    HB_THROW(where, ": missing dataset '", name, "'");
  Id d(Check(H5Dopen2(group, name.c_str(), H5P_DEFAULT), where, "opening dataset " + name),
       H5Dclose);
  Id space(H5Dget_space(d.get()), H5Sclose);
  Id ftype(H5Dget_type(d.get()), H5Tclose);
  if (H5Tget_class(ftype.get()) != H5T_FLOAT)
    HB_THROW(where, ": dataset '", name, "' is not floating point");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> dims(std::max(rank, 0));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  if (dims != want) {
    std::vector<std::string> a, b;
    for (hsize_t x : dims) a.push_back(std::to_string(x));
    for (hsize_t x : want) b.push_back(std::to_string(x));
    HB_THROW(where, ": dataset '", name, "' has shape [", Join(a, ", "), "], expected [",
             Join(b, ", "), "] (frames x cameras x keypoints of the group's attributes)");
  }
  size_t n = 1;
  for (hsize_t x : dims) n *= x;
  std::vector<double> out(n);
  if (n > 0 && H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    HB_THROW(where, ": HDF5 error while reading dataset ", name);
  return out;
}

std::vector<std::string> Children(hid_t group) {
  std::vector<std::string> names;
  H5Literate(
      group, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->push_back(name);
        return 0;
      },
      &names);
  return names;
}

Id OpenFile(const std::string& path) {
  Quiet();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) HB_THROW(path, ": no such detections file");
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) HB_THROW(path, ": not an HDF5 file (or unreadable)");
  Id file(f, H5Fclose);
  bool ok = H5Aexists(file.get(), "format") > 0;
  if (ok) {
    const std::vector<std::string> v = ReadStringsAttr(file.get(), "format", path);
    ok = v.size() == 1 && v[0] == kFormat;
  }
  if (!ok)
    HB_THROW(path, ": not a handbench detections file (its root attribute 'format' is not \"",
             kFormat, "\"; handbench detect writes them)");
  const double version = ReadDoubleAttr(file.get(), "format_version", path);
  if (version != kVersion)
    HB_THROW(path, ": detections file format_version ", version, ", this handbench reads ",
             kVersion);
  return file;
}

}  // namespace

void WriteDetectionsFile(const std::string& path, const std::string& code_version,
                         const std::vector<StoredDetections>& entries) {
  Quiet();
  Id fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  H5Pset_link_creation_order(fcpl.get(), 0);
  Id file(Check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), path,
                "creating the file"),
          H5Fclose);
  WriteStringAttr(file.get(), "format", kFormat, path);
  WriteNumberAttr<int64_t>(file.get(), "format_version", kVersion, H5T_NATIVE_INT64, H5T_STD_I64LE,
                           path);
  WriteStringAttr(file.get(), "code_version", code_version, path);
  std::set<std::pair<std::string, std::string>> seen;
  Id lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  for (const StoredDetections& e : entries) {
    if (!seen.insert({e.trial_id, e.detector}).second)
      HB_THROW(path, ": trial '", e.trial_id, "' detector '", e.detector, "' written twice");
    if (e.trial_id.empty() || e.detector.empty() || e.trial_id.find('/') != std::string::npos ||
        e.detector.find('/') != std::string::npos)
      HB_THROW(path, ": trial id '", e.trial_id, "' and detector '", e.detector,
               "' must be non-empty and without '/'");
    const Observations2D& o = e.observations;
    if (static_cast<int>(e.cameras.size()) != o.num_cameras())
      HB_THROW(path, ": trial '", e.trial_id, "' detector '", e.detector, "': ", e.cameras.size(),
               " camera names for ", o.num_cameras(), " cameras");
    const std::string gpath = "/trials/" + e.trial_id + "/" + e.detector;
    Id gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
    H5Pset_obj_track_times(gcpl.get(), 0);
    Id g(Check(H5Gcreate2(file.get(), gpath.c_str(), lcpl.get(), gcpl.get(), H5P_DEFAULT), path,
               "creating group " + gpath),
         H5Gclose);
    WriteStringsAttr(g.get(), "cameras", e.cameras, path);
    WriteStringsAttr(g.get(), "keypoints", o.keypoints().names(), path);
    WriteStringAttr(g.get(), "keypoint_set", o.keypoints().name(), path);
    const double fps = o.num_frames() > 1 ? 1.0 / (o.timestamps_s()[1] - o.timestamps_s()[0]) : 0;
    WriteNumberAttr<double>(g.get(), "fps_hz", fps, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, path);
    WriteStringAttr(g.get(), "config", e.config_yaml, path);
    WriteStringsAttr(g.get(), "notes", e.notes, path);
    const size_t T = o.num_frames(), C = o.num_cameras(), J = o.num_keypoints();
    std::vector<double> uvc(T * C * J * 3);
    for (size_t i = 0; i < T * C * J; ++i) {
      const Detection2D& d = o.data()[i];
      uvc[3 * i] = d.u;
      uvc[3 * i + 1] = d.v;
      uvc[3 * i + 2] = d.confidence;
    }
    WriteDataset(g.get(), "uvc", {T, C, J, 3}, uvc.data(),
                 "u (px), v (px), confidence (0..1); missing = NaN with confidence 0", path);
    WriteDataset(g.get(), "timestamps", {T}, o.timestamps_s().data(), "s", path);
  }
  if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) HB_THROW(path, ": HDF5 error while flushing");
}

std::vector<std::pair<std::string, std::string>> ListDetections(const std::string& path) {
  Id file = OpenFile(path);
  std::vector<std::pair<std::string, std::string>> out;
  if (H5Lexists(file.get(), "trials", H5P_DEFAULT) <= 0) return out;
  Id trials(Check(H5Gopen2(file.get(), "trials", H5P_DEFAULT), path, "opening /trials"), H5Gclose);
  for (const std::string& t : Children(trials.get())) {
    Id g(Check(H5Gopen2(trials.get(), t.c_str(), H5P_DEFAULT), path, "opening /trials/" + t),
         H5Gclose);
    for (const std::string& d : Children(g.get())) out.emplace_back(t, d);
  }
  return out;
}

StoredDetections ReadDetections(const std::string& path, const std::string& trial_id,
                                const std::string& detector) {
  const std::vector<std::pair<std::string, std::string>> all = ListDetections(path);
  std::vector<std::string> in_trial, trials;
  for (const auto& [t, d] : all) {
    if (t == trial_id) in_trial.push_back(d);
    if (trials.empty() || trials.back() != t) trials.push_back(t);
  }
  if (in_trial.empty())
    HB_THROW(path, ": no detections of trial '", trial_id, "' (trials: ",
             trials.empty() ? "none" : Join(trials, ", "), ")");
  std::string label = detector;
  if (label.empty()) {
    if (in_trial.size() != 1)
      HB_THROW(path, ": trial '", trial_id, "' has detections of ", in_trial.size(),
               " detectors (", Join(in_trial, ", "), "): name one (h5_detector)");
    label = in_trial[0];
  } else if (std::find(in_trial.begin(), in_trial.end(), label) == in_trial.end()) {
    HB_THROW(path, ": trial '", trial_id, "' has no detector '", label, "' (detectors: ",
             Join(in_trial, ", "), ")");
  }
  Id file = OpenFile(path);
  const std::string gpath = "/trials/" + trial_id + "/" + label;
  const std::string where = path + ": " + gpath;
  Id g(Check(H5Gopen2(file.get(), gpath.c_str(), H5P_DEFAULT), path, "opening " + gpath),
       H5Gclose);
  StoredDetections out;
  out.trial_id = trial_id;
  out.detector = label;
  out.cameras = ReadStringsAttr(g.get(), "cameras", where);
  const std::vector<std::string> keypoints = ReadStringsAttr(g.get(), "keypoints", where);
  const std::vector<std::string> set_name = ReadStringsAttr(g.get(), "keypoint_set", where);
  out.config_yaml = ReadStringsAttr(g.get(), "config", where).at(0);
  out.notes = ReadStringsAttr(g.get(), "notes", where);
  const double fps = ReadDoubleAttr(g.get(), "fps_hz", where);
  if (out.cameras.empty() || keypoints.empty())
    HB_THROW(where, ": no cameras or no keypoints in its attributes");
  if (H5Lexists(g.get(), "timestamps", H5P_DEFAULT) <= 0)
    HB_THROW(where, ": missing dataset 'timestamps'");
  hsize_t T = 0;
  {
    Id ds(Check(H5Dopen2(g.get(), "timestamps", H5P_DEFAULT), where, "opening timestamps"),
          H5Dclose);
    Id tspace(H5Dget_space(ds.get()), H5Sclose);
    if (H5Sget_simple_extent_ndims(tspace.get()) != 1)
      HB_THROW(where, ": dataset 'timestamps' is not one-dimensional");
    H5Sget_simple_extent_dims(tspace.get(), &T, nullptr);
  }
  const hsize_t C = out.cameras.size(), J = keypoints.size();
  const std::vector<double> uvc = ReadDataset(g.get(), "uvc", {T, C, J, 3}, where);
  const std::vector<double> ts = ReadDataset(g.get(), "timestamps", {T}, where);
  const KeypointSet set(set_name.empty() ? "" : set_name[0], keypoints, {});
  out.observations = Observations2D(static_cast<int>(T), static_cast<int>(C), set, fps > 0 ? fps : 30);
  out.observations.mutable_timestamps_s() = ts;
  for (size_t i = 0; i < T * C * J; ++i) {
    const size_t t = i / (C * J), c = (i / J) % C, j = i % J;
    out.observations.Set(static_cast<int>(t), static_cast<int>(c), static_cast<int>(j), uvc[3 * i],
                         uvc[3 * i + 1], uvc[3 * i + 2]);
  }
  return out;
}

}  // namespace hb
