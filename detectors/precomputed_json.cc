// The `precomputed` detector's JSON readers (detectors/precomputed_internal.h):
// OpenPose's per-frame files and MMPose's video files or per-frame files.

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/input_limits.h"
#include "core/text_file.h"
#include "detectors/precomputed_internal.h"
#include "detectors/tool_formats.h"

namespace hb::precomputed_internal {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

json ParseJsonFile(const std::string& path) {
  const std::string text = ReadTextFile(path);
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    HB_THROW(path, ": malformed JSON at byte ", e.byte, ": ", e.what());
  } catch (const json::exception& e) {
    // out_of_range for a number like 1e400 that no double holds.
    HB_THROW(path, ": malformed JSON: ", e.what());
  }
}

// The last run of digits in a file stem (OpenPose: name_000000000012_keypoints,
// Pose2Sim: cam01.0012); -1 when there is none. Throws for a number beyond
// kMaxFrameId.
long long FrameNumber(const std::string& filename) {
  std::string stem = filename;
  if (stem.size() > 5 && stem.substr(stem.size() - 5) == ".json") stem.resize(stem.size() - 5);
  long long value = -1;
  for (size_t i = 0; i < stem.size();) {
    if (std::isdigit(static_cast<unsigned char>(stem[i]))) {
      size_t j = i;
      while (j < stem.size() && std::isdigit(static_cast<unsigned char>(stem[j]))) ++j;
      value = ParseIntegerOrThrow(stem.substr(i, j - i), 0, kMaxFrameId,
                                  StrCat(filename, ": frame number in the file name"),
                                  "a frame id");
      i = j;
    } else {
      ++i;
    }
  }
  return value;
}

// The JSON files of a directory with their frame ids: the last number in each
// file name, ordered by it. When no name has a number the ids are the
// positions in name order; numbered and unnumbered files together are an error.
std::vector<std::pair<long long, std::string>> FrameFiles(const std::string& dir,
                                                          const std::string& camera) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    HB_THROW("precomputed: camera '", camera, "': no directory ", dir, ParentListing(dir));
  std::vector<std::pair<long long, std::string>> files;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file() || e.path().extension() != ".json") continue;
    const std::string name = e.path().filename().string();
    files.emplace_back(FrameNumber(name), e.path().string());
  }
  if (files.empty()) HB_THROW("precomputed: camera '", camera, "': no .json files in ", dir);
  std::sort(files.begin(), files.end());
  if (files.front().first < 0) {
    if (files.back().first >= 0)
      HB_THROW("precomputed: camera '", camera, "': ", files.front().second,
               " has no frame number in its name but ", files.back().second,
               " has: name every file of a camera with its frame number, or none");
    for (size_t i = 0; i < files.size(); ++i) files[i].first = static_cast<long long>(i);
  }
  for (size_t i = 1; i < files.size(); ++i)
    if (files[i].first == files[i - 1].first)
      HB_THROW("precomputed: camera '", camera, "': ", files[i - 1].second, " and ",
               files[i].second, " have the same frame number ", files[i].first);
  return files;
}

// A JSON number (null = NaN); `where()` names it, built only for an error.
template <typename Where>
double Number(const json& v, const Where& where) {
  if (v.is_number()) return v.get<double>();
  if (v.is_null()) return kNaN;
  HB_THROW(where(), " is ", v.type_name(), ", not a number");
}

