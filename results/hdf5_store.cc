#include "results/hdf5_store.h"

#include <hdf5.h>

#include <algorithm>
#include <limits>
#include <cstring>
#include <functional>

#include "core/error.h"
#include "core/hdf5_io.h"

// Built on the HDF5 toolkit of core/hdf5_io.h (why the C API: there).

namespace hb {

namespace {

using namespace h5;  // NOLINT(build/namespaces): the toolkit of this file

// Coordinate kinds as the strings of CoordinateKindName, attribute `name`
// (written only when known, so that files without kinds stay as they were).
void WriteCoordinateKinds(hid_t obj, const std::string& name,
                          const std::vector<CoordinateKind>& kinds, size_t num_names,
                          const std::string& where, const std::string& fname) {
  if (kinds.empty()) {
    if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
    return;
  }
  if (kinds.size() != num_names)
    HB_THROW(fname, ": ", where, ": ", kinds.size(), " joint kinds for ", num_names,
             " joint names (expected one per name, or none when unknown)");
  std::vector<std::string> names;
  for (CoordinateKind kind : kinds) names.push_back(CoordinateKindName(kind));
  WriteStrings(obj, name, names, fname);
}

// The inverse; an absent attribute (files from before kinds were stored)
// reads as an empty vector (unknown kinds).
std::vector<CoordinateKind> ReadCoordinateKinds(hid_t obj, const std::string& name,
                                                size_t num_names, const std::string& where,
                                                const std::string& fname) {
  if (H5Aexists(obj, name.c_str()) <= 0) return {};
  const std::vector<std::string> names = ReadStrings(obj, name, fname);
  if (names.size() != num_names)
    HB_THROW(fname, ": ", where, ": attribute '", name, "' has ", names.size(), " entries for ",
             num_names, " joint names");
  std::vector<CoordinateKind> kinds;
  for (size_t q = 0; q < names.size(); ++q) {
    const std::optional<CoordinateKind> kind = CoordinateKindFromName(names[q]);
    if (!kind)
      HB_THROW(fname, ": ", where, ": attribute '", name, "' entry ", q, ": ",
               UnknownNameMessage("coordinate kind", names[q], CoordinateKindNames()));
    kinds.push_back(*kind);
  }
  return kinds;
}

// Determinacy per coordinate or scale group as a string attribute
// (DeterminacyName); written only when analysed, an absent attribute reads
// as an empty vector (not analysed: files from before it was stored).
void WriteDeterminacy(hid_t obj, const std::string& name, const std::vector<Determinacy>& values,
                      size_t num_names, const std::string& where, const std::string& fname) {
  if (values.empty()) {
    if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
    return;
  }
  if (values.size() != num_names)
    HB_THROW(fname, ": ", where, ": ", values.size(), " ", name, " entries for ", num_names,
             " names (expected one per name, or none)");
  std::vector<std::string> names;
  for (Determinacy d : values) names.push_back(DeterminacyName(d));
  WriteStrings(obj, name, names, fname);
}

std::vector<Determinacy> ReadDeterminacy(hid_t obj, const std::string& name, size_t num_names,
                                         const std::string& where, const std::string& fname) {
  if (H5Aexists(obj, name.c_str()) <= 0) return {};
  std::vector<Determinacy> out;
  for (const std::string& n : ReadStrings(obj, name, fname)) {
    const std::optional<Determinacy> d = DeterminacyFromName(n);
    if (!d)
      HB_THROW(fname, ": ", where, ": attribute ", name, " holds '", n,
               "'; allowed: determined, weak, unobserved");
    out.push_back(*d);
  }
  if (out.size() != num_names)
    HB_THROW(fname, ": ", where, ": attribute ", name, " has ", out.size(), " entries for ",
             num_names, " names");
  return out;
}

// ---- rig --------------------------------------------------------------------

void WriteRigGroup(hid_t file, const std::string& path, const Rig& rig, const std::string& fname) {
  if (Exists(file, path)) H5Ldelete(file, path.c_str(), H5P_DEFAULT);
  Handle g = EnsureGroup(file, path, fname);
  WriteStrings(g.get(), "camera_names", rig.Names(), fname);
  for (size_t i = 0; i < rig.size(); ++i) {
    const Camera& c = rig[i];
    CheckName("camera name", c.name());
    Handle cg = EnsureGroup(file, path + "/" + c.name(), fname);
    WriteString(cg.get(), "lens_model", c.lens().Name(), fname);
    const std::vector<int64_t> size = {c.width(), c.height()};
    WriteDataset(cg.get(), "image_size", {2}, size.data(), "px (width, height)", fname);
    WriteDataset(cg.get(), "intrinsics", {c.intrinsics().size()}, c.intrinsics().data(),
                 "mrcal order: fx, fy, cx, cy (px), then the lens model's distortions", fname);
    const std::vector<double> rt = c.cam_from_world().ToRt();
    WriteDataset(cg.get(), "rt_cam_from_world", {6}, rt.data(),
                 "Rodrigues rotation (rad), translation (m)", fname);
  }
}

Rig ReadRigGroup(hid_t file, const std::string& path, const std::string& fname) {
  Handle g = OpenGroup(file, path, fname);
  std::vector<Camera> cams;
  for (const std::string& name : ReadStrings(g.get(), "camera_names", fname)) {
    Handle cg = OpenGroup(file, path + "/" + name, fname);
    std::vector<hsize_t> dims;
    const auto size = ReadDataset<int64_t>(cg.get(), "image_size", &dims, fname);
    ExpectDims(dims, {2}, fname, path + "/" + name + "/image_size");
    auto intr = ReadDataset<double>(cg.get(), "intrinsics", &dims, fname);
    const auto rt = ReadDataset<double>(cg.get(), "rt_cam_from_world", &dims, fname);
    ExpectDims(dims, {6}, fname, path + "/" + name + "/rt_cam_from_world");
    try {
      cams.emplace_back(name, static_cast<int>(size[0]), static_cast<int>(size[1]),
                        LensModel::FromName(ReadString(cg.get(), "lens_model", fname)),
                        std::move(intr),
                        RigidTransform({rt[0], rt[1], rt[2]}, {rt[3], rt[4], rt[5]}));
    } catch (const Error& e) {
      HB_THROW(fname, ": ", path, "/", name, ": ", e.what());
    }
  }
  return Rig(std::move(cams));
}

bool SameRig(const Rig& a, const Rig& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].name() != b[i].name() || a[i].width() != b[i].width() ||
        a[i].height() != b[i].height() || !(a[i].lens() == b[i].lens()) ||
        a[i].intrinsics() != b[i].intrinsics() ||
        a[i].cam_from_world().ToRt() != b[i].cam_from_world().ToRt())
      return false;
  }
  return true;
}

