#include "core/data.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "core/angles.h"
#include "core/error.h"

namespace hb {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

Observations2D::Observations2D(int num_frames, int num_cameras, KeypointSet keypoints,
                               double fps_hz)
    : num_frames_(num_frames), num_cameras_(num_cameras), keypoints_(std::move(keypoints)) {
  if (num_frames < 0 || num_cameras < 0)
    HB_THROW("Observations2D: negative size (", num_frames, " frames, ", num_cameras,
             " cameras)");
  if (!(fps_hz > 0) || !std::isfinite(fps_hz))
    HB_THROW("Observations2D: frame rate ", fps_hz, " Hz is not allowed; it must be > 0");
  data_.assign(static_cast<size_t>(num_frames) * num_cameras * keypoints_.size(),
               Detection2D{kNaN, kNaN, 0.0});
  timestamps_s_.resize(num_frames);
  for (int t = 0; t < num_frames; ++t) timestamps_s_[t] = t / fps_hz;
}

void Observations2D::SetMissing(int t, int c, int j) { data_[Index(t, c, j)] = {kNaN, kNaN, 0}; }

void Observations2D::Validate(const std::string& what) const {
  if (static_cast<int>(timestamps_s_.size()) != num_frames_)
    HB_THROW(what, ": ", timestamps_s_.size(), " timestamps for ", num_frames_, " frames");
  for (int t = 0; t < num_frames_; ++t) {
    if (!std::isfinite(timestamps_s_[t]))
      HB_THROW(what, ": timestamp of frame ", t, " is not finite");
    if (t > 0 && !(timestamps_s_[t] > timestamps_s_[t - 1]))
      HB_THROW(what, ": timestamps must increase; frame ", t, " has ", timestamps_s_[t],
               " s after ", timestamps_s_[t - 1], " s");
    for (int c = 0; c < num_cameras_; ++c) {
      for (int j = 0; j < keypoints_.size(); ++j) {
        const Detection2D& d = at(t, c, j);
        if (!(d.confidence >= 0 && d.confidence <= 1))
          HB_THROW(what, ": frame ", t, ", camera ", c, ", keypoint '", keypoints_.Name(j),
                   "': confidence ", d.confidence, " is outside [0, 1]");
        if (d.confidence > 0 && !(std::isfinite(d.u) && std::isfinite(d.v)))
          HB_THROW(what, ": frame ", t, ", camera ", c, ", keypoint '", keypoints_.Name(j),
                   "': pixel (", d.u, ", ", d.v, ") is not finite but its confidence is ",
                   d.confidence);
      }
    }
  }
}

Observations2D Observations2D::SelectCameras(const std::vector<int>& camera_indices) const {
  Observations2D out;
  out.num_frames_ = num_frames_;
  out.num_cameras_ = static_cast<int>(camera_indices.size());
  out.keypoints_ = keypoints_;
  out.timestamps_s_ = timestamps_s_;
  out.data_.resize(static_cast<size_t>(num_frames_) * out.num_cameras_ * keypoints_.size());
  for (int t = 0; t < num_frames_; ++t)
    for (int k = 0; k < out.num_cameras_; ++k) {
      const int c = camera_indices[k];
      HB_CHECK(c >= 0 && c < num_cameras_);
      for (int j = 0; j < keypoints_.size(); ++j) out.at(t, k, j) = at(t, c, j);
    }
  return out;
}

Points3D::Points3D(int num_frames, int num_points)
    : num_frames_(num_frames),
      num_points_(num_points),
      data_(static_cast<size_t>(num_frames) * num_points * 3, kNaN) {}

const char* PointStatusName(PointStatus s) {
  switch (s) {
    case PointStatus::kValid: return "valid";
    case PointStatus::kTooFewViews: return "too_few_views";
    case PointStatus::kDegenerate: return "degenerate";
    case PointStatus::kBehindCamera: return "behind_camera";
    case PointStatus::kInterpolated: return "interpolated";
    case PointStatus::kFailed: return "failed";
    case PointStatus::kNoMarker: return "no_marker";
  }
  return "unknown";
}

const char* DeterminacyName(Determinacy d) {
  switch (d) {
    case Determinacy::kDetermined:
      return "determined";
    case Determinacy::kWeak:
      return "weak";
    case Determinacy::kUnobserved:
      return "unobserved";
  }
  return "unknown";
}

std::string DeterminacySummary(const Reconstruction& r) {
  std::vector<std::string> unobserved, weak;
  for (size_t q = 0; q < r.joint_determinacy.size() && q < r.joint_names.size(); ++q) {
    if (r.joint_determinacy[q] == Determinacy::kUnobserved) unobserved.push_back(r.joint_names[q]);
    if (r.joint_determinacy[q] != Determinacy::kWeak) continue;
    const bool metres =
        q < r.joint_kinds.size() && CoordinateKindUnit(r.joint_kinds[q]) == CoordinateUnit::kMetre;
    const double v = q < r.joint_std.size() ? r.joint_std[q] : std::nan("");
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%.1f %s", (metres ? v * 1000 : RadToDeg(v)),
                  metres ? "mm" : "deg");
    weak.push_back(StrCat(r.joint_names[q], " (std ", buf, ")"));
  }
  for (size_t g = 0; g < r.scale_determinacy.size() && g < r.scale_group_names.size(); ++g) {
    if (r.scale_determinacy[g] == Determinacy::kUnobserved)
      unobserved.push_back("scale " + r.scale_group_names[g]);
    if (r.scale_determinacy[g] == Determinacy::kWeak)
      weak.push_back("scale " + r.scale_group_names[g]);
  }
  std::string out;
  if (!unobserved.empty()) out = "unobserved (held at neutral): " + Join(unobserved, ", ");
  if (!weak.empty()) out += StrCat(out.empty() ? "" : "; ", "weak: ", Join(weak, ", "));
  return out;
}

std::optional<Determinacy> DeterminacyFromName(const std::string& name) {
  for (Determinacy d : {Determinacy::kDetermined, Determinacy::kWeak, Determinacy::kUnobserved})
    if (name == DeterminacyName(d)) return d;
  return std::nullopt;
}

}  // namespace hb
