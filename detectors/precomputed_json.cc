// The `precomputed` detector's JSON readers (detectors/precomputed_internal.h):
// OpenPose's per-frame files and MMPose's video files or per-frame files.

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <simdjson.h>
#include <string>
#include <string_view>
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

// parse() of the text of file `path`, nlohmann::json's errors rethrown as
// hb::Error naming the file.
template <typename F>
auto ParsingJson(const std::string& path, F parse) -> decltype(parse()) {
  try {
    return parse();
  } catch (const json::parse_error& e) {
    HB_THROW(path, ": malformed JSON at byte ", e.byte, ": ", e.what());
  } catch (const json::exception& e) {
    // out_of_range for a number like 1e400 that no double holds.
    HB_THROW(path, ": malformed JSON: ", e.what());
  }
}

json ParseJsonFile(const std::string& path) {
  const std::string text = ReadTextFile(path);
  return ParsingJson(path, [&] { return json::parse(text); });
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

// The kinds of JSON value, as nlohmann::json's type_name() names them.
enum class Kind : uint8_t { kNull, kBoolean, kNumber, kString, kArray, kObject, kBinary };

const char* KindName(Kind k) {
  switch (k) {
    case Kind::kNull: return "null";
    case Kind::kBoolean: return "boolean";
    case Kind::kNumber: return "number";
    case Kind::kString: return "string";
    case Kind::kArray: return "array";
    case Kind::kObject: return "object";
    case Kind::kBinary: return "binary";
  }
  return "unknown";
}

// The kind of a value simdjson parsed.
Kind KindOf(simdjson::dom::element_type t) {
  using T = simdjson::dom::element_type;
  switch (t) {
    case T::ARRAY: return Kind::kArray;
    case T::OBJECT: return Kind::kObject;
    case T::INT64:
    case T::UINT64:
    case T::DOUBLE: return Kind::kNumber;
    case T::STRING: return Kind::kString;
    case T::BOOL: return Kind::kBoolean;
    case T::NULL_VALUE: return Kind::kNull;
  }
  return Kind::kNull;
}

// One OpenPose file read straight into what ReadOpenPoseFrame checks, without
// a nlohmann::json document (docs/performance.md "Readers"): the top-level
// value's kind, the "people" array and, of each of its entries, whether it is
// an object with `field` and that field's values (kind, and the number for
// numbers). simdjson's DOM parser (which validates the whole document, UTF-8
// included) reads what it accepts; whatever it refuses, nlohmann::json's SAX
// interface parses again, so that the values, the last of a repeated key and
// every error are json::parse's. Nothing is checked while parsing (a
// malformed file reports its syntax error first, as json::parse does); a
// syntax error or a number no double holds throws the exception json::parse
// would.
class OpenPoseFile {
 public:
  using string_t = json::string_t;

  struct Value {
    Kind kind;
    double number;  // for kNumber
  };
  struct Entry {  // one entry of "people"
    bool is_object = false;
    bool has_field = false;
    Kind field_kind = Kind::kNull;
    std::vector<Value> values;  // the field's array
  };

  explicit OpenPoseFile(const std::string& field) : field_(field) {}

  // Parses `text`; the buffers (and simdjson's parser) are reused from one
  // file to the next. On any simdjson error (syntax, UTF-8, depth, an integer
  // beyond 64 bits, a byte-order mark, ...) nlohmann::json parses the text
  // (and reports, as json::parse would).
  void Parse(const std::string& text) {
    Reset();
    if (SimdParse(text)) return;
    Reset();
    json::sax_parse(text, this);
  }

  bool IsOpenPose() const {
    return top_kind_ == Kind::kObject && has_people_ && people_kind_ == Kind::kArray;
  }
  size_t num_people() const { return num_people_; }
  const Entry& person(size_t p) const { return people_[p]; }

  // The SAX interface (nlohmann::json::sax_parse).
  bool null() { return Place(Kind::kNull, kNaN); }
  bool boolean(bool) { return Place(Kind::kBoolean, 0); }
  bool number_integer(json::number_integer_t v) {
    return Place(Kind::kNumber, static_cast<double>(v));
  }
  bool number_unsigned(json::number_unsigned_t v) {
    return Place(Kind::kNumber, static_cast<double>(v));
  }
  bool number_float(json::number_float_t v, const string_t&) { return Place(Kind::kNumber, v); }
  bool string(string_t&) { return Place(Kind::kString, 0); }
  bool binary(json::binary_t&) { return Place(Kind::kBinary, 0); }
  bool start_object(std::size_t) { return Open(Kind::kObject); }
  bool end_object() { return Close(); }
  bool start_array(std::size_t) { return Open(Kind::kArray); }
  bool end_array() { return Close(); }
  bool key(string_t& k) {
    Key(k);
    return true;
  }
  template <typename Exception>
  bool parse_error(std::size_t, const std::string&, const Exception& e) {
    throw e;
  }

 private:
  // What an open array or object is (the SAX path).
  enum class Role : uint8_t { kTop, kPeople, kPerson, kField, kOther };

  // A value starts (a scalar, or an array or object opening): records it
  // where it belongs and returns the role it has if it is a container.
  Role Record(Kind kind, double number) {
    if (stack_.empty()) {
      top_kind_ = kind;
      return kind == Kind::kObject ? Role::kTop : Role::kOther;
    }
    switch (stack_.back()) {
      case Role::kTop:
        if (!slot_) return Role::kOther;
        has_people_ = true;
        people_kind_ = kind;
        num_people_ = 0;
        return kind == Kind::kArray ? Role::kPeople : Role::kOther;
      case Role::kPeople:
        return NewEntry(kind) ? Role::kPerson : Role::kOther;
      case Role::kPerson: {
        if (!slot_) return Role::kOther;
        Entry& e = people_[num_people_ - 1];
        e.has_field = true;
        e.field_kind = kind;
        e.values.clear();
        return kind == Kind::kArray ? Role::kField : Role::kOther;
      }
      case Role::kField:
        people_[num_people_ - 1].values.push_back({kind, number});
        return Role::kOther;
      case Role::kOther:
        return Role::kOther;
    }
    return Role::kOther;
  }
  // The next entry of "people", of kind `kind`; true for an object.
  bool NewEntry(Kind kind) {
    if (num_people_ == people_.size()) people_.emplace_back();
    Entry& e = people_[num_people_++];
    e.is_object = kind == Kind::kObject;
    e.has_field = false;
    e.values.clear();
    return e.is_object;
  }
  bool Place(Kind kind, double number) {
    Record(kind, number);
    return true;
  }
  bool Open(Kind kind) {
    const Role r = Record(kind, 0);
    stack_.push_back(r);
    return true;
  }
  bool Close() {
    stack_.pop_back();
    return true;
  }
  void Key(std::string_view k) {
    const Role r = stack_.back();
    slot_ = (r == Role::kTop && k == "people") || (r == Role::kPerson && k == field_);
  }
  void Reset() {
    stack_.clear();
    top_kind_ = Kind::kNull;
    has_people_ = false;
    people_kind_ = Kind::kNull;
    num_people_ = 0;
    slot_ = false;
  }

  // simdjson's DOM parse of `text` into the same buffers; false (nothing
  // read) for any document simdjson refuses. Objects are iterated field by
  // field, so that of a repeated key the last counts, as in json::parse (at_key
  // would give the first). Numbers as nlohmann::json reads them: int64, uint64
  // or a correctly rounded double ("-0" is int64 0 in simdjson 3.0.1, as in
  // nlohmann, so 0.0; "-0.0" the double -0.0 in both); an integer beyond 64
  // bits or a number no double holds is an error, read by nlohmann.
  bool SimdParse(const std::string& text) {
    // simdjson reads up to SIMDJSON_PADDING bytes past the end: a reused,
    // padded copy (ReadTextFile's string has no room to spare).
    const size_t n = text.size();
    if (padded_.size() < n + simdjson::SIMDJSON_PADDING)
      padded_.resize(n + simdjson::SIMDJSON_PADDING);
    std::memcpy(padded_.data(), text.data(), n);
    std::memset(padded_.data() + n, 0, simdjson::SIMDJSON_PADDING);
    simdjson::dom::element doc;
    if (parser_.parse(padded_.data(), n, false).get(doc) != simdjson::SUCCESS) return false;
    top_kind_ = KindOf(doc.type());
    simdjson::dom::object top;
    if (doc.get_object().get(top) != simdjson::SUCCESS) return true;  // not an object
    simdjson::dom::element people;
    for (const simdjson::dom::key_value_pair kv : top)
      if (kv.key == "people") {
        people = kv.value;
        has_people_ = true;
      }
    if (!has_people_) return true;
    people_kind_ = KindOf(people.type());
    simdjson::dom::array entries;
    if (people.get_array().get(entries) != simdjson::SUCCESS) return true;  // not an array
    for (const simdjson::dom::element person : entries) {
      simdjson::dom::object fields;
      if (!NewEntry(KindOf(person.type())) || person.get_object().get(fields) != simdjson::SUCCESS)
        continue;
      Entry& e = people_[num_people_ - 1];
      simdjson::dom::element value;
      for (const simdjson::dom::key_value_pair kv : fields)
        if (kv.key == field_) {
          value = kv.value;
          e.has_field = true;
        }
      if (!e.has_field) continue;
      e.field_kind = KindOf(value.type());
      simdjson::dom::array values;
      if (value.get_array().get(values) != simdjson::SUCCESS) continue;  // not an array
      for (const simdjson::dom::element v : values)
        e.values.push_back({KindOf(v.type()), SimdNumber(v)});
    }
    return true;
  }
  // A simdjson value as a double: numbers as nlohmann::json converts them,
  // null NaN (as the SAX path records it), 0 for the rest.
  static double SimdNumber(const simdjson::dom::element& v) {
    using T = simdjson::dom::element_type;
    int64_t i = 0;
    uint64_t u = 0;
    double d = 0;
    switch (v.type()) {
      case T::INT64: return v.get_int64().get(i) == simdjson::SUCCESS ? static_cast<double>(i) : 0;
      case T::UINT64:
        return v.get_uint64().get(u) == simdjson::SUCCESS ? static_cast<double>(u) : 0;
      case T::DOUBLE: return v.get_double().get(d) == simdjson::SUCCESS ? d : 0;
      case T::NULL_VALUE: return kNaN;
      default: return 0;
    }
  }

  const std::string& field_;
  simdjson::dom::parser parser_;  // its buffers are reused from file to file
  std::vector<char> padded_;      // the text, padded for simdjson
  std::vector<Role> stack_;       // the SAX path's open arrays and objects
  bool slot_ = false;             // the value after the last key is "people" or the field
  Kind top_kind_ = Kind::kNull;
  bool has_people_ = false;
  Kind people_kind_ = Kind::kNull;
  std::vector<Entry> people_;  // the first num_people_ are this file's
  size_t num_people_ = 0;
};

// A number of an OpenPose field (null = NaN); `where()` names it, built only
// for an error.
template <typename Where>
double Number(const OpenPoseFile::Value& v, const Where& where) {
  if (v.kind == Kind::kNumber) return v.number;
  if (v.kind == Kind::kNull) return kNaN;
  HB_THROW(where(), " is ", KindName(v.kind), ", not a number");
}

// OpenPose: people[].<field> = [x, y, c] * n; c = 0 and a point with x = 0 or
// y = 0 are missing (OpenPose writes (0, 0, 0) for a missing point; some
// writers keep a confidence there). Those with confidence > 0 are counted.
// `reader` holds the buffers of the camera's files.
std::vector<Person> ReadOpenPoseFrame(const std::string& file, const std::string& field,
                                      size_t num_keypoints, const std::string& layout_name,
                                      OpenPoseFile* reader, int* zero_coordinate_points) {
  const std::string text = ReadTextFile(file);
  ParsingJson(file, [&] { reader->Parse(text); });
  if (!reader->IsOpenPose())
    HB_THROW(file, ": not an OpenPose file (needs an object with a \"people\" array)");
  std::vector<Person> persons;
  for (size_t p = 0; p < reader->num_people(); ++p) {
    const std::string where = StrCat(file, ": people[", p, "].", field);
    const OpenPoseFile::Entry& entry = reader->person(p);
    if (!entry.is_object || !entry.has_field)
      HB_THROW(file, ": people[", p, "] has no \"", field, "\"");
    if (entry.field_kind != Kind::kArray)
      HB_THROW(where, " is ", KindName(entry.field_kind), ", not an array");
    const std::vector<OpenPoseFile::Value>& arr = entry.values;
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
  OpenPoseFile reader(field);
  for (const auto& [id, file] : FrameFiles(dir, camera)) {
    cam.ids.push_back(id);
    cam.persons.push_back(ReadOpenPoseFrame(file, field, num_keypoints, layout_name, &reader,
                                            &cam.zero_coordinate_points));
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