KeypointSet ReadKeypointsGroup(hid_t file, const std::string& path, const std::string& fname) {
  Handle k = OpenGroup(file, path, fname);
  std::vector<hsize_t> dims;
  const auto edges = ReadDataset<int64_t>(k.get(), "edges", &dims, fname);
  std::vector<std::pair<int, int>> e;
  for (size_t i = 0; i + 1 < edges.size(); i += 2)
    e.emplace_back(static_cast<int>(edges[i]), static_cast<int>(edges[i + 1]));
  const auto hand = ReadDataset<int64_t>(k.get(), "hand_indices", &dims, fname);
  try {
    return KeypointSet(ReadString(k.get(), "set_name", fname), ReadStrings(k.get(), "names", fname),
                       e, std::vector<int>(hand.begin(), hand.end()));
  } catch (const Error& ex) {
    HB_THROW(fname, ": ", path, ": ", ex.what());
  }
}

std::string TrialPath(const std::string& id) {
  CheckName("trial id", id);
  return "/trials/" + id;
}

}  // namespace

// ---- ResultFile ---------------------------------------------------------------

ResultFile::ResultFile(std::string path, int64_t file_id, bool writable)
    : path_(std::move(path)), file_(file_id), writable_(writable) {}

ResultFile::~ResultFile() {
  if (file_ >= 0) H5Fclose(file_);
}
ResultFile::ResultFile(ResultFile&& o) noexcept
    : path_(std::move(o.path_)), file_(o.file_), writable_(o.writable_) {
  o.file_ = -1;
}
ResultFile& ResultFile::operator=(ResultFile&& o) noexcept {
  if (file_ >= 0) H5Fclose(file_);
  path_ = std::move(o.path_);
  file_ = o.file_;
  writable_ = o.writable_;
  o.file_ = -1;
  return *this;
}

ResultFile ResultFile::Create(const std::string& path) {
  Silence();
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0)
    HB_THROW(path, ": cannot create HDF5 file (does the directory exist and is it writable?)");
  return ResultFile(path, f, true);
}

ResultFile ResultFile::Open(const std::string& path) {
  Silence();
  FILE* probe = std::fopen(path.c_str(), "rb");
  if (!probe) HB_THROW(path, ": cannot open file for reading");
  std::fclose(probe);
  if (H5Fis_hdf5(path.c_str()) <= 0)
    HB_THROW(path, ": not an HDF5 file (or its header is damaged)");
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) HB_THROW(path, ": cannot open HDF5 file (truncated or corrupt?)");
  return ResultFile(path, f, false);
}

void ResultFile::Flush() {
  if (file_ >= 0 && writable_) H5Fflush(file_, H5F_SCOPE_GLOBAL);
}

