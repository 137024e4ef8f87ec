#pragma once

// The `robust_triangulation` method (paper section E.1, after Roy et al.):
// per keypoint-frame, undistort every detection through its lens model, DLT
// for every camera pair, geometric median of the pairwise points (Weiszfeld),
// pair weights exp(-d^2 / sigma^2) from their distance d to the median,
// per-camera weight = median over its pairs, then a final confidence- and
// camera-weighted DLT by SVD (methods/triangulation.h,
// docs/methods/triangulation.md). Model-free; any keypoint set.

#include "core/options.h"
#include "core/plugins.h"
#include "methods/view_selection.h"

namespace hb {

struct RobustTriangulationOptions {
  // Spread of the pairwise weights exp(-d^2 / sigma^2), metres. The paper's
  // code used 0.15 m, which barely down-weights outliers at hand scale; the
  // default comes from the sweep in docs/methods/triangulation.md.
  double sigma_m = 0.02;
  // Adaptive spread: sigma = max(sigma_m, sigma_spread_factor x the median
  // distance of the pairwise points to their geometric median), so that large
  // detector noise widens the weights instead of rejecting good cameras.
  // 0 = a fixed sigma_m, as in the paper. Default from the sweep in
  // docs/methods/triangulation.md.
  double sigma_spread_factor = 2;
  // Which detections take part (below min_confidence: in no pair and with
  // no weight; missing ones never do) and when a point counts as seen (keys
  // min_confidence, min_cameras, min_ray_angle_deg: lines of sight closer to
  // parallel make a pair, and the final DLT, degenerate).
  ViewSelectionOptions views;
  // Worker threads over frames; 0 = hardware concurrency. Results are
  // bit-identical for any value (frames are independent).
  int num_threads = 0;

  void Check() const { Fields().Check(*this); }
  static const OptionFields<RobustTriangulationOptions>& Fields();
};

class RobustTriangulationMethod : public Method {
 public:
  explicit RobustTriangulationMethod(const RobustTriangulationOptions& options);
  // keypoints_in_world, point_status (valid, too_few_views, degenerate,
  // behind_camera), point_confidence (sum over cameras of camera weight x
  // detection confidence / number of cameras that saw the point; 0 unless
  // valid) and a summary whose iterations are the Weiszfeld iterations and
  // converged says every geometric median converged. Throws hb::Error for
  // input it cannot use (see CheckTriangulationInput).
  Reconstruction Reconstruct(const MethodInput& input) const override;
  const RobustTriangulationOptions& options() const { return options_; }

 private:
  RobustTriangulationOptions options_;
};

}  // namespace hb
