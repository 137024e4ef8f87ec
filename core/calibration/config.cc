#include "core/calibration/config.h"

#include <filesystem>
#include <set>

#include "core/error.h"

namespace hb {

namespace fs = std::filesystem;

const OptionFields<CalibrationCamera>& CalibrationCamera::Fields() {
  using O = CalibrationCamera;
  static const auto* f =
      &(*new OptionFields<O>("CalibrationCamera"))
           .Add("name", &O::name, "", "camera name (used in the outputs)", Rule::NonEmpty())
           .Add("video", &O::video, "", "video file of the moving board")
           .Add("images", &O::images, "", "folder of images of the moving board (sorted by name)")
           .Add("glob", &O::glob, "",
                "(corners) filename glob of this camera's images in corners.vnl; '*' = frame; "
                "default 'frame*-NAME.png'")
           .Add("image_size", &O::image_size, "px", "(corners) width, height");
  return *f;
}

const OptionFields<DetectionOptions>& DetectionOptionFields() {
  using O = DetectionOptions;
  static const auto* f =
      &(*new OptionFields<O>("DetectionOptions"))
           .Add("every_nth_frame", &O::every_nth_frame, "", "use frames 0, n, 2n, ...",
                Rule::AtLeast(1))
           .Add("min_corners", &O::min_corners, "", "fewer corners in a view = board not found",
                Rule::AtLeast(4))
           .Add("progress", &O::progress, "", "show a progress bar");
  return *f;
}

namespace {

std::string Resolve(const std::string& base_dir, const std::string& path) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  return (fs::path(base_dir) / path).lexically_normal().string();
}

void CheckCamera(const CalibrationCamera& c, bool from_corners, const std::string& where) {
  if (from_corners) {
    if (c.image_size.size() != 2 || c.image_size[0] <= 0 || c.image_size[1] <= 0)
      HB_THROW(where, ": camera ", c.name,
               ": image_size must be [width, height] in pixels when reading corners");
    return;
  }
  if (c.video.empty() == c.images.empty())
    HB_THROW(where, ": camera ", c.name, ": give exactly one of video or images");
}

}  // namespace

CalibrationConfig ParseCalibrationConfig(const ConfigNode& root, const std::string& base_dir) {
  if (!root.IsMap()) HB_THROW(root.Where(), ": a calibration config must be a map");
  CalibrationConfig config;
  const std::set<std::string> known = {"board", "cameras", "corners", "detection", "solve",
                                       "diagnostics"};
  for (const ConfigNode::Entry& e : root.entries())
    if (!known.count(e.key))
      ThrowUnknownKey(e.key_mark.ToString(), "calibration config", e.key,
                      std::vector<std::string>(known.begin(), known.end()));
  if (const ConfigNode* n = root.Find("board")) {
    if (n->IsMap() && n->Find("anipose_toml")) {
      // board: {anipose_toml: config.toml, anipose_unit_m: 0.001}
      double unit_m = 0.001;
      for (const ConfigNode::Entry& e : n->entries()) {
        if (e.key == "anipose_unit_m") {
          unit_m = ParseDouble(e.value, "board.anipose_unit_m");
          if (!(unit_m > 0))
            HB_THROW(e.value.Where(), ": board.anipose_unit_m = ", FormatDouble(unit_m),
                     ": must be > 0 (the unit of anipose's lengths in metres; 0.001 = mm)");
        } else if (e.key != "anipose_toml") {
          ThrowUnknownKey(e.key_mark.ToString(), "board (with anipose_toml)", e.key,
                          {"anipose_toml", "anipose_unit_m"});
        }
      }
      const ConfigNode& file = *n->Find("anipose_toml");
      config.board =
          ReadAniposeBoard(Resolve(base_dir, ParseString(file, "board.anipose_toml")), unit_m);
    } else {
      BoardOptions::Fields().Apply(*n, &config.board);
    }
  }
  config.board.Check();
  if (const ConfigNode* n = root.Find("corners")) config.corners = Resolve(base_dir, ParseString(*n, "corners"));
  if (const ConfigNode* n = root.Find("detection")) DetectionOptionFields().Apply(*n, &config.detection);
  DetectionOptionFields().Check(config.detection);
  if (const ConfigNode* n = root.Find("solve")) CalibrationOptions::Fields().Apply(*n, &config.solve);
  config.solve.Check();
  if (const ConfigNode* n = root.Find("diagnostics"))
    DiagnosticsOptions::Fields().Apply(*n, &config.diagnostics);
  config.diagnostics.Check();
  const ConfigNode* cams = root.Find("cameras");
  if (!cams || !cams->IsSequence() || cams->items().empty())
    HB_THROW(root.Where(), ": 'cameras' must be a list of cameras ({name, video | images})");
  std::set<std::string> names;
  for (const ConfigNode& item : cams->items()) {
    CalibrationCamera c;
    CalibrationCamera::Fields().Apply(item, &c);
    CalibrationCamera::Fields().Check(c);
    CheckCamera(c, !config.corners.empty(), item.Where());
    if (!names.insert(c.name).second) HB_THROW(item.Where(), ": camera ", c.name, " is listed twice");
    c.video = Resolve(base_dir, c.video);
    c.images = Resolve(base_dir, c.images);
    config.cameras.push_back(std::move(c));
  }
  return config;
}

BoardObservations LoadBoardObservations(const CalibrationConfig& config, std::ostream* log) {
  if (!config.corners.empty()) {
    std::vector<std::string> names, globs;
    std::vector<Eigen::Vector2i> sizes;
    for (const CalibrationCamera& c : config.cameras) {
      names.push_back(c.name);
      globs.push_back(c.glob.empty() ? CornersVnlGlob(c.name) : c.glob);
      sizes.emplace_back(c.image_size[0], c.image_size[1]);
    }
    return ReadCornersVnl(config.corners, config.board, names, globs, sizes);
  }
  std::vector<RecordingSource> sources;
  for (const CalibrationCamera& c : config.cameras)
    sources.push_back({c.name, c.video.empty() ? c.images : c.video});
  DetectionOptions detection = config.detection;
  detection.min_corners = std::max(detection.min_corners, 4);
  return DetectInRecordings(config.board, sources, detection, log);
}

}  // namespace hb
