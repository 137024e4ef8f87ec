#pragma once

// The view-selection options every triangulation-based method shares (dlt,
// robust_triangulation, two_stage's first stage): which 2D detections take
// part, and when a point counts as seen. Declared once here and reached
// from each method's YAML keys through OptionFields::AddGroup, so that the
// methods cannot drift apart in names, defaults or rules.

#include "core/options.h"

namespace hb {

struct ViewSelectionOptions {
  // Detections with a confidence below this are ignored: a detection takes
  // part when it is not missing (finite pixel, confidence > 0) and its
  // confidence is >= min_confidence (the one rule, docs/options.md).
  double min_confidence = 0;
  // Fewer cameras than this seeing a point -> status too_few_views.
  int min_cameras = 2;
  // Lines of sight closer to parallel than this -> status degenerate. Degrees.
  double min_ray_angle_deg = 1;

  void Check() const { Fields().Check(*this); }
  static const OptionFields<ViewSelectionOptions>& Fields();
};

}  // namespace hb