void ResultFile::WriteMeta(const RunMetadata& meta) {
  Handle g = EnsureGroup(file_, "/meta", path_);
  WriteString(g.get(), "config", meta.config_yaml, path_);
  // A new config makes a previously written effective config stale.
  if (H5Aexists(g.get(), "effective_config") > 0) H5Adelete(g.get(), "effective_config");
  WriteNumber<uint64_t>(g.get(), "seed", meta.seed, path_);
  WriteString(g.get(), "code_version", meta.code_version, path_);
  WriteString(g.get(), "kind", meta.kind, path_);
  std::vector<std::string> libs, versions;
  for (const auto& [lib, version] : meta.dependency_versions) {
    libs.push_back(lib);
    versions.push_back(version);
  }
  WriteStrings(g.get(), "dependency_names", libs, path_);
  WriteStrings(g.get(), "dependency_versions", versions, path_);
  WriteNumber<int64_t>(g.get(), "schema_version", 1, path_);
}

RunMetadata ResultFile::ReadMeta() const {
  Handle g = OpenGroup(file_, "/meta", path_);
  RunMetadata m;
  m.config_yaml = ReadString(g.get(), "config", path_);
  m.seed = ReadNumber<uint64_t>(g.get(), "seed", path_);
  m.code_version = ReadString(g.get(), "code_version", path_);
  m.kind = ReadString(g.get(), "kind", path_);
  if (H5Aexists(g.get(), "schema_version") > 0) {
    const int64_t version = ReadNumber<int64_t>(g.get(), "schema_version", path_);
    if (version != 1)
      HB_THROW(path_, ": /meta schema_version = ", version,
               ": this handbench reads schema version 1 (docs/hdf5_schema.md)");
  }
  const auto libs = ReadStrings(g.get(), "dependency_names", path_);
  const auto versions = ReadStrings(g.get(), "dependency_versions", path_);
  if (libs.size() != versions.size()) HB_THROW(path_, ": /meta dependency lists differ in length");
  for (size_t i = 0; i < libs.size(); ++i) m.dependency_versions.emplace_back(libs[i], versions[i]);
  return m;
}

void ResultFile::WriteEffectiveConfig(const std::string& yaml) {
  Handle g = OpenGroup(file_, "/meta", path_);
  WriteString(g.get(), "effective_config", yaml, path_);
}

std::string ResultFile::ReadEffectiveConfig() const {
  Handle g = OpenGroup(file_, "/meta", path_);
  if (H5Aexists(g.get(), "effective_config") <= 0) return "";
  return ReadString(g.get(), "effective_config", path_);
}

void ResultFile::WriteRig(const Rig& rig) { WriteRigGroup(file_, "/rig", rig, path_); }
Rig ResultFile::ReadRig() const { return ReadRigGroup(file_, "/rig", path_); }