// OpenPose: people[].<field> = [x, y, c] * n; c = 0 and a point with x = 0 or
// y = 0 are missing (OpenPose writes (0, 0, 0) for a missing point; some
// writers keep a confidence there). Those with confidence > 0 are counted.
std::vector<Person> ReadOpenPoseFrame(const std::string& file, const std::string& field,
                                      size_t num_keypoints, const std::string& layout_name,
                                      int* zero_coordinate_points) {
  const json doc = ParseJsonFile(file);
  if (!doc.is_object() || !doc.contains("people") || !doc["people"].is_array())
    HB_THROW(file, ": not an OpenPose file (needs an object with a \"people\" array)");
  std::vector<Person> persons;
  const json& people = doc["people"];
  for (size_t p = 0; p < people.size(); ++p) {
    const std::string where = StrCat(file, ": people[", p, "].", field);
    if (!people[p].is_object() || !people[p].contains(field))
      HB_THROW(file, ": people[", p, "] has no \"", field, "\"");
    const json& arr = people[p][field];
    if (!arr.is_array()) HB_THROW(where, " is ", arr.type_name(), ", not an array");
    if (arr.empty()) continue;  // OpenPose writes [] for parts it did not run
    if (arr.size() != 3 * num_keypoints)
      HB_THROW(where, " has ", arr.size(), " numbers (", arr.size() / 3.0, " keypoints), expected ",
               3 * num_keypoints, " (", num_keypoints, " keypoints of ", layout_name, ")");
    Person person(num_keypoints);
    for (size_t j = 0; j < num_keypoints; ++j) {
      const auto at = [&](size_t k) { return StrCat(where, "[", k, "]"); };
      const double u = Number(arr[3 * j], [&] { return at(3 * j); });
      const double v = Number(arr[3 * j + 1], [&] { return at(3 * j + 1); });
      const double c = Number(arr[3 * j + 2], [&] { return at(3 * j + 2); });
      if (c < 0 || c > 1)
        HB_THROW(where, "[", 3 * j + 2, "] = ", c, ": a confidence must be in [0, 1]");
      const bool zero = u == 0 || v == 0;
      if (zero && c > 0) ++*zero_coordinate_points;
      person[j] = zero ? Detection2D{kNaN, kNaN, 0.0} : DetectionOrMissing(u, v, c);
    }
    persons.push_back(std::move(person));
  }
  return persons;
}

// One MMPose instance: keypoints [[x, y(, s)], ...] and keypoint_scores [s, ...].
Person ReadMmposeInstance(const json& inst, const std::string& where, size_t num_keypoints,
                          const std::string& layout_name, bool clip) {
  if (!inst.is_object() || !inst.contains("keypoints")) HB_THROW(where, " has no \"keypoints\"");
  const json& kp = inst["keypoints"];
  if (!kp.is_array()) HB_THROW(where, ".keypoints is ", kp.type_name(), ", not an array");
  // Some writers wrap one instance's keypoints in one more list.
  const json& pts =
      (kp.size() == 1 && kp[0].is_array() && !kp[0].empty() && kp[0][0].is_array()) ? kp[0] : kp;
  if (pts.size() != num_keypoints)
    HB_THROW(where, ".keypoints has ", pts.size(), " keypoints, expected ", num_keypoints, " (",
             layout_name, ")");
  const json* scores = nullptr;
  if (inst.contains("keypoint_scores")) {
    scores = &inst["keypoint_scores"];
    if (scores->is_array() && scores->size() == 1 && (*scores)[0].is_array())
      scores = &(*scores)[0];
    if (!scores->is_array() || scores->size() != num_keypoints)
      HB_THROW(where, ".keypoint_scores has ", scores->is_array() ? scores->size() : 0,
               " values, expected ", num_keypoints);
  }
  Person person(num_keypoints);
  for (size_t j = 0; j < num_keypoints; ++j) {
    const auto w = [&] { return StrCat(where, ".keypoints[", j, "]"); };
    if (!pts[j].is_array() || pts[j].size() < 2 || pts[j].size() > 3)
      HB_THROW(w(), " must be [x, y] or [x, y, score]");
    double s;
    if (scores)
      s = Number((*scores)[j], [&] { return StrCat(where, ".keypoint_scores[", j, "]"); });
    else if (pts[j].size() == 3)
      s = Number(pts[j][2], w);
    else
      HB_THROW(where, " has neither keypoint_scores nor [x, y, score] keypoints");
    if (s > 1 && clip) s = 1;
    if (s < 0 || s > 1)
      HB_THROW(where, ": score ", s, " of keypoint ", j,
               " is outside [0, 1] (clip_scores: true clips scores above 1)");
    person[j] = DetectionOrMissing(Number(pts[j][0], w), Number(pts[j][1], w), s);
  }
  return person;
}

