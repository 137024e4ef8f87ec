#include "methods/end_to_end.h"

#include <chrono>
#include <memory>

#include "core/error.h"
#include "methods/observability.h"
#include "methods/two_stage.h"

namespace hb {

const OptionFields<EndToEndOptions>& EndToEndOptions::Fields() {
  using O = EndToEndOptions;
  static const auto* f =
      &(*new OptionFields<O>("EndToEndOptions"))
           .Add(
               "trajectory", &O::trajectory, "",
               "trajectory representation: bspline (Levenberg-Marquardt) or mlp (paper F.1, AdamW)",
               Rule::OneOf({"bspline", "mlp"}))
           .Add("huber_px", &O::huber_px, "px",
                "Huber threshold on the reprojection error norm (paper F.4); with "
                "huber_median_factor "
                "> 0 its floor",
                Rule::Positive())
           .Add("huber_median_factor", &O::huber_median_factor, "",
                "> 0: Huber threshold = max(huber_px, this x median reprojection error of the "
                "initial fit); 0: huber_px (the paper's fixed threshold)",
                Rule::NonNegative())
           .Add("gate_median_factor", &O::gate_median_factor, "",
                "> 0: detections whose reprojection error under the initial two-stage fit exceeds "
                "max(huber_px, this x its median error) are left out of the fit; 0: none are",
                Rule::NonNegative())
           .Add("offset_weight", &O::offset_weight, "1/m^2",
                "lambda_beta: weight of the mean squared marker offset (paper F.4)",
                Rule::NonNegative())
           .Add("min_confidence", &O::min_confidence, "",
                "detections below this confidence are ignored (also by the two-stage init)",
                Rule::UnitInterval())
           .AddGroup("", &O::bspline, BSplineTrajectoryOptions::Fields(), "bspline: ")
           .Add("mlp_preset", &O::mlp_preset, "",
                "mlp: preset the mlp_ fields start from, default (CPU sizes) or paper (F.5 sizes); "
                "explicit mlp_ keys win",
                Rule::OneOf({"default", "paper"}))
           .AddGroup("mlp_", &O::mlp, MlpTrajectoryOptions::Fields(), "mlp: ")
           .Preset({"mlp_preset"}, [](O* o) { o->ApplyMlpPreset(); });
  return *f;
}

void EndToEndOptions::Check() const {
  Fields().Check(*this);
  bspline.Check();
  mlp.Check();
}

void EndToEndOptions::ApplyMlpPreset() {
  if (mlp_preset == "paper") {
    mlp = MlpTrajectoryOptions::PaperPreset();
  } else if (mlp_preset == "default") {
    mlp = MlpTrajectoryOptions();
  } else {
    HB_THROW(UnknownNameMessage("end_to_end mlp_preset", mlp_preset, {"default", "paper"}));
  }
}

TwoStageOptions EndToEndOptions::InitOptions() const {
  TwoStageOptions o;
  o.views.min_confidence = min_confidence;
  return o;
}

ReprojectionObjectiveOptions EndToEndOptions::Objective() const {
  ReprojectionObjectiveOptions o;
  o.huber_px = huber_px;
  o.offset_weight = offset_weight;
  o.min_confidence = min_confidence;
  return o;
}

ReprojectionObjectiveOptions EndToEndOptions::ObjectiveFor(const Observations2D& observations,
                                                           const Rig& rig, const KinematicModel& model,
                                                           const ModelFit& init) const {
  if (!(huber_median_factor > 0)) return Objective();
  return ObjectiveForInitErrors(ReprojectionErrorsPx(observations, rig, model, init, Objective()));
}

ReprojectionObjectiveOptions EndToEndOptions::ObjectiveForInitErrors(const std::vector<double>& init_errors_px) const {
  ReprojectionObjectiveOptions o = Objective();
  if (huber_median_factor > 0) o.huber_px = AdaptiveHuberPx(init_errors_px, huber_median_factor, huber_px);
  return o;
}

EndToEndMethod::EndToEndMethod(const EndToEndOptions& options) : options_(options) {
  options_.Check();
}

Reconstruction EndToEndMethod::Reconstruct(const MethodInput& input) const {
  const auto start = std::chrono::steady_clock::now();
  if (!input.observations || !input.rig || !input.model)
    HB_THROW("end_to_end: needs observations, a rig and a kinematic model");
  const Observations2D& observations = *input.observations;
  CheckTrajectoryFitInput(observations, *input.rig);
  // A trial too long for the fit's memory fails before the initialisation.
  if (options_.trajectory == "bspline")
    CheckBSplineProblemSize(observations, *input.model, options_.Objective(), options_.bspline);
  const TwoStageOptions two_stage = options_.InitOptions();
  // The run's two_stage task for this trial and detector computes the same
  // fit when its options are these: computed once (CachedTwoStageFit).
  const std::shared_ptr<const ModelFit> init_fit = CachedTwoStageFit(input, two_stage);
  const ModelFit& init = *init_fit;
  // The initial fit's reprojection errors scale both the Huber threshold and the gate.
  const bool need_init_errors = options_.huber_median_factor > 0 || options_.gate_median_factor > 0;
  const std::vector<double> init_errors =
      need_init_errors ? ReprojectionErrorsPx(observations, *input.rig, *input.model, init, options_.Objective())
                       : std::vector<double>();
  const ReprojectionObjectiveOptions objective = options_.ObjectiveForInitErrors(init_errors);
  std::string huber_note = StrCat("huber ", objective.huber_px, " px");
  if (options_.huber_median_factor > 0) {
    huber_note = StrCat(huber_note, " (max(", options_.huber_px, ", ", options_.huber_median_factor,
                        " x median initial error))");
  }
  // Detections the initial fit contradicts leave the objective.
  Observations2D gated;
  const Observations2D* fitted = &observations;
  if (options_.gate_median_factor > 0) {
    const double gate_px = AdaptiveHuberPx(init_errors, options_.gate_median_factor, options_.huber_px);
    int64_t used = 0, dropped = 0;
    gated = GateDetectionsByReprojection(observations, *input.rig, *input.model, init, options_.Objective(),
                                         gate_px, &used, &dropped);
    fitted = &gated;
    huber_note = StrCat(huber_note, "; gate ", gate_px, " px (max(", options_.huber_px, ", ",
                        options_.gate_median_factor, " x median initial error)): ", dropped, " of ", used,
                        " detections left out");
  }
  ModelFit fit;
  if (options_.trajectory == "bspline") {
    fit = FitBSplineTrajectory(*fitted, *input.rig, *input.model, init, objective, options_.bspline,
                               input.progress);
  } else {
    fit = FitMlpTrajectory(*fitted, *input.rig, *input.model, init, objective, options_.mlp, input.seed,
                           input.progress);
  }
  // The strength of the fitted parameters at the fitted poses, with the
  // markers seen by at least two cameras per frame (the init's gauge).
  ObservabilityOptions observability;
  // The marker noise of the two-stage fit (its RMS 3D residual).
  if (init.observability.marker_sigma_m > 0)
    observability.marker_sigma_m = init.observability.marker_sigma_m;
  observability.offset_sigma_m = two_stage.offset_sigma_m;
  fit.observability = AnalyzeObservability(
      *input.model, init.observability, fit.coordinates, fit.frame_status, fit.scales, fit.offsets,
      ObservedMarkersPerFrame(observations,
                              MarkerIndexForKeypoints(*input.model, observations.keypoints()),
                              input.model->num_markers(), options_.min_confidence),
      observability);
  fit.summary.message = StrCat("init two_stage (", init.summary.solves_not_converged, " of ",
                               init.summary.solves, " solves not converged); ", huber_note, "; ",
                               fit.summary.message);
  fit.summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return ModelFitToReconstruction(*input.model, observations.keypoints(), fit);
}

}  // namespace hb