void ResultFile::WriteTrial(const Trial& trial) {
  const std::string tp = TrialPath(trial.id);
  Handle g = EnsureGroup(file_, tp, path_);
  WriteString(g.get(), "subject", trial.subject, path_);
  WriteString(g.get(), "task", trial.task, path_);
  // Videos (recordings only): written only when present, so files of trials
  // without videos are unchanged and files from before still read.
  if (!trial.video_paths.empty()) {
    if (trial.video_paths.size() != trial.rig.size())
      HB_THROW(path_, ": trial '", trial.id, "': ", trial.video_paths.size(),
               " video paths for a rig of ", trial.rig.size(), " cameras");
    WriteStrings(g.get(), "video_paths", trial.video_paths, path_);
  } else if (H5Aexists(g.get(), "video_paths") > 0) {
    H5Adelete(g.get(), "video_paths");
  }
  // Rig: shared /rig when equal, else the trial's own.
  const bool shared = Exists(file_, "/rig") && SameRig(ReadRig(), trial.rig);
  if (!shared) WriteRigGroup(file_, tp + "/rig", trial.rig, path_);
  // Keypoints.
  {
    Handle k = EnsureGroup(file_, tp + "/keypoints", path_);
    const KeypointSet& ks = trial.keypoints;
    WriteString(k.get(), "set_name", ks.name(), path_);
    WriteStrings(k.get(), "names", ks.names(), path_);
    std::vector<int64_t> edges;
    for (auto [a, b] : ks.edges()) {
      edges.push_back(a);
      edges.push_back(b);
    }
    WriteDataset(k.get(), "edges", {ks.edges().size(), 2}, edges.data(), "keypoint index", path_);
    const std::vector<int64_t> hand(ks.hand_indices().begin(), ks.hand_indices().end());
    WriteDataset(k.get(), "hand_indices", {hand.size()}, hand.data(), "keypoint index", path_);
  }
  if (trial.ground_truth) {
    const GroundTruth& gt = *trial.ground_truth;
    Handle h = EnsureGroup(file_, tp + "/ground_truth", path_);
    const hsize_t T = gt.keypoints_in_world.num_frames(), J = gt.keypoints_in_world.num_points();
    WriteDataset(h.get(), "keypoints_in_world", {T, J, 3}, gt.keypoints_in_world.data().data(),
                 "m", path_);
    WriteStrings(h.get(), "joint_names", gt.joint_names, path_);
    WriteCoordinateKinds(h.get(), "joint_kinds", gt.joint_kinds, gt.joint_names.size(),
                         "trial '" + trial.id + "': ground truth", path_);
    const hsize_t Q = gt.joint_names.size();
    if (gt.joint_angles.size() != T * Q)
      HB_THROW(path_, ": trial '", trial.id, "': ground truth has ", gt.joint_angles.size(),
               " joint angles for ", T, " frames x ", Q, " coordinates");
    WriteDataset(h.get(), "joint_angles", {T, Q}, gt.joint_angles.data(),
                 "rad (m for translations)", path_);
    WriteStrings(h.get(), "scale_group_names", gt.scale_group_names, path_);
    WriteDataset(h.get(), "scales", {gt.scales.size()}, gt.scales.data(), "1", path_);
    WriteDataset(h.get(), "marker_offsets", {gt.marker_offsets_m.size() / 3, 3},
                 gt.marker_offsets_m.data(), "m", path_);
    const hsize_t C = trial.rig.size();
    if (!gt.occluded.empty() && gt.occluded.size() != T * C * J)
      HB_THROW(path_, ": trial '", trial.id, "': occlusion flags have ", gt.occluded.size(),
               " entries for ", T, "x", C, "x", J);
    WriteDataset(h.get(), "occluded", {gt.occluded.empty() ? 0 : T, C, J}, gt.occluded.data(),
                 "1 = hidden by the model's geoms", path_);
  }
  for (const auto& [det, obs] : trial.observations) WriteObservations(trial.id, det, obs);
}

Trial ResultFile::ReadTrial(const std::string& trial_id) const {
  const std::string tp = TrialPath(trial_id);
  Handle g = OpenGroup(file_, tp, path_);
  Trial t;
  t.id = trial_id;
  t.subject = ReadString(g.get(), "subject", path_);
  t.task = ReadString(g.get(), "task", path_);
  t.rig = Exists(file_, tp + "/rig") ? ReadRigGroup(file_, tp + "/rig", path_) : ReadRig();
  t.keypoints = ReadKeypointsGroup(file_, tp + "/keypoints", path_);
  if (H5Aexists(g.get(), "video_paths") > 0) {
    t.video_paths = ReadStrings(g.get(), "video_paths", path_);
    if (t.video_paths.size() != t.rig.size())
      HB_THROW(path_, ": ", tp, ": attribute 'video_paths' has ", t.video_paths.size(),
               " entries for a rig of ", t.rig.size(), " cameras");
  }
  if (Exists(file_, tp + "/ground_truth")) {
    Handle h = OpenGroup(file_, tp + "/ground_truth", path_);
    GroundTruth gt;
    std::vector<hsize_t> dims;
    auto kp = ReadDataset<double>(h.get(), "keypoints_in_world", &dims, path_);
    if (dims.size() != 3 || dims[2] != 3)
      HB_THROW(path_, ": ", tp, "/ground_truth/keypoints_in_world must be [T][J][3]");
    gt.keypoints_in_world = Points3D(dims[0], dims[1]);
    gt.keypoints_in_world.mutable_data() = std::move(kp);
    gt.joint_names = ReadStrings(h.get(), "joint_names", path_);
    gt.joint_kinds = ReadCoordinateKinds(h.get(), "joint_kinds", gt.joint_names.size(),
                                         tp + "/ground_truth", path_);
    gt.joint_angles = ReadDataset<double>(h.get(), "joint_angles", &dims, path_);
    gt.scale_group_names = ReadStrings(h.get(), "scale_group_names", path_);
    gt.scales = ReadDataset<double>(h.get(), "scales", &dims, path_);
    gt.marker_offsets_m = ReadDataset<double>(h.get(), "marker_offsets", &dims, path_);
    gt.occluded = ReadDataset<uint8_t>(h.get(), "occluded", &dims, path_);
    t.ground_truth = std::move(gt);
  }
  for (const std::string& det : Detectors(trial_id))
    t.observations.emplace(det, ReadObservations(trial_id, det));
  return t;
}

std::vector<std::string> ResultFile::TrialIds() const { return ChildNames(file_, "/trials", path_); }

