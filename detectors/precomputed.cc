#include "detectors/precomputed.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include "core/error.h"
#include "core/input_limits.h"
#include "detectors/detections_h5.h"
#include "detectors/person_selection.h"
#include "detectors/precomputed_internal.h"
#include "detectors/tool_formats.h"

namespace hb {

namespace fs = std::filesystem;

// The readers of the JSON formats (detectors/precomputed_json.cc) and of CSV
// (detectors/precomputed_csv.cc).
using precomputed_internal::CameraFrames;
using precomputed_internal::kNaN;
using precomputed_internal::ParentListing;
using precomputed_internal::Person;
using precomputed_internal::ReadCsv;
using precomputed_internal::ReadMmposeCamera;
using precomputed_internal::ReadOpenPoseCamera;

namespace {

// More frames than this between the first and the last frame id is taken for
// a wrong id, not a recording (10^7 frames are 46 hours at 60 fps).
constexpr long long kMaxFrames = 10000000;

const std::vector<std::string>& Formats() {
  static const std::vector<std::string> f = {"openpose_json", "mmpose_json", "csv",
                                             "handbench_h5", "sleap_h5",    "dlc_csv",
                                             "dlc_h5"};
  return f;
}

// Formats of other tools whose files name their own keypoints, one file per
// camera (detectors/tool_formats.h).
bool IsToolFormat(const std::string& format) {
  return format == "sleap_h5" || format == "dlc_csv" || format == "dlc_h5";
}

const std::map<std::string, std::vector<std::string>>& Layouts() {
  static const auto* layouts = new std::map<std::string, std::vector<std::string>>{
      // OpenPose BODY_25 (openpose/src/openpose/pose/poseParameters.cpp).
      {"body_25", {"Nose",   "Neck",    "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow",
                   "LWrist", "MidHip",  "RHip",      "RKnee",  "RAnkle", "LHip",      "LKnee",
                   "LAnkle", "REye",    "LEye",      "REar",   "LEar",   "LBigToe",   "LSmallToe",
                   "LHeel",  "RBigToe", "RSmallToe", "RHeel"}},
      // OpenPose BODY_25B; "Neck" is its UpperNeck and "Head" its HeadTop, named as
      // Pose2Sim names them in its TRC files.
      {"body_25b", {"Nose",   "LEye",    "REye",      "LEar",   "REar", "LShoulder", "RShoulder",
                    "LElbow", "RElbow",  "LWrist",    "RWrist", "LHip", "RHip",      "LKnee",
                    "RKnee",  "LAnkle",  "RAnkle",    "Neck",   "Head", "LBigToe",   "LSmallToe",
                    "LHeel",  "RBigToe", "RSmallToe", "RHeel"}},
      // COCO 17 (MMPose's coco body order).
      {"coco_17",
       {"nose", "left_eye", "right_eye", "left_ear", "right_ear", "left_shoulder", "right_shoulder",
        "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hip", "right_hip",
        "left_knee", "right_knee", "left_ankle", "right_ankle"}},
      // 21 hand points (OpenPose hand, COCO-WholeBody hand, MMPose): the built-in hand_21 names.
      {"hand_21", KeypointSet::Builtin("hand_21").names()},
      // Whole-body layouts = the built-in sets of the same names (MMPose's names).
      {"coco_wholebody_133", KeypointSet::Builtin("coco_wholebody_133").names()},
      {"halpe_136", KeypointSet::Builtin("halpe_136").names()},
  };
  return *layouts;
}

std::string Substitute(const std::string& pattern, const std::string& camera) {
  std::string out = pattern;
  const std::string key = "{camera}";
  for (size_t pos = out.find(key); pos != std::string::npos;
       pos = out.find(key, pos + camera.size()))
    out.replace(pos, key.size(), camera);
  return out;
}

std::string ResolvePath(const std::string& pattern, const std::string& camera,
                        const std::string& base) {
  const fs::path p(Substitute(pattern, camera));
  if (p.is_absolute() || base.empty()) return p.lexically_normal().string();
  return (fs::path(base) / p).lexically_normal().string();
}

}  // namespace

namespace precomputed_internal {

// (declared in detectors/precomputed_internal.h)
std::string ParentListing(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!fs::is_directory(parent, ec))
    return StrCat(" (", parent.string(), " does not exist either)");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(parent, ec))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  if (names.size() > 12) {
    names.resize(12);
    names.push_back("...");
  }
  return StrCat(" (", parent.string(), " holds: ", Join(names, ", "), ")");
}

}  // namespace precomputed_internal

