#include "experiments/recordings_source.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "core/rig_io.h"
#include "detectors/frame_source.h"
#include "experiments/yaml_config.h"

namespace hb {

namespace fs = std::filesystem;

std::string RecordingTrialDir(const ExperimentSpec& point, const std::string& trial_id) {
  const DataOptions& d = point.data;
  std::string root;
  try {
    root = ResolveExperimentPath(d.path, point.file);
  } catch (const Error& e) {
    HB_THROW("data.path: recordings not found: ", e.what());
  }
  std::error_code ec;
  if (!fs::is_directory(root, ec)) HB_THROW("data.path: ", root, " is not a directory");
  if (d.trials.empty()) return root;
  const std::string dir = (fs::path(root) / trial_id).lexically_normal().string();
  if (!fs::is_directory(dir, ec))
    HB_THROW("data.trials: trial '", trial_id, "': no directory ", dir);
  return dir;
}

KeypointSet RecordingKeypointSet(const ExperimentSpec& point) {
  const std::string& name = point.data.keypoints;
  const std::vector<std::string> builtin = KeypointSet::BuiltinNames();
  if (std::find(builtin.begin(), builtin.end(), name) != builtin.end())
    return KeypointSet::Builtin(name);
  std::string file;
  try {
    file = ResolveExperimentPath(name, point.file);
  } catch (const Error& e) {
    HB_THROW("data.keypoints '", name, "' is neither a built-in set (", Join(builtin, ", "),
             ") nor a file: ", e.what());
  }
  return KeypointSet::FromConfig(LoadYamlFile(file));
}

VideoInfo ProbeVideo(const std::string& path) {
  const std::unique_ptr<FrameSource> source = FrameSource::Open(path);
  VideoInfo info;
  info.width = source->width();
  info.height = source->height();
  info.fps_hz = source->fps_hz();
  info.num_frames = source->num_frames();
  return info;
}

namespace {

std::string Substitute(std::string pattern, const std::string& camera) {
  const std::string key = "{camera}";
  for (size_t pos = pattern.find(key); pos != std::string::npos;
       pos = pattern.find(key, pos + camera.size()))
    pattern.replace(pos, key.size(), camera);
  return pattern;
}

// The trial's rig in metres (data.rig_units), checked for plausibility
// (errors throw, warnings are added to `warnings`), renamed by data.camera_names.
Rig ReadTrialRig(const ExperimentSpec& point, const std::string& trial_dir, std::string* rig_path,
                 std::vector<std::string>* warnings) {
  const DataOptions& d = point.data;
  const fs::path p(d.rig_file);
  *rig_path = (p.is_absolute() ? p : fs::path(trial_dir) / p).lexically_normal().string();
  std::error_code ec;
  if (!fs::exists(*rig_path, ec))
    HB_THROW("data.rig_file: ", *rig_path,
             ": no such file (rig_file is relative to the trial "
             "directory ",
             trial_dir, ")");
  Rig rig;
  try {
    rig = ReadRig(*rig_path, RigFormat::kAuto, d.rig_units);
  } catch (const Error& e) {
    HB_THROW("data.rig_file: ", e.what());
  }
  try {
    *warnings = RequirePlausibleRig(rig, *rig_path);
  } catch (const Error& e) {
    HB_THROW("data.rig_file: ", e.what(),
             " (handbench rig show prints the rig and these findings)");
  }
  if (d.camera_names.empty()) return rig;
  if (d.camera_names.size() != rig.size())
    HB_THROW("data.camera_names has ", d.camera_names.size(), " names (",
             Join(d.camera_names, ", "), ") but the rig ", *rig_path, " has ", rig.size(),
             " cameras (", Join(rig.Names(), ", "), ")");
  std::vector<Camera> cams;
  for (size_t c = 0; c < rig.size(); ++c) {
    const Camera& cam = rig[c];
    cams.emplace_back(d.camera_names[c], cam.width(), cam.height(), cam.lens(), cam.intrinsics(),
                      cam.cam_from_world());
  }
  return Rig(std::move(cams));
}

std::vector<std::string> VideoProblems(const ExperimentSpec& point, const Rig& rig,
                                       const std::string& trial_dir, const std::string& rig_path) {
  const DataOptions& d = point.data;
  std::vector<std::string> problems;
  if (d.videos.empty() || d.video_check == "off") return problems;
  const std::vector<std::string> videos = RecordingVideoPaths(point, rig, trial_dir);
  for (size_t c = 0; c < rig.size(); ++c) {
    const Camera& cam = rig[c];
    const std::string& video = videos[c];
    VideoInfo info;
    try {
      info = ProbeVideo(video);
    } catch (const Error& e) {
      HB_THROW("data.videos: camera '", cam.name(), "': ", e.what());
    }
    if (info.width != cam.width() || info.height != cam.height())
      problems.push_back(StrCat("camera '", cam.name(), "': video ", video, " is ", info.width, "x",
                                info.height, " px but the calibration ", rig_path, " says ",
                                cam.width(), "x", cam.height(), " px"));
    // Containers round frame rates (29.97 vs 30000/1001): a relative 0.1% is the same rate.
    if (info.fps_hz > 0 && std::abs(info.fps_hz - d.fps_hz) > 1e-3 * d.fps_hz)
      problems.push_back(StrCat("camera '", cam.name(), "': video ", video, " runs at ",
                                FormatDouble(info.fps_hz), " fps but data.fps_hz is ",
                                FormatDouble(d.fps_hz)));
  }
  return problems;
}

}  // namespace

std::vector<std::string> RecordingVideoPaths(const ExperimentSpec& point, const Rig& rig,
                                             const std::string& trial_dir) {
  std::vector<std::string> paths;
  if (point.data.videos.empty()) return paths;
  for (size_t c = 0; c < rig.size(); ++c) {
    const fs::path p(Substitute(point.data.videos, rig[c].name()));
    // Absolute, so that a report run from another directory finds the videos.
    std::error_code ec;
    const fs::path joined = p.is_absolute() ? p : fs::path(trial_dir) / p;
    const fs::path absolute = fs::absolute(joined, ec);
    paths.push_back((ec ? joined : absolute).lexically_normal().string());
  }
  return paths;
}

Rig LoadRecordingRig(const ExperimentSpec& point, const std::string& trial_id) {
  std::string rig_path;
  std::vector<std::string> warnings;
  return ReadTrialRig(point, RecordingTrialDir(point, trial_id), &rig_path, &warnings);
}

RecordingTrial LoadRecordingTrial(const ExperimentSpec& point, const std::string& trial_id) {
  RecordingTrial out;
  out.directory = RecordingTrialDir(point, trial_id);
  std::string rig_path;
  std::vector<std::string> rig_warnings;
  out.trial.rig = ReadTrialRig(point, out.directory, &rig_path, &rig_warnings);
  out.trial.id = trial_id;
  out.trial.subject = trial_id;
  out.trial.task = "recording";
  out.trial.keypoints = RecordingKeypointSet(point);
  out.trial.video_paths = RecordingVideoPaths(point, out.trial.rig, out.directory);
  const std::vector<std::string> video_problems =
      VideoProblems(point, out.trial.rig, out.directory, rig_path);
  if (!video_problems.empty() && point.data.video_check == "error")
    HB_THROW(Join(video_problems, "; "),
             " (data.video_check: warn runs anyway and records this as a warning)");
  // The trial's frames: the longest video's (what a detector that reads the
  // videos must find in each; one that ends early is its error).
  for (const std::string& video : out.trial.video_paths) {
    try {
      out.trial.num_frames = std::max(out.trial.num_frames, ProbeVideo(video).num_frames);
    } catch (const Error&) {
      // Unreadable under video_check: off; the detector that reads it says so.
    }
  }
  out.warnings = rig_warnings;
  out.warnings.insert(out.warnings.end(), video_problems.begin(), video_problems.end());
  return out;
}

std::vector<std::string> RecordingWarnings(const ExperimentSpec& point,
                                           const std::string& trial_id) {
  return LoadRecordingTrial(point, trial_id).warnings;
}

}  // namespace hb