void ResultFile::WriteObservations(const std::string& trial_id, const std::string& detector,
                                   const Observations2D& obs) {
  CheckName("detector name", detector);
  const std::string p = TrialPath(trial_id) + "/detections/" + detector;
  if (Exists(file_, p)) H5Ldelete(file_, p.c_str(), H5P_DEFAULT);
  Handle g = EnsureGroup(file_, p, path_);
  const hsize_t T = obs.num_frames(), C = obs.num_cameras(), J = obs.num_keypoints();
  std::vector<double> uvc;
  uvc.reserve(T * C * J * 3);
  for (const Detection2D& d : obs.data()) {
    uvc.push_back(d.u);
    uvc.push_back(d.v);
    uvc.push_back(d.confidence);
  }
  WriteDataset(g.get(), "uvc", {T, C, J, 3}, uvc.data(),
               "u (px), v (px), confidence (0..1); missing = NaN with confidence 0", path_);
  WriteDataset(g.get(), "timestamps", {T}, obs.timestamps_s().data(), "s", path_);
  WriteStrings(g.get(), "keypoint_names", obs.keypoints().names(), path_);
}

void ResultFile::WriteDetectionNotes(const std::string& trial_id, const std::string& detector,
                                     const std::vector<std::string>& notes) {
  const std::string p = TrialPath(trial_id) + "/detections/" + detector;
  Handle g = OpenGroup(file_, p, path_);
  WriteStrings(g.get(), "notes", notes, path_);
}

std::vector<std::string> ResultFile::ReadDetectionNotes(const std::string& trial_id,
                                                        const std::string& detector) const {
  const std::string p = TrialPath(trial_id) + "/detections/" + detector;
  Handle g = OpenGroup(file_, p, path_);
  if (H5Aexists(g.get(), "notes") <= 0 && H5Aexists(g.get(), "notes_count") <= 0) return {};
  return ReadStrings(g.get(), "notes", path_);
}

Observations2D ResultFile::ReadObservations(const std::string& trial_id,
                                            const std::string& detector) const {
  const std::string tp = TrialPath(trial_id);
  const std::string p = tp + "/detections/" + detector;
  Handle g = OpenGroup(file_, p, path_);
  std::vector<hsize_t> dims;
  const auto uvc = ReadDataset<double>(g.get(), "uvc", &dims, path_);
  if (dims.size() != 4 || dims[3] != 3) HB_THROW(path_, ": ", p, "/uvc must be [T][C][J][3]");
  const auto ts = ReadDataset<double>(g.get(), "timestamps", nullptr, path_);
  const auto names = ReadStrings(g.get(), "keypoint_names", path_);
  // The keypoint set (with edges) lives with the trial; fall back to names only.
  KeypointSet ks = Exists(file_, tp + "/keypoints") ? ReadKeypointsGroup(file_, tp + "/keypoints", path_)
                                                    : KeypointSet(detector, names, {});
  if (ks.names() != names)
    HB_THROW(path_, ": ", p, ": keypoint names differ from the trial's keypoint set");
  if (ts.size() != dims[0]) HB_THROW(path_, ": ", p, ": ", ts.size(), " timestamps for ", dims[0], " frames");
  if (dims[2] != names.size())
    HB_THROW(path_, ": ", p, "/uvc has ", dims[2], " keypoints, keypoint_names ", names.size());
  if (dims[0] > static_cast<hsize_t>(std::numeric_limits<int>::max()) ||
      dims[1] > static_cast<hsize_t>(std::numeric_limits<int>::max()))
    HB_THROW(path_, ": ", p, "/uvc: ", dims[0], " frames x ", dims[1], " cameras is too large");
  Observations2D obs(dims[0], dims[1], ks, 1.0);
  obs.mutable_timestamps_s() = ts;
  size_t i = 0;
  for (hsize_t t = 0; t < dims[0]; ++t)
    for (hsize_t c = 0; c < dims[1]; ++c)
      for (hsize_t j = 0; j < dims[2]; ++j, i += 3) {
        const double confidence = uvc[i + 2];
        if (!(confidence >= 0 && confidence <= 1))
          HB_THROW(path_, ": ", p, "/uvc[", t, "][", c, "][", j, "] confidence = ", confidence,
                   ": must be in [0, 1]");
        obs.Set(t, c, j, uvc[i], uvc[i + 1], confidence);
      }
  return obs;
}

std::vector<std::string> ResultFile::Detectors(const std::string& trial_id) const {
  return ChildNames(file_, TrialPath(trial_id) + "/detections", path_);
}

