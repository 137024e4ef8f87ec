#include "core/marker_map.h"

#include <map>
#include <set>

#include "core/error.h"
#include "core/keypoint_set.h"

namespace hb {

namespace {

const std::string& ScalarOrThrow(const ConfigNode& node, const std::string& what) {
  if (!node.IsScalar() || node.scalar().empty())
    HB_THROW(node.Where(), ": ", what, " must be a non-empty name, got ",
             ConfigNode::KindName(node.kind()));
  return node.scalar();
}

// "site:<name>" / "body:<name>" / "<name>" (a site) into the entry.
void SetTarget(const std::string& text, const std::string& where, MarkerMapEntry* entry) {
  static const std::string kSite = "site:", kBody = "body:";
  if (text.compare(0, kBody.size(), kBody) == 0) {
    entry->body = text.substr(kBody.size());
    if (entry->body.empty())
      HB_THROW(where, ": keypoint '", entry->keypoint, "': 'body:' names no body");
  } else {
    entry->site = text.compare(0, kSite.size(), kSite) == 0 ? text.substr(kSite.size()) : text;
    if (entry->site.empty())
      HB_THROW(where, ": keypoint '", entry->keypoint, "': 'site:' names no site");
  }
}

}  // namespace

MarkerMap MarkerMap::FromConfig(const ConfigNode& node) {
  MarkerMap map;
  map.source_ = node.mark().file.empty() ? "<config>" : node.mark().file;
  if (!node.IsMap())
    HB_THROW(node.Where(), ": a marker map must be a map with keys keypoint_set, markers, "
             "scale_groups; got ", ConfigNode::KindName(node.kind()));
  const std::vector<std::string> known = {"keypoint_set", "markers", "scale_groups"};
  for (const ConfigEntry& e : node.entries()) {
    bool ok = false;
    for (const std::string& k : known) ok = ok || k == e.key;
    if (!ok)
      HB_THROW(e.key_mark.ToString(), ": ", UnknownNameMessage("marker map key", e.key, known));
  }
  if (const ConfigNode* set = node.Find("keypoint_set"))
    map.keypoint_set_ = ScalarOrThrow(*set, "keypoint_set");

  const ConfigNode* markers = node.Find("markers");
  if (markers == nullptr) HB_THROW(node.Where(), ": marker map has no 'markers' key");
  if (!markers->IsMap() || markers->entries().empty())
    HB_THROW(markers->Where(), ": 'markers' must be a non-empty map keypoint -> site");
  for (const ConfigEntry& e : markers->entries()) {
    MarkerMapEntry entry;
    entry.keypoint = e.key;
    SetTarget(ScalarOrThrow(e.value, "the site of keypoint '" + e.key + "'"),
              e.key_mark.ToString(), &entry);
    entry.mark = e.key_mark;
    map.markers_.push_back(entry);
  }

  if (const ConfigNode* groups = node.Find("scale_groups")) {
    if (!groups->IsMap())
      HB_THROW(groups->Where(), ": 'scale_groups' must be a map group -> list of bodies");
    for (const ConfigEntry& e : groups->entries()) {
      ScaleGroupSpec group;
      group.name = e.key;
      group.mark = e.key_mark;
      if (!e.value.IsSequence() || e.value.items().empty())
        HB_THROW(e.key_mark.ToString(), ": scale group '", e.key,
                 "' must be a non-empty list of body names");
      for (const ConfigNode& item : e.value.items()) {
        group.bodies.push_back(ScalarOrThrow(item, "a body of scale group '" + e.key + "'"));
        group.body_marks.push_back(item.mark());
      }
      map.scale_groups_.push_back(group);
    }
  }
  map.Validate();
  return map;
}

MarkerMap MarkerMap::FromLists(const std::vector<std::string>& keypoints,
                               const std::vector<std::string>& sites,
                               const std::vector<ScaleGroupSpec>& scale_groups,
                               const std::string& keypoint_set) {
  HB_CHECK(keypoints.size() == sites.size(), "one site per keypoint");
  MarkerMap map;
  map.keypoint_set_ = keypoint_set;
  for (size_t i = 0; i < keypoints.size(); ++i) {
    MarkerMapEntry entry;
    entry.keypoint = keypoints[i];
    SetTarget(sites[i], "marker map <code>", &entry);
    map.markers_.push_back(entry);
  }
  map.scale_groups_ = scale_groups;
  for (ScaleGroupSpec& g : map.scale_groups_) g.body_marks.resize(g.bodies.size());
  map.Validate();
  return map;
}

void MarkerMap::Validate() {
  auto where = [this](const SourceMark& mark) {
    return mark.file.empty() && mark.line == 0 ? "marker map " + source_ : mark.ToString();
  };
  std::set<std::string> seen;
  for (const MarkerMapEntry& m : markers_)
    if (!seen.insert(m.keypoint).second)
      HB_THROW(where(m.mark), ": keypoint '", m.keypoint, "' is mapped twice");
  std::set<std::string> group_names;
  for (const ScaleGroupSpec& g : scale_groups_) {
    if (!group_names.insert(g.name).second)
      HB_THROW(where(g.mark), ": scale group '", g.name, "' appears twice");
    if (g.bodies.empty()) HB_THROW(where(g.mark), ": scale group '", g.name, "' has no bodies");
    std::set<std::string> bodies;
    for (size_t i = 0; i < g.bodies.size(); ++i)
      if (!bodies.insert(g.bodies[i]).second)
        HB_THROW(where(g.body_marks[i]), ": body '", g.bodies[i], "' is listed twice in scale group '",
                 g.name, "'");
  }
  if (keypoint_set_.empty()) return;
  const KeypointSet* set = nullptr;
  try {
    set = &KeypointSet::Builtin(keypoint_set_);
  } catch (const Error& e) {
    HB_THROW("marker map ", source_, ": keypoint_set: ", e.what());
  }
  // Markers take the keypoint set's order; each keypoint exactly once.
  std::map<std::string, MarkerMapEntry> by_name;
  for (const MarkerMapEntry& m : markers_) {
    if (set->Find(m.keypoint) < 0)
      HB_THROW(where(m.mark), ": ",
               UnknownNameMessage("keypoint of set '" + keypoint_set_ + "'", m.keypoint,
                                  set->names()));
    by_name[m.keypoint] = m;
  }
  std::vector<std::string> missing;
  for (const std::string& name : set->names())
    if (!by_name.count(name)) missing.push_back(name);
  if (!missing.empty())
    HB_THROW("marker map ", source_, ": keypoints of set '", keypoint_set_,
             "' without a site: ", Join(missing, ", "));
  markers_.clear();
  for (const std::string& name : set->names()) markers_.push_back(by_name[name]);
}

std::vector<std::string> MarkerMap::KeypointNames() const {
  std::vector<std::string> names;
  for (const MarkerMapEntry& m : markers_) names.push_back(m.keypoint);
  return names;
}

}  // namespace hb