const OptionFields<PrecomputedOptions>& PrecomputedOptions::Fields() {
  static const auto* f =
      &(*new OptionFields<PrecomputedOptions>("PrecomputedOptions"))
           .Add("format", &PrecomputedOptions::format, "", "file format", Rule::OneOf(Formats()))
           .Add(
               "path", &PrecomputedOptions::path, "",
               "detections per camera, {camera} = rig camera name, relative to the trial directory",
               Rule::NonEmpty())
           .Add("openpose_field", &PrecomputedOptions::openpose_field, "",
                "openpose_json: the array of each person to read",
                Rule::OneOf({"pose_keypoints_2d", "hand_right_keypoints_2d",
                             "hand_left_keypoints_2d", "face_keypoints_2d"}))
           .Add("layout", &PrecomputedOptions::layout, "",
                "keypoint order in the file: body_25, body_25b, coco_17, hand_21, "
                "coco_wholebody_133, halpe_136 (\"\" = the experiment's keypoint set)")
           .Add("hand_side", &PrecomputedOptions::hand_side, "",
                "coco_wholebody_133 / halpe_136 layouts: the hand whose 21 points also answer to "
                "the hand_21 names (wrist, thumb_cmc, ...)",
                Rule::OneOf({"right", "left"}))
           .Add("file_keypoints", &PrecomputedOptions::file_keypoints, "",
                "keypoint names in file order (overrides layout)")
           .Add("allow_missing_keypoints", &PrecomputedOptions::allow_missing_keypoints, "",
                "experiment keypoints absent from the file are always missing instead of an error")
           .Add(
               "person", &PrecomputedOptions::person, "",
               "several persons in a view: cross_view (epipolar consistency) or highest_confidence",
               Rule::OneOf(PersonRuleNames()))
           .Add("person_min_confidence", &PrecomputedOptions::person_min_confidence, "",
                "keypoints below this take no part in the cross-view choice", Rule::UnitInterval())
           .Add("min_confidence", &PrecomputedOptions::min_confidence, "",
                "detections below this confidence become missing", Rule::UnitInterval())
           .Add("clip_scores", &PrecomputedOptions::clip_scores, "",
                "mmpose_json, sleap_h5: clip scores above 1 to 1 (false: an error)")
           .Add("h5_trial", &PrecomputedOptions::h5_trial, "",
                "handbench_h5: the trial id in the file (\"\" = the trial's own id)")
           .Add("h5_detector", &PrecomputedOptions::h5_detector, "",
                "handbench_h5: the detector label in the file (\"\" = the trial's only one)");
  return *f;
}

void PrecomputedOptions::Check() const {
  Fields().Check(*this);
  if (!layout.empty() && !Layouts().count(layout))
    HB_THROW("PrecomputedOptions::layout = '", layout, "'. Violated constraint: layout in {",
             Join(PrecomputedLayoutNames(), ", "), "} or \"\"");
  if (IsToolFormat(format) && path.find("{camera}") == std::string::npos)
    HB_THROW("PrecomputedOptions::path = '", path, "'. Violated constraint: format ", format,
             " reads one file per camera: the path needs {camera}");
  if (format == "handbench_h5" && path.find("{camera}") != std::string::npos)
    HB_THROW("PrecomputedOptions::path = '", path,
             "'. Violated constraint: format handbench_h5 reads one file for all cameras (no "
             "{camera})");
  const std::set<std::string> unique(file_keypoints.begin(), file_keypoints.end());
  if (unique.size() != file_keypoints.size())
    HB_THROW(
        "PrecomputedOptions::file_keypoints has a name twice. Violated constraint: unique names");
}

const std::vector<std::string>& PrecomputedLayout(const std::string& name) {
  const auto it = Layouts().find(name);
  if (it == Layouts().end())
    throw Error(UnknownNameMessage("keypoint layout", name, PrecomputedLayoutNames()));
  return it->second;
}

std::vector<std::string> PrecomputedLayoutNames() {
  std::vector<std::string> names;
  for (const auto& [name, list] : Layouts()) names.push_back(name);
  return names;
}