void ResultFile::WriteReconstruction(const std::string& trial_id, const std::string& detector,
                                     const std::string& method, const Reconstruction& r) {
  CheckName("detector name", detector);
  CheckName("method name", method);
  const std::string p = TrialPath(trial_id) + "/results/" + detector + "/" + method;
  if (Exists(file_, p)) H5Ldelete(file_, p.c_str(), H5P_DEFAULT);
  Handle g = EnsureGroup(file_, p, path_);
  const hsize_t T = r.keypoints_in_world.num_frames(), J = r.keypoints_in_world.num_points();
  WriteDataset(g.get(), "keypoints_in_world", {T, J, 3}, r.keypoints_in_world.data().data(), "m",
               path_);
  std::vector<uint8_t> status(r.point_status.size());
  for (size_t i = 0; i < status.size(); ++i) status[i] = static_cast<uint8_t>(r.point_status[i]);
  WriteDataset(g.get(), "point_status", {status.empty() ? 0 : T, J}, status.data(),
               "0 valid, 1 too_few_views, 2 degenerate, 3 behind_camera, 4 interpolated, 5 failed, 6 no_marker",
               path_);
  WriteDataset(g.get(), "point_confidence", {r.point_confidence.empty() ? 0 : T, J},
               r.point_confidence.data(), "0..1", path_);
  WriteStrings(g.get(), "joint_names", r.joint_names, path_);
  WriteCoordinateKinds(g.get(), "joint_kinds", r.joint_kinds, r.joint_names.size(), p, path_);
  WriteDeterminacy(g.get(), "joint_determinacy", r.joint_determinacy, r.joint_names.size(), p,
                   path_);
  WriteDeterminacy(g.get(), "scale_determinacy", r.scale_determinacy, r.scale_group_names.size(), p,
                   path_);
  if (!r.joint_std.empty()) {
    if (r.joint_std.size() != r.joint_names.size() ||
        r.scale_std.size() != r.scale_group_names.size())
      HB_THROW(path_, ": ", p, ": ", r.joint_std.size(), " joint and ", r.scale_std.size(),
               " scale standard deviations for ", r.joint_names.size(), " coordinates and ",
               r.scale_group_names.size(), " scale groups");
    WriteDataset(g.get(), "joint_std", {r.joint_std.size()}, r.joint_std.data(),
                 "rad (m for translations); NaN = unobserved", path_);
    WriteDataset(g.get(), "scale_std", {r.scale_std.size()}, r.scale_std.data(), "1", path_);
  }
  if (!r.frame_converged.empty()) {
    if (r.frame_converged.size() != T)
      HB_THROW(path_, ": ", p, ": ", r.frame_converged.size(), " frame convergence flags for ", T,
               " frames");
    WriteDataset(g.get(), "frame_converged", {T}, r.frame_converged.data(),
                 "1 = the frame's solve met its convergence test", path_);
  }
  const hsize_t Q = r.joint_names.size();
  WriteDataset(g.get(), "joint_angles", {Q ? T : 0, Q}, r.joint_angles.data(),
               "rad (m for translations)", path_);
  WriteStrings(g.get(), "scale_group_names", r.scale_group_names, path_);
  WriteDataset(g.get(), "scales", {r.scales.size()}, r.scales.data(), "1", path_);
  WriteDataset(g.get(), "marker_offsets", {r.marker_offsets_m.size() / 3, 3},
               r.marker_offsets_m.data(), "m", path_);
  Handle s = EnsureGroup(file_, p + "/solver", path_);
  WriteNumber<int64_t>(s.get(), "iterations", r.summary.iterations, path_);
  WriteNumber<double>(s.get(), "initial_cost", r.summary.initial_cost, path_);
  WriteNumber<double>(s.get(), "final_cost", r.summary.final_cost, path_);
  WriteNumber<int64_t>(s.get(), "converged", r.summary.converged ? 1 : 0, path_);
  WriteNumber<int64_t>(s.get(), "solves", r.summary.solves, path_);
  WriteNumber<int64_t>(s.get(), "solves_not_converged", r.summary.solves_not_converged, path_);
  WriteString(s.get(), "message", r.summary.message, path_);
  // Wall time is the one value that differs between identical runs; it lives
  // in its own attribute so that determinism checks can skip it.
  WriteNumber<double>(s.get(), "wall_seconds", r.summary.seconds, path_);
}

