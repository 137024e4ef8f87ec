#pragma once

// The marker map of a kinematic model (docs/architecture.md s.5): which MJCF site stands for
// which keypoint, and which bodies each scale group scales. Parsed from a
// ConfigNode (experiments/ reads the YAML file), so core/ never sees yaml-cpp.
//
//   keypoint_set: arm_hand_28        # optional: a built-in KeypointSet; the map must
//                                    # then cover exactly its keypoints, in any order,
//                                    # and markers take the set's order
//   markers:                         # keypoint name -> site name, or body:<name>
//     sternum: sternum               # a site (also written site:sternum)
//     index_mcp: body:proxph2        # the origin of a body (a model whose joint
//     ...                            # centres are body origins, not sites)
//   scale_groups:                    # optional: group name -> list of body names
//     humerus: [humerus]
//     ...

#include <string>
#include <vector>

#include "core/config.h"

namespace hb {

// One keypoint -> site (or body origin) line of the map, with where it was written.
struct MarkerMapEntry {
  std::string keypoint;  // keypoint name (unique in the map)
  std::string site;      // MJCF site name ("" when the keypoint is a body origin)
  std::string body;      // MJCF body name whose origin is the keypoint ("" for a site)
  SourceMark mark;       // file:line of the entry, for errors about the site
};

// One scale group: an isotropic scale that multiplies the offsets of the
// children of each listed body and the positions of its sites.
struct ScaleGroupSpec {
  std::string name;                     // unique in the map
  std::vector<std::string> bodies;      // MJCF body names (unique within the group)
  std::vector<SourceMark> body_marks;   // file:line of each body name
  SourceMark mark;                      // file:line of the group's key
};

class MarkerMap {
 public:
  MarkerMap() = default;

  // Parses and validates a map node (see the file comment). Throws hb::Error
  // with file:line for: a node that is not a map, an unknown top-level key
  // (listing the known ones), a non-scalar keypoint or site name, a keypoint
  // listed twice, an empty name after "site:" or "body:", an unknown keypoint_set, keypoints missing from or not in
  // the keypoint set, a group without bodies or a body listed twice in a group.
  static MarkerMap FromConfig(const ConfigNode& node);

  // A map written in code: keypoint i -> site sites[i] (or "body:<name>",
  // "site:<name>" as in a file). Throws on duplicates.
  static MarkerMap FromLists(const std::vector<std::string>& keypoints,
                             const std::vector<std::string>& sites,
                             const std::vector<ScaleGroupSpec>& scale_groups = {},
                             const std::string& keypoint_set = "");

  // Name of the built-in keypoint set the map declares ("" if none).
  const std::string& keypoint_set() const { return keypoint_set_; }
  // Markers in model order (the keypoint set's order when one is declared,
  // otherwise the order of the file).
  const std::vector<MarkerMapEntry>& markers() const { return markers_; }
  const std::vector<ScaleGroupSpec>& scale_groups() const { return scale_groups_; }
  // Keypoint names in marker order.
  std::vector<std::string> KeypointNames() const;
  // Where the map came from ("file" or "<code>"), for messages.
  const std::string& source() const { return source_; }

 private:
  void Validate();

  std::string keypoint_set_;
  std::vector<MarkerMapEntry> markers_;
  std::vector<ScaleGroupSpec> scale_groups_;
  std::string source_ = "<code>";
};

}  // namespace hb