PrecomputedDetector::PrecomputedDetector(PrecomputedOptions options)
    : options_(std::move(options)) {
  options_.Check();
}

namespace {

bool IsWholeBodyLayout(const std::string& layout) {
  return layout == "coco_wholebody_133" || layout == "halpe_136";
}

// The file's keypoint names (file_names, described by layout_name) and, per
// experiment keypoint, its position among them (-1: absent). Keypoints match
// by name; with a whole-body layout the hand_21 names also match the points
// of the hand `hand_side`.
std::vector<int> MapKeypoints(const PrecomputedOptions& options, const KeypointSet& set,
                              std::vector<std::string>* file_names, std::string* layout_name) {
  *file_names = options.file_keypoints;
  *layout_name = "file_keypoints";
  std::map<std::string, std::string> alias;
  if (file_names->empty() && !options.layout.empty()) {
    *file_names = PrecomputedLayout(options.layout);
    *layout_name = "layout " + options.layout;
    if (IsWholeBodyLayout(options.layout))
      for (const auto& [file, hand] : KeypointSet::HandAliases(options.layout, options.hand_side))
        alias[hand] = file;
  }
  if (file_names->empty()) {
    *file_names = set.names();
    *layout_name = "keypoint set " + set.name();
  }
  std::vector<int> file_index(set.size(), -1);
  std::vector<std::string> absent;
  for (int j = 0; j < set.size(); ++j) {
    auto it = std::find(file_names->begin(), file_names->end(), set.Name(j));
    if (it == file_names->end() && alias.count(set.Name(j)))
      it = std::find(file_names->begin(), file_names->end(), alias[set.Name(j)]);
    if (it != file_names->end())
      file_index[j] = static_cast<int>(it - file_names->begin());
    else
      absent.push_back(set.Name(j));
  }
  if (!absent.empty() && !options.allow_missing_keypoints)
    HB_THROW("precomputed: keypoints of set '", set.name(), "' not in the file's ", *layout_name,
             ": ", Join(absent, ", "), " (file keypoints: ", Join(*file_names, ", "),
             "; allow_missing_keypoints: true leaves them missing)");
  if (static_cast<int>(absent.size()) == set.size())
    HB_THROW("precomputed: no keypoint of set '", set.name(), "' is in the file's ", *layout_name);
  return file_index;
}

// Every camera's frames, where[c] = the file or directory read.
std::vector<CameraFrames> ReadCameras(const PrecomputedOptions& options, const Rig& rig,
                                      const std::string& source_path,
                                      const std::vector<std::string>& file_names,
                                      const std::string& layout_name,
                                      std::vector<std::string>* where) {
  const size_t C = rig.size();
  where->resize(C);
  for (size_t c = 0; c < C; ++c)
    (*where)[c] = ResolvePath(options.path, rig[c].name(), source_path);
  if (options.format == "csv") {
    std::vector<std::string> files;
    for (const std::string& w : *where)
      if (std::find(files.begin(), files.end(), w) == files.end()) files.push_back(w);
    return ReadCsv(files, rig, file_names);
  }
  std::vector<CameraFrames> cams(C);
  for (size_t c = 0; c < C; ++c)
    cams[c] = options.format == "openpose_json"
                  ? ReadOpenPoseCamera((*where)[c], rig[c].name(), options.openpose_field,
                                       file_names.size(), layout_name)
                  : ReadMmposeCamera((*where)[c], rig[c].name(), file_names.size(), layout_name,
                                     options.clip_scores);
  return cams;
}

// sleap_h5 / dlc_csv / dlc_h5: every camera's file, where[c] = the file read;
// *names = the keypoint names the files give (the same in every file).
std::vector<CameraFrames> ReadToolCameras(const PrecomputedOptions& options, const Rig& rig,
                                          const std::string& source_path,
                                          std::vector<std::string>* where,
                                          std::vector<std::string>* names,
                                          std::vector<std::string>* notes) {
  const size_t C = rig.size();
  where->resize(C);
  std::vector<CameraFrames> cams(C);
  for (size_t c = 0; c < C; ++c) {
    const std::string file = (*where)[c] = ResolvePath(options.path, rig[c].name(), source_path);
    std::error_code ec;
    if (!fs::is_regular_file(file, ec))
      HB_THROW("precomputed: camera '", rig[c].name(), "': no file ", file, ParentListing(file));
    ToolCameraFile f = options.format == "sleap_h5"  ? ReadSleapAnalysisFile(file, options.clip_scores)
                       : options.format == "dlc_csv" ? ReadDlcCsvFile(file)
                                                     : ReadDlcH5File(file);
    if (c == 0)
      *names = f.keypoints;
    else if (f.keypoints != *names)
      HB_THROW("precomputed: ", file, " names the keypoints (", Join(f.keypoints, ", "), "), but ",
               (*where)[0], " names (", Join(*names, ", "), "): every camera's file must have the "
               "same keypoints in the same order");
    if (f.ids.empty()) HB_THROW("precomputed: ", file, ": no frames");
    cams[c].ids = std::move(f.ids);
    cams[c].persons = std::move(f.persons);
    notes->insert(notes->end(), f.notes.begin(), f.notes.end());
  }
  return cams;
}

// The trial's frame axis: frame 0 is `origin` (CSV: frame 0; otherwise the
// smallest first id over the cameras); returns the number of frames, checked
// against num_frames when that is known.
size_t FrameAxis(const std::vector<CameraFrames>& cams, const Rig& rig,
                 const std::vector<std::string>& where, bool zero_origin, int num_frames,
                 long long* origin) {
  *origin = zero_origin ? 0 : cams[0].ids.front();
  size_t last = 0;
  for (size_t c = 0; c < cams.size(); ++c) {
    if (!zero_origin) *origin = std::min(*origin, cams[c].ids.front());
    if (cams[c].ids.back() > cams[last].ids.back()) last = c;
  }
  const long long last_id = cams[last].ids.back();
  const long long frames = last_id - *origin + 1;
  const std::string axis = StrCat(
      "frame 0 is id ", *origin,
      zero_origin ? " (the file's frames count from 0)" : ", the smallest first id over the cameras");
  if (frames > kMaxFrames || (num_frames > 0 && frames > num_frames))
    HB_THROW("precomputed: camera '", rig[last].name(), "' has frame id ", last_id, " (",
             where[last], "), frame ", frames - 1, " of the trial (", axis, "), but the trial has ",
             num_frames > 0 ? num_frames : kMaxFrames,
             num_frames > 0 ? " frames" : " frames at most");
  if (num_frames > 0 && frames < num_frames)
    HB_THROW("precomputed: the detections have ", frames, " frames (ids ", *origin, "..", last_id,
             ", ", axis, "; ", where[last], ") but the trial has ", num_frames);
  return static_cast<size_t>(frames);
}

// The report's notes: the spread of the cameras' first and last frame ids and,
// for OpenPose, the points made missing for a zero coordinate.
std::vector<std::string> ReportNotes(const PrecomputedDetections& d, const std::string& format) {
  long long first_min = d.cameras[0].first_id, first_max = first_min;
  long long last_min = d.cameras[0].last_id, last_max = last_min;
  std::vector<std::string> per_camera, zero;
  for (const PrecomputedCameraReport& c : d.cameras) {
    first_min = std::min(first_min, c.first_id);
    first_max = std::max(first_max, c.first_id);
    last_min = std::min(last_min, c.last_id);
    last_max = std::max(last_max, c.last_id);
    per_camera.push_back(
        StrCat(c.camera, " ", c.first_id, "..", c.last_id, " (", c.frames_read, " frames)"));
    zero.push_back(StrCat(c.camera, " ", c.zero_coordinate_points));
  }
  std::vector<std::string> notes = {
      StrCat("frame ids: frame 0 is id ", d.first_frame_id, ", ", d.observations.num_frames(),
             " frames; first ids spread ", first_max - first_min, " (", first_min, "..", first_max,
             "), last ids spread ", last_max - last_min, " (", last_min, "..", last_max, "); ",
             Join(per_camera, ", "), "; frames a camera lacks are empty")};
  if (format == "openpose_json")
    notes.push_back(
        StrCat("openpose_json: points at x = 0 or y = 0 with confidence > 0 made "
               "missing: ",
               Join(zero, ", ")));
  return notes;
}

}  // namespace