Reconstruction ResultFile::ReadReconstruction(const std::string& trial_id,
                                              const std::string& detector,
                                              const std::string& method) const {
  const std::string p = TrialPath(trial_id) + "/results/" + detector + "/" + method;
  Handle g = OpenGroup(file_, p, path_);
  Reconstruction r;
  std::vector<hsize_t> dims;
  auto kp = ReadDataset<double>(g.get(), "keypoints_in_world", &dims, path_);
  if (dims.size() != 3 || dims[2] != 3) HB_THROW(path_, ": ", p, "/keypoints_in_world must be [T][J][3]");
  r.keypoints_in_world = Points3D(dims[0], dims[1]);
  r.keypoints_in_world.mutable_data() = std::move(kp);
  const auto status = ReadDataset<uint8_t>(g.get(), "point_status", nullptr, path_);
  for (uint8_t s : status) {
    if (s > static_cast<uint8_t>(PointStatus::kNoMarker))
      HB_THROW(path_, ": ", p, "/point_status holds unknown status ", int(s));
    r.point_status.push_back(static_cast<PointStatus>(s));
  }
  r.point_confidence = ReadDataset<double>(g.get(), "point_confidence", nullptr, path_);
  r.joint_names = ReadStrings(g.get(), "joint_names", path_);
  r.joint_kinds = ReadCoordinateKinds(g.get(), "joint_kinds", r.joint_names.size(), p, path_);
  r.joint_determinacy =
      ReadDeterminacy(g.get(), "joint_determinacy", r.joint_names.size(), p, path_);
  r.joint_angles = ReadDataset<double>(g.get(), "joint_angles", nullptr, path_);
  r.scale_group_names = ReadStrings(g.get(), "scale_group_names", path_);
  r.scales = ReadDataset<double>(g.get(), "scales", nullptr, path_);
  r.marker_offsets_m = ReadDataset<double>(g.get(), "marker_offsets", nullptr, path_);
  r.scale_determinacy =
      ReadDeterminacy(g.get(), "scale_determinacy", r.scale_group_names.size(), p, path_);
  if (H5Lexists(g.get(), "joint_std", H5P_DEFAULT) > 0) {
    r.joint_std = ReadDataset<double>(g.get(), "joint_std", nullptr, path_);
    r.scale_std = ReadDataset<double>(g.get(), "scale_std", nullptr, path_);
    if (r.joint_std.size() != r.joint_names.size() ||
        r.scale_std.size() != r.scale_group_names.size())
      HB_THROW(path_, ": ", p, ": joint_std/scale_std have ", r.joint_std.size(), "/",
               r.scale_std.size(), " values for ", r.joint_names.size(), "/",
               r.scale_group_names.size(), " names");
  }
  if (H5Lexists(g.get(), "frame_converged", H5P_DEFAULT) > 0) {
    r.frame_converged = ReadDataset<uint8_t>(g.get(), "frame_converged", nullptr, path_);
    if (r.frame_converged.size() != static_cast<size_t>(r.keypoints_in_world.num_frames()))
      HB_THROW(path_, ": ", p, "/frame_converged has ", r.frame_converged.size(), " values for ",
               r.keypoints_in_world.num_frames(), " frames");
  }
  Handle s = OpenGroup(file_, p + "/solver", path_);
  r.summary.iterations = static_cast<int>(ReadNumber<int64_t>(s.get(), "iterations", path_));
  r.summary.initial_cost = ReadNumber<double>(s.get(), "initial_cost", path_);
  r.summary.final_cost = ReadNumber<double>(s.get(), "final_cost", path_);
  r.summary.converged = ReadNumber<int64_t>(s.get(), "converged", path_) != 0;
  r.summary.solves = static_cast<int>(ReadOptionalInt(s.get(), "solves", 0, path_));
  r.summary.solves_not_converged =
      static_cast<int>(ReadOptionalInt(s.get(), "solves_not_converged", 0, path_));
  r.summary.message = ReadString(s.get(), "message", path_);
  r.summary.seconds = ReadNumber<double>(s.get(), "wall_seconds", path_);
  return r;
}

std::vector<std::string> ResultFile::Methods(const std::string& trial_id,
                                             const std::string& detector) const {
  return ChildNames(file_, TrialPath(trial_id) + "/results/" + detector, path_);
}

void ResultFile::WriteTaskRecord(const TaskRecord& r) {
  CheckName("task id", r.id);
  const std::string p = "/tasks/" + r.id;
  if (Exists(file_, p)) H5Ldelete(file_, p.c_str(), H5P_DEFAULT);
  Handle g = EnsureGroup(file_, p, path_);
  WriteString(g.get(), "trial_id", r.trial_id, path_);
  WriteString(g.get(), "subject", r.subject, path_);
  WriteString(g.get(), "task", r.task, path_);
  WriteString(g.get(), "detector", r.detector, path_);
  WriteString(g.get(), "method", r.method, path_);
  WriteNumber<int64_t>(g.get(), "sweep_point", r.sweep_point, path_);
  WriteString(g.get(), "sweep_label", r.sweep_label, path_);
  WriteString(g.get(), "status", r.status, path_);
  WriteString(g.get(), "error", r.error, path_);
  WriteNumber<int64_t>(g.get(), "solves", r.solves, path_);
  WriteNumber<int64_t>(g.get(), "solves_not_converged", r.solves_not_converged, path_);
  WriteString(g.get(), "config", r.config_yaml, path_);
  // Optional: records from files written before trial hashes have none.
  if (!r.trial_data_hash.empty()) WriteString(g.get(), "trial_data_hash", r.trial_data_hash, path_);
  std::vector<std::string> names;
  std::vector<double> values;
  for (const auto& [n, v] : r.metrics) {
    names.push_back(n);
    values.push_back(v);
  }
  WriteStrings(g.get(), "metric_names", names, path_);
  WriteDataset(g.get(), "metrics", {values.size()}, values.data(),
               "per metric_names; unit in each name", path_);
  WriteStrings(g.get(), "notes", r.notes, path_);
  WriteDataset(g.get(), "gc_curve_thresholds", {r.gc_curve_thresholds_px.size()},
               r.gc_curve_thresholds_px.data(), "px", path_);
  WriteDataset(g.get(), "gc_curve", {r.gc_curve.size()}, r.gc_curve.data(), "fraction (0..1)",
               path_);
  WriteNumber<double>(g.get(), "wall_seconds", r.wall_seconds, path_);
}

