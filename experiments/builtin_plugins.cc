#include "experiments/builtin_plugins.h"

#include "detectors/onnx_detector.h"
#include "detectors/precomputed.h"
#include "methods/dlt.h"
#include "methods/end_to_end.h"
#include "methods/robust_triangulation.h"
#include "methods/two_stage.h"
#include "synthetic/detector_error.h"

namespace hb {

void RegisterBuiltinDetectors(DetectorRegistry* registry) {
  // Built-in detectors are registered here, one line each.
  RegisterSyntheticErrorDetector(registry);  // preset-aware factory: explicit keys beat the preset
  RegisterPrecomputedDetector(registry);
  RegisterOnnxDetector(registry);
}

void RegisterBuiltinMethods(MethodRegistry* registry) {
  // Built-in methods are registered here, one line each.
  RegisterPlugin<DltMethod, DltOptions>(
      registry, "dlt", "confidence-weighted DLT over all cameras (Hartley & Zisserman 12.2)");
  RegisterPlugin<RobustTriangulationMethod, RobustTriangulationOptions>(
      registry, "robust_triangulation",
      "pairwise DLT, geometric median, down-weighted outlier cameras (paper E.1, Roy et al.)");
  RegisterPlugin<TwoStageMethod, TwoStageOptions>(
      registry, "two_stage",
      "robust triangulation, median filter, gap fill, scaling on static frames, per-frame IK "
      "(paper E.2)");
  RegisterPlugin<EndToEndMethod, EndToEndOptions>(
      registry, "end_to_end",
      "trajectory + scales + offsets fitted to the 2D keypoints (paper F): bspline or mlp");
}

Plugins MakeBuiltinPlugins() {
  Plugins p;
  RegisterBuiltinDetectors(&p.detectors);
  RegisterBuiltinMethods(&p.methods);
  return p;
}

}  // namespace hb
