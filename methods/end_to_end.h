#pragma once

// The `end_to_end` method (paper section F, docs/architecture.md s.6 and s.11): joint
// coordinate trajectories, the subject's scales and marker offsets fitted
// directly to the 2D keypoints of every camera by minimising the objective of
// methods/reprojection_objective.h (confidence-weighted Huber reprojection
// error + lambda x mean squared marker offset, paper F.4), initialised from
// the two-stage fit (methods/two_stage.h). docs/methods/end_to_end.md.
//
// Two trajectories, one file pair each: `bspline`, methods/bspline_trajectory.h
// (uniform cubic B-splines, Ceres Levenberg-Marquardt), and `mlp`,
// methods/mlp_trajectory.h (the paper's implicit function,
// docs/methods/end_to_end_mlp.md). This file is the plugin: its options, the
// initialisation, the Huber threshold and gate scaled to the initial fit, and
// the observability of the result.

#include <string>
#include <vector>

#include "core/data.h"
#include "core/kinematics.h"
#include "core/options.h"
#include "core/plugins.h"
#include "methods/bspline_trajectory.h"
#include "methods/mlp_trajectory.h"
#include "methods/model_fit.h"
#include "methods/reprojection_objective.h"
#include "methods/two_stage.h"

namespace hb {

// Options of the `end_to_end` plugin.
struct EndToEndOptions {
  // "bspline" (methods/bspline_trajectory.h) or "mlp" (methods/mlp_trajectory.h).
  std::string trajectory = "bspline";
  // The objective (ReprojectionObjectiveOptions). huber_median_factor > 0:
  // the Huber threshold is AdaptiveHuberPx(reprojection errors of the
  // initial two-stage fit, huber_median_factor, huber_px), i.e. scaled to the
  // detector's error with huber_px as its floor; 0: huber_px itself (the
  // paper's fixed 1 px). docs/methods/end_to_end.md "Robust loss".
  double huber_px = 1;
  double huber_median_factor = 3;
  // > 0: detections whose reprojection error under the initial two-stage
  // fit exceeds max(huber_px, gate_median_factor x the median of those
  // errors) are left out of the fit (GateDetectionsByReprojection): a
  // robust init's verdict on swaps and confident gross errors, which the
  // Huber loss would otherwise still weigh linearly. 0: off.
  double gate_median_factor = 3;
  double offset_weight = 1e3;
  // Detections with a confidence below this are ignored (the same rule as
  // every triangulation-based method: kept when confidence >= min_confidence
  // and > 0); also the two-stage initialisation's min_confidence.
  double min_confidence = 0;
  // The B-spline fit: its keys are BSplineTrajectoryOptions' own names
  // (knot_spacing_frames, max_iterations, ...), declared there once.
  BSplineTrajectoryOptions bspline;
  // The MLP fit (methods/mlp_trajectory.h): keys mlp_ + its field names
  // (mlp_iterations, ...). mlp_preset names the preset they start from:
  // "default" = MlpTrajectoryOptions(), "paper" = PaperPreset(). Reading a
  // config applies it (ApplyMlpPreset, the field list's preset hook) before
  // the keys given explicitly, so explicit keys win.
  std::string mlp_preset = "default";
  MlpTrajectoryOptions mlp;

  // The options of the two-stage initialisation: TwoStageOptions() with
  // min_confidence (the run's cache shares the fit with a two_stage task of
  // the same options, methods/two_stage.h CachedTwoStageFit).
  TwoStageOptions InitOptions() const;
  // The objective's options as given (huber_px as the threshold).
  ReprojectionObjectiveOptions Objective() const;
  // The objective the plugin fits from the initial fit `init`: Objective()
  // with, when huber_median_factor > 0, the threshold AdaptiveHuberPx of
  // init's reprojection errors. Throws as ReprojectionErrorsPx.
  ReprojectionObjectiveOptions ObjectiveFor(const Observations2D& observations, const Rig& rig,
                                            const KinematicModel& model, const ModelFit& init) const;
  // The same from the initial fit's reprojection errors (ReprojectionErrorsPx
  // with Objective()), when the caller has them already.
  ReprojectionObjectiveOptions ObjectiveForInitErrors(const std::vector<double>& init_errors_px) const;
  // Sets `mlp` from the preset named by mlp_preset; throws hb::Error for an
  // unknown preset.
  void ApplyMlpPreset();
  // The field rules plus bspline's min_scale < max_scale; throws hb::Error
  // naming the field.
  void Check() const;
  static const OptionFields<EndToEndOptions>& Fields();
};

class EndToEndMethod : public Method {
 public:
  explicit EndToEndMethod(const EndToEndOptions& options);
  bool NeedsModel() const override { return true; }
  // FitTwoStage (default TwoStageOptions with this method's min_confidence),
  // then the chosen trajectory fit (FitBSplineTrajectory, or FitMlpTrajectory
  // seeded with input.seed), then ModelFitToReconstruction. The
  // summary's seconds include the initialisation. Throws hb::Error without
  // observations, rig or model, and for input the fits refuse.
  Reconstruction Reconstruct(const MethodInput& input) const override;
  const EndToEndOptions& options() const { return options_; }

 private:
  EndToEndOptions options_;
};

}  // namespace hb