namespace {
bool IsHex16(const std::string& s) {
  return s.size() == 16 && s.find_first_not_of("0123456789abcdef") == std::string::npos;
}
}  // namespace

void ResultFile::WriteTrialDataHash(const std::string& trial_id, const std::string& hash) {
  if (!IsHex16(hash))
    HB_THROW(path_, ": trial '", trial_id, "': trial data hash '", hash,
             "' is not 16 lowercase hex digits");
  Handle g = OpenGroup(file_, TrialPath(trial_id), path_);
  WriteString(g.get(), "trial_data_hash", hash, path_);
}

std::string ResultFile::ReadTrialDataHash(const std::string& trial_id) const {
  Handle g = OpenGroup(file_, TrialPath(trial_id), path_);
  if (H5Aexists(g.get(), "trial_data_hash") <= 0) return "";
  const std::string hash = ReadString(g.get(), "trial_data_hash", path_);
  if (!IsHex16(hash))
    HB_THROW(path_, ": ", TrialPath(trial_id), ": attribute trial_data_hash = '", hash,
             "'; must be 16 lowercase hex digits");
  return hash;
}

TaskRecord ResultFile::ReadTaskRecord(const std::string& task_id) const {
  CheckName("task id", task_id);
  Handle g = OpenGroup(file_, "/tasks/" + task_id, path_);
  TaskRecord r;
  r.id = task_id;
  r.trial_id = ReadString(g.get(), "trial_id", path_);
  r.subject = ReadString(g.get(), "subject", path_);
  r.task = ReadString(g.get(), "task", path_);
  r.detector = ReadString(g.get(), "detector", path_);
  r.method = ReadString(g.get(), "method", path_);
  r.sweep_point = static_cast<int>(ReadNumber<int64_t>(g.get(), "sweep_point", path_));
  r.sweep_label = ReadString(g.get(), "sweep_label", path_);
  r.status = ReadString(g.get(), "status", path_);
  if (r.status != "ok" && r.status != "failed")
    HB_THROW(path_, ": /tasks/", task_id, ": attribute status = '", r.status,
             "': expected ok or failed");
  r.error = ReadString(g.get(), "error", path_);
  r.config_yaml = ReadString(g.get(), "config", path_);
  if (H5Aexists(g.get(), "trial_data_hash") > 0) {
    r.trial_data_hash = ReadString(g.get(), "trial_data_hash", path_);
    if (!IsHex16(r.trial_data_hash))
      HB_THROW(path_, ": /tasks/", task_id, ": attribute trial_data_hash = '", r.trial_data_hash,
               "'; must be 16 lowercase hex digits");
  }
  const auto names = ReadStrings(g.get(), "metric_names", path_);
  const auto values = ReadDataset<double>(g.get(), "metrics", nullptr, path_);
  if (names.size() != values.size())
    HB_THROW(path_, ": /tasks/", task_id, ": ", names.size(), " metric names for ", values.size(),
             " values");
  for (size_t i = 0; i < names.size(); ++i) r.metrics.emplace_back(names[i], values[i]);
  r.notes = ReadStrings(g.get(), "notes", path_);
  r.gc_curve_thresholds_px = ReadDataset<double>(g.get(), "gc_curve_thresholds", nullptr, path_);
  r.gc_curve = ReadDataset<double>(g.get(), "gc_curve", nullptr, path_);
  r.wall_seconds = ReadNumber<double>(g.get(), "wall_seconds", path_);
  r.solves = static_cast<int>(ReadOptionalInt(g.get(), "solves", 0, path_));
  r.solves_not_converged =
      static_cast<int>(ReadOptionalInt(g.get(), "solves_not_converged", 0, path_));
  return r;
}

std::vector<std::string> ResultFile::TaskIds() const { return ChildNames(file_, "/tasks", path_); }

}  // namespace hb
