#include "detectors/detections_h5.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "core/error.h"
#include "core/hdf5_io.h"

namespace hb {

namespace {

constexpr const char* kFormat = "handbench detections";
constexpr int64_t kVersion = 1;

using namespace h5;  // NOLINT(build/namespaces): the toolkit of this file

// Dataset `name` of `want` shape (the group's frames x cameras x keypoints).
std::vector<double> ReadShaped(hid_t group, const std::string& name,
                               const std::vector<hsize_t>& want, const std::string& where) {
  std::vector<hsize_t> dims = DatasetShape(group, name, where);
  if (dims != want)
    HB_THROW(where, ": dataset '", name, "' has shape ", ShapeText(dims), ", expected ",
             ShapeText(want), " (frames x cameras x keypoints of the group's attributes)");
  return ReadDataset<double>(group, name, &dims, where);
}

Handle OpenFile(const std::string& path) {
  Silence();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) HB_THROW(path, ": no such detections file");
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) HB_THROW(path, ": not an HDF5 file (or unreadable)");
  Handle file(f, H5Fclose);
  bool ok = H5Aexists(file.get(), "format") > 0;
  if (ok) {
    const std::vector<std::string> v = ReadStrings(file.get(), "format", path);
    ok = v.size() == 1 && v[0] == kFormat;
  }
  if (!ok)
    HB_THROW(path, ": not a handbench detections file (its root attribute 'format' is not \"",
             kFormat, "\"; handbench detect writes them)");
  const double version = ReadNumber<double>(file.get(), "format_version", path);
  if (version != kVersion)
    HB_THROW(path, ": detections file format_version ", version, ", this handbench reads ",
             kVersion);
  return file;
}

}  // namespace

void WriteDetectionsFile(const std::string& path, const std::string& code_version,
                         const std::vector<StoredDetections>& entries) {
  Silence();
  Handle fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  H5Pset_link_creation_order(fcpl.get(), 0);
  Handle file(Checked(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), path,
                "creating the file"),
          H5Fclose);
  WriteString(file.get(), "format", kFormat, path);
  WriteNumber<int64_t>(file.get(), "format_version", kVersion, path);
  WriteString(file.get(), "code_version", code_version, path);
  std::set<std::pair<std::string, std::string>> seen;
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
    Handle g = EnsureGroup(file.get(), gpath, path);
    WriteStrings(g.get(), "cameras", e.cameras, path);
    WriteStrings(g.get(), "keypoints", o.keypoints().names(), path);
    WriteString(g.get(), "keypoint_set", o.keypoints().name(), path);
    const double fps = o.num_frames() > 1 ? 1.0 / (o.timestamps_s()[1] - o.timestamps_s()[0]) : 0;
    WriteNumber<double>(g.get(), "fps_hz", fps, path);
    WriteString(g.get(), "config", e.config_yaml, path);
    WriteStrings(g.get(), "notes", e.notes, path);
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
  Handle file = OpenFile(path);
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string& t : ChildNames(file.get(), "/trials", path))
    for (const std::string& d : ChildNames(file.get(), "/trials/" + t, path)) out.emplace_back(t, d);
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
  Handle file = OpenFile(path);
  const std::string gpath = "/trials/" + trial_id + "/" + label;
  const std::string where = path + ": " + gpath;
  Handle g = OpenGroup(file.get(), gpath, path);
  StoredDetections out;
  out.trial_id = trial_id;
  out.detector = label;
  out.cameras = ReadStrings(g.get(), "cameras", where);
  const std::vector<std::string> keypoints = ReadStrings(g.get(), "keypoints", where);
  const std::vector<std::string> set_name = ReadStrings(g.get(), "keypoint_set", where);
  out.config_yaml = ReadStrings(g.get(), "config", where).at(0);
  out.notes = ReadStrings(g.get(), "notes", where);
  const double fps = ReadNumber<double>(g.get(), "fps_hz", where);
  if (out.cameras.empty() || keypoints.empty())
    HB_THROW(where, ": no cameras or no keypoints in its attributes");
  const std::vector<hsize_t> tdims = DatasetShape(g.get(), "timestamps", where);
  if (tdims.size() != 1) HB_THROW(where, ": dataset 'timestamps' is not one-dimensional");
  const hsize_t T = tdims[0];
  const hsize_t C = out.cameras.size(), J = keypoints.size();
  const std::vector<double> uvc = ReadShaped(g.get(), "uvc", {T, C, J, 3}, where);
  const std::vector<double> ts = ReadShaped(g.get(), "timestamps", {T}, where);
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