std::vector<std::string> PrecomputedDetector::ResourcePaths(const DetectorInput& input) const {
  std::vector<std::string> out;
  const bool per_camera = options_.path.find("{camera}") != std::string::npos;
  if (!input.rig || !per_camera) {
    if (!per_camera) out.push_back(ResolvePath(options_.path, "", input.source_path));
    return out;
  }
  for (size_t c = 0; c < input.rig->size(); ++c) {
    const std::string p = ResolvePath(options_.path, (*input.rig)[c].name(), input.source_path);
    if (std::find(out.begin(), out.end(), p) == out.end()) out.push_back(p);
  }
  return out;
}

Observations2D PrecomputedDetector::Detect(const DetectorInput& input) const {
  return DetectWithDetails(input).observations;
}

Observations2D PrecomputedDetector::DetectWithNotes(const DetectorInput& input,
                                                    std::vector<std::string>* notes) const {
  PrecomputedDetections d = DetectWithDetails(input);
  if (notes) *notes = std::move(d.notes);
  return std::move(d.observations);
}

namespace {

// handbench_h5: the stored detections exactly as written (one person per
// view), cameras by name, keypoints by name (the file's own names unless
// file_keypoints or layout say otherwise).
PrecomputedDetections ReadHandbenchH5(const PrecomputedOptions& options, const DetectorInput& input) {
  const Rig& rig = *input.rig;
  const KeypointSet& set = *input.keypoints;
  const std::string file = ResolvePath(options.path, "", input.source_path);
  const std::string trial = options.h5_trial.empty() ? input.trial_id : options.h5_trial;
  const StoredDetections stored = ReadDetections(file, trial, options.h5_detector);
  const std::string where = StrCat(file, ": /trials/", trial, "/", stored.detector);
  PrecomputedOptions o = options;
  if (o.file_keypoints.empty() && o.layout.empty()) o.file_keypoints = stored.observations.keypoints().names();
  std::vector<std::string> file_names;
  std::string layout_name;
  const std::vector<int> file_index = MapKeypoints(o, set, &file_names, &layout_name);
  if (file_names.size() != static_cast<size_t>(stored.observations.num_keypoints()))
    HB_THROW(where, ": ", stored.observations.num_keypoints(), " keypoints stored, but the ",
             layout_name, " has ", file_names.size());
  std::vector<int> from(rig.size(), -1);
  for (size_t c = 0; c < rig.size(); ++c) {
    const auto it = std::find(stored.cameras.begin(), stored.cameras.end(), rig[c].name());
    if (it == stored.cameras.end())
      HB_THROW(where, ": no camera '", rig[c].name(), "' (stored cameras: ",
               Join(stored.cameras, ", "), ")");
    from[c] = static_cast<int>(it - stored.cameras.begin());
  }
  const int T = stored.observations.num_frames();
  if (input.num_frames > 0 && !input.num_frames_estimated && T != input.num_frames)
    HB_THROW(where, ": ", T, " frames stored, but the trial has ", input.num_frames);
  PrecomputedDetections out;
  out.observations = Observations2D(T, static_cast<int>(rig.size()), set, input.fps_hz);
  for (int t = 0; t < T; ++t)
    for (size_t c = 0; c < rig.size(); ++c)
      for (int j = 0; j < set.size(); ++j) {
        if (file_index[j] < 0) continue;
        const Detection2D& d = stored.observations.at(t, from[c], file_index[j]);
        if (d.IsMissing() || d.confidence < options.min_confidence) continue;
        if (d.confidence > 1)
          HB_THROW(where, ": frame ", t, " camera ", rig[c].name(), " keypoint ",
                   file_names[file_index[j]], ": confidence ", d.confidence, " is above 1");
        out.observations.Set(t, static_cast<int>(c), j, d.u, d.v, d.confidence);
      }
  for (size_t c = 0; c < rig.size(); ++c)
    out.cameras.push_back({rig[c].name(), file, 0, T - 1, T, 0});
  out.notes.push_back(StrCat("handbench_h5: ", where, ", ", T, " frames"));
  return out;
}

}  // namespace

