#include "methods/robust_triangulation.h"

#include "core/angles.h"
#include "methods/triangulation.h"

namespace hb {

namespace {
}

const OptionFields<RobustTriangulationOptions>& RobustTriangulationOptions::Fields() {
  using O = RobustTriangulationOptions;
  static const auto* f =
      &(*new OptionFields<O>("RobustTriangulationOptions"))
           .Add("sigma_m", &O::sigma_m, "m",
                "spread of the pairwise weights exp(-d^2/sigma^2), d = distance to the median",
                Rule::Positive())
           .Add("sigma_spread_factor", &O::sigma_spread_factor, "",
                "sigma = max(sigma_m, factor x median pair distance to the median); 0 = fixed",
                Rule::NonNegative())
           .AddGroup("", &O::views, ViewSelectionOptions::Fields())
           .Add("num_threads", &O::num_threads, "",
                "threads over frames, 0 = hardware concurrency (results do not depend on it)",
                Rule::NonNegative());
  return *f;
}

RobustTriangulationMethod::RobustTriangulationMethod(const RobustTriangulationOptions& options)
    : options_(options) {
  options_.Check();
}

Reconstruction RobustTriangulationMethod::Reconstruct(const MethodInput& input) const {
  ConditionedRig conditioned;
  if (input.rig) conditioned = ConditionedRig(*input.rig);
  RobustParams params;
  params.sigma_m = options_.sigma_m;
  params.spread_factor = options_.sigma_spread_factor;
  params.thresholds.min_views = options_.views.min_cameras;
  params.thresholds.min_ray_angle_rad = DegToRad(options_.views.min_ray_angle_deg);
  return TriangulateAllPoints(
      input, "robust_triangulation", options_.views.min_confidence, options_.num_threads,
      [&](const std::vector<TriangulationView>& views) {
        const RobustTriangulationResult r = RobustTriangulatePoint(conditioned, views, params);
        PointEstimate e;
        e.status = r.final.status;
        e.iterations = r.median_iterations;
        e.converged = r.median_converged;
        if (r.final.status == PointStatus::kValid) {
          e.point_in_world = r.final.point_in_world;
          e.confidence = r.confidence;
        }
        return e;
      });
}

}  // namespace hb
