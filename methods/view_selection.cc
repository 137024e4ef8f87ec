#include "methods/view_selection.h"

namespace hb {

const OptionFields<ViewSelectionOptions>& ViewSelectionOptions::Fields() {
  using O = ViewSelectionOptions;
  static const auto* f =
      &(*new OptionFields<O>("ViewSelectionOptions"))
           .Add("min_confidence", &O::min_confidence, "",
                "detections below this confidence are ignored (kept: >= this and > 0)",
                Rule::UnitInterval())
           .Add("min_cameras", &O::min_cameras, "",
                "fewer cameras seeing a point -> too_few_views", Rule::AtLeast(2))
           .Add("min_ray_angle_deg", &O::min_ray_angle_deg, "deg",
                "lines of sight closer to parallel -> degenerate", Rule::Range(0, 90, true));
  return *f;
}

}  // namespace hb