std::vector<Person> ReadMmposeInstances(const json& list, const std::string& where,
                                        size_t num_keypoints, const std::string& layout_name,
                                        bool clip) {
  const json* instances = &list;
  if (list.is_object() && list.contains("instances")) instances = &list["instances"];
  if (!instances->is_array()) HB_THROW(where, " is not a list of instances");
  std::vector<Person> out;
  for (size_t i = 0; i < instances->size(); ++i)
    out.push_back(ReadMmposeInstance((*instances)[i], StrCat(where, "[", i, "]"), num_keypoints,
                                     layout_name, clip));
  return out;
}

// The frame id of entry f of an MMPose video file: its frame_id, or f when no
// entry has one. Ids must increase in file order.
long long MmposeFrameId(const json& frame, size_t f, bool with_ids, const CameraFrames& cam,
                        const std::string& where) {
  if (frame.contains("frame_id") != with_ids)
    HB_THROW(
        where,
        with_ids ? " has no frame_id but entry 0 has one" : " has a frame_id but entry 0 has none",
        ": give every entry a frame_id, or none");
  if (!with_ids) return static_cast<long long>(f);
  const json& id_node = frame["frame_id"];
  if (!id_node.is_number_integer()) HB_THROW(where, ": frame_id is not an integer");
  // Read as signed or unsigned as stored: get<long long>() wraps 2^64-1 to -1.
  const long long id =
      id_node.is_number_unsigned()
          ? (id_node.get<uint64_t>() > static_cast<uint64_t>(kMaxFrameId)
                 ? kMaxFrameId + 1
                 : static_cast<long long>(id_node.get<uint64_t>()))
          : id_node.get<long long>();
  if (id < 0 || id > kMaxFrameId)
    HB_THROW(where, ": frame_id = ", id_node.dump(),
             ": expected a frame id, a whole number in [0, ", kMaxFrameId, "]");
  if (!cam.ids.empty() && id <= cam.ids.back())
    HB_THROW(where, ": frame_id ", id,
             id == cam.ids.back()
                 ? " repeats the previous entry's"
                 : StrCat(" is smaller than the previous entry's ", cam.ids.back()),
             " (frame ids must increase in file order)");
  return id;
}

}  // namespace

CameraFrames ReadOpenPoseCamera(const std::string& dir, const std::string& camera,
                                const std::string& field, size_t num_keypoints,
                                const std::string& layout_name) {
  CameraFrames cam;
  for (const auto& [id, file] : FrameFiles(dir, camera)) {
    cam.ids.push_back(id);
    cam.persons.push_back(
        ReadOpenPoseFrame(file, field, num_keypoints, layout_name, &cam.zero_coordinate_points));
  }
  return cam;
}

CameraFrames ReadMmposeCamera(const std::string& path, const std::string& camera,
                              size_t num_keypoints, const std::string& layout_name, bool clip) {
  std::error_code ec;
  CameraFrames cam;
  if (fs::is_directory(path, ec)) {
    for (const auto& [id, file] : FrameFiles(path, camera)) {
      cam.ids.push_back(id);
      cam.persons.push_back(
          ReadMmposeInstances(ParseJsonFile(file), file, num_keypoints, layout_name, clip));
    }
    return cam;
  }
  if (!fs::exists(path, ec))
    HB_THROW("precomputed: camera '", camera, "': no file or directory ", path,
             ParentListing(path));
  const json doc = ParseJsonFile(path);
  const json* list = &doc;
  if (doc.is_object() && doc.contains("instance_info")) list = &doc["instance_info"];
  if (!list->is_array())
    HB_THROW(
        path,
        ": an MMPose video file is a list of {frame_id, instances} (or {instance_info: [...]})");
  if (list->empty()) HB_THROW(path, ": no frames (an empty list)");
  const bool with_ids = (*list)[0].is_object() && (*list)[0].contains("frame_id");
  for (size_t f = 0; f < list->size(); ++f) {
    const json& frame = (*list)[f];
    const std::string where = StrCat(path, ": frame entry ", f);
    if (!frame.is_object() || !frame.contains("instances"))
      HB_THROW(where, " has no \"instances\"");
    cam.ids.push_back(MmposeFrameId(frame, f, with_ids, cam, where));
    cam.persons.push_back(ReadMmposeInstances(frame["instances"], where + " instances",
                                              num_keypoints, layout_name, clip));
  }
  return cam;
}

}  // namespace hb::precomputed_internal
