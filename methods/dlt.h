#pragma once

// The `dlt` method: confidence-weighted DLT of every keypoint-frame over all
// cameras that see it, solved by SVD in normalised camera coordinates and a
// conditioned world (methods/triangulation.h, docs/methods/triangulation.md;
// Hartley & Zisserman 2004, 12.2). Model-free; any keypoint set.

#include "core/options.h"
#include "core/plugins.h"
#include "methods/view_selection.h"

namespace hb {

struct DltOptions {
  // Which detections take part (min_confidence; missing ones never do) and
  // when a point counts as seen (keys min_confidence, min_cameras,
  // min_ray_angle_deg). The detections kept weight their DLT rows by their
  // confidence.
  ViewSelectionOptions views;
  // Worker threads over frames; 0 = hardware concurrency. Results are
  // bit-identical for any value (frames are independent).
  int num_threads = 0;

  void Check() const { Fields().Check(*this); }
  static const OptionFields<DltOptions>& Fields();
};

class DltMethod : public Method {
 public:
  explicit DltMethod(const DltOptions& options);
  // keypoints_in_world, point_status (valid, too_few_views, degenerate,
  // behind_camera) and point_confidence (mean confidence of the views used;
  // 0 unless valid) for every keypoint-frame. Throws hb::Error for input it
  // cannot use (see CheckTriangulationInput).
  Reconstruction Reconstruct(const MethodInput& input) const override;
  const DltOptions& options() const { return options_; }

 private:
  DltOptions options_;
};

}  // namespace hb