PrecomputedDetections PrecomputedDetector::DetectWithDetails(const DetectorInput& input) const {
  if (!input.rig || input.rig->empty()) HB_THROW("precomputed: the trial has no rig");
  if (!input.keypoints) HB_THROW("precomputed: the trial has no keypoint set");
  if (options_.format == "handbench_h5")
    return ReadingInput(StrCat("precomputed: handbench_h5 detections ", options_.path),
                        [&] { return ReadHandbenchH5(options_, input); });
  const Rig& rig = *input.rig;
  const KeypointSet& set = *input.keypoints;
  const size_t C = rig.size();

  std::vector<std::string> file_names, where, tool_notes;
  std::string layout_name;
  std::vector<int> file_index;
  std::vector<CameraFrames> cams;
  const std::string what = StrCat("precomputed: ", options_.format, " detections ", options_.path);
  const bool tool = IsToolFormat(options_.format);
  if (tool) {
    std::vector<std::string> names;
    cams = ReadingInput(what, [&] {
      return ReadToolCameras(options_, rig, input.source_path, &where, &names, &tool_notes);
    });
    // The files' own names unless file_keypoints or layout rename them.
    PrecomputedOptions o = options_;
    if (o.file_keypoints.empty() && o.layout.empty()) o.file_keypoints = names;
    file_index = MapKeypoints(o, set, &file_names, &layout_name);
    if (file_names.size() != names.size())
      HB_THROW("precomputed: ", where[0], " has ", names.size(), " keypoints (",
               Join(names, ", "), "), but the ", layout_name, " has ", file_names.size());
  } else {
    file_index = MapKeypoints(options_, set, &file_names, &layout_name);
    cams = ReadingInput(what, [&] {
      return ReadCameras(options_, rig, input.source_path, file_names, layout_name, &where);
    });
  }
  PrecomputedDetections out;
  // CSV frames and the other tools' frame indices count video frames from 0.
  const size_t T =
      FrameAxis(cams, rig, where, options_.format == "csv" || tool,
                input.num_frames_estimated ? 0 : input.num_frames, &out.first_frame_id);
  // [c][t]: the persons of frame t, nullptr where the camera has none.
  std::vector<std::vector<const std::vector<Person>*>> at(C, {T, nullptr});
  for (size_t c = 0; c < C; ++c) {
    for (size_t i = 0; i < cams[c].ids.size(); ++i)
      at[c][cams[c].ids[i] - out.first_frame_id] = &cams[c].persons[i];
    out.cameras.push_back({rig[c].name(), where[c], cams[c].ids.front(), cams[c].ids.back(),
                           static_cast<int>(cams[c].ids.size()), cams[c].zero_coordinate_points});
  }

  out.observations = Observations2D(static_cast<int>(T), static_cast<int>(C), set, input.fps_hz);
  PersonSelectionOptions po;
  po.rule = PersonRuleFromName(options_.person);
  po.min_confidence = std::max(options_.person_min_confidence, options_.min_confidence);
  for (size_t t = 0; t < T; ++t) {
    // Candidates in the experiment's keypoint order.
    PersonCandidates cand(C);
    for (size_t c = 0; c < C; ++c) {
      if (!at[c][t]) continue;
      for (const Person& person : *at[c][t]) {
        std::vector<Detection2D> mapped(set.size(), Detection2D{kNaN, kNaN, 0.0});
        for (int j = 0; j < set.size(); ++j) {
          if (file_index[j] < 0) continue;
          const Detection2D& d = person[file_index[j]];
          if (!d.IsMissing() && d.confidence >= options_.min_confidence) mapped[j] = d;
        }
        cand[c].push_back(std::move(mapped));
      }
    }
    const std::vector<int> chosen = SelectPersons(rig, cand, po);
    for (size_t c = 0; c < C; ++c) {
      if (chosen[c] < 0) continue;  // nobody in this view: all missing
      const auto& person = cand[c][chosen[c]];
      for (int j = 0; j < set.size(); ++j)
        if (!person[j].IsMissing())
          out.observations.Set(static_cast<int>(t), static_cast<int>(c), j, person[j].u,
                               person[j].v, person[j].confidence);
    }
  }
  out.notes = ReportNotes(out, options_.format);
  out.notes.insert(out.notes.end(), tool_notes.begin(), tool_notes.end());
  return out;
}

void RegisterPrecomputedDetector(DetectorRegistry* registry) {
  RegisterPlugin<PrecomputedDetector, PrecomputedOptions>(
      registry, "precomputed",
      "detections read from disk: OpenPose JSON, MMPose/RTMPose JSON, CSV, handbench detections "
      "HDF5, SLEAP analysis HDF5, DeepLabCut CSV/HDF5 (docs/recordings.md)");
}

}  // namespace hb
