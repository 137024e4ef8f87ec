#include "methods/dlt.h"

#include "core/angles.h"
#include "methods/triangulation.h"

namespace hb {

const OptionFields<DltOptions>& DltOptions::Fields() {
  static const auto* f =
      &(*new OptionFields<DltOptions>("DltOptions"))
           .AddGroup("", &DltOptions::views, ViewSelectionOptions::Fields())
           .Add("num_threads", &DltOptions::num_threads, "",
                "threads over frames, 0 = hardware concurrency (results do not depend on it)",
                Rule::NonNegative());
  return *f;
}

DltMethod::DltMethod(const DltOptions& options) : options_(options) { options_.Check(); }

Reconstruction DltMethod::Reconstruct(const MethodInput& input) const {
  ConditionedRig conditioned;
  if (input.rig) conditioned = ConditionedRig(*input.rig);
  DltThresholds thresholds;
  thresholds.min_views = options_.views.min_cameras;
  thresholds.min_ray_angle_rad = DegToRad(options_.views.min_ray_angle_deg);
  return TriangulateAllPoints(
      input, "dlt", options_.views.min_confidence, options_.num_threads,
      [&](const std::vector<TriangulationView>& views) {
        const TriangulationResult r = TriangulatePoint(conditioned, views, thresholds);
        PointEstimate e;
        e.status = r.status;
        if (r.status == PointStatus::kValid) {
          e.point_in_world = r.point_in_world;
          double sum = 0;
          for (const TriangulationView& v : views) sum += v.weight;
          e.confidence = views.empty() ? 0 : sum / views.size();
        }
        return e;
      });
}

}  // namespace hb
