#pragma once

// The end-to-end objective of paper section F.4, shared by both trajectory
// representations of the `end_to_end` method (B-spline / Levenberg-Marquardt
// in methods/bspline_trajectory.h, MLP / AdamW in methods/mlp_trajectory.h) so that
// both minimise, and report, the same number (docs/methods/end_to_end.md):
//
//   L     = L_Pi + offset_weight * L_beta
//   L_Pi  = 1/(T*J*C) sum_{t,c,j} w_tcj g(||Pi_c(x_tj) - p_tcj||)          (px^2)
//   L_beta = 1/(3M) sum_{m,k} offset_mk^2                                   (m^2)
//
// g is the Huber function of the reprojection error norm (optax.huber_loss:
// e^2/2 for e <= delta, delta (e - delta/2) otherwise), w_tcj the detection's
// confidence, Pi_c camera c's projection (mrcal), x_tj = marker of keypoint j
// from the forward kinematics of the fit's row t with its scales and offsets.

#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/data.h"
#include "core/kinematics.h"
#include "methods/model_fit.h"

namespace hb {

struct ReprojectionObjectiveOptions {
  double huber_px =
      1;  // Huber threshold delta on the reprojection error norm, px (optax default, paper F.4)
  double offset_weight = 1e3;  // lambda_beta (paper F.4), per m^2
  double min_confidence = 0;   // detections with confidence below this are ignored

  // huber_px > 0, offset_weight >= 0, 0 <= min_confidence <= 1; throws
  // hb::Error naming the field, the value and the rule.
  void Check() const;
};

struct ReprojectionObjectiveValue {
  double reprojection = 0;  // L_Pi
  double offsets = 0;       // L_beta, m^2
  double total = 0;         // L_Pi + offset_weight * L_beta
  int64_t num_detections =
      0;  // (t, c, j) terms with confidence >= min_confidence and a model marker
};

// The Huber function g(e) of an error norm e >= 0 with threshold delta > 0:
// e^2/2 for e <= delta, delta (e - delta/2) otherwise.
inline double HuberPx(double e, double delta) {
  return e <= delta ? 0.5 * e * e : delta * (e - 0.5 * delta);
}

// Whether detection (t, c, j) takes part in the objective: not missing (finite
// pixel, confidence > 0) and confidence >= options.min_confidence -- the rule
// of every method's min_confidence (docs/options.md). (A keypoint without a
// model marker never does; callers check that separately.)
inline bool UsesDetection(const Detection2D& d, const ReprojectionObjectiveOptions& options) {
  return !d.IsMissing() && d.confidence >= options.min_confidence;
}

// L_Pi = 1/(T*J*C) sum_{t,c,j} w_tcj g(||Pi_c(x_tj) - p_tcj||), g(e) = e^2/2 for e <= delta,
// delta*(e - delta/2) otherwise (px^2); J counts keypoints that have a model marker; x_tj = forward
// kinematics of fit row t. L_beta = 1/(3M) sum of squared offset components (m^2). Frames with
// status kFailed are skipped.
//
// Details:
// - T is the number of frames of the observations (= rows of the fit), C the
//   number of cameras, whatever the frame statuses; the normalisation is a
//   constant of the data, so skipped frames lower the sum, not the divisor.
// - Missing detections (NaN pixel or confidence 0) and those with confidence
//   below min_confidence are left out (UsesDetection).
// - A marker that is not in front of a camera (z <= 0 in the camera frame),
//   or whose projection is not finite, contributes 0 for that camera's
//   detection (it is still counted in num_detections). The B-spline solver
//   gives such a term a zero residual and zero Jacobian, the same value.
//   With the subject in front of every camera this never happens.
// Throws hb::Error when the fit's sizes do not match the observations (rows
// = frames), the rig (cameras) or the model (coordinates, scales, offsets),
// when a non-failed row, a scale or an offset is not finite, or when
// huber_px <= 0 or offset_weight < 0.
ReprojectionObjectiveValue EvaluateReprojectionObjective(const Observations2D&, const Rig&,
                                                         const KinematicModel&, const ModelFit& fit,
                                                         const ReprojectionObjectiveOptions&);

// The reprojection error norms (px) of the detections that take part in the
// objective (UsesDetection, a model marker, projecting in front of the camera),
// in (frame, camera, keypoint) order; frames with status kFailed are skipped.
// Same checks and errors as EvaluateReprojectionObjective.
std::vector<double> ReprojectionErrorsPx(const Observations2D&, const Rig&, const KinematicModel&,
                                         const ModelFit& fit, const ReprojectionObjectiveOptions&);

// A Huber threshold scaled to the data (Huber's M-estimation with a robust
// scale): max(floor_px, median_factor x median(errors_px)), px. For 2D
// Gaussian errors the median norm is 1.18 sigma, so a factor of 3 puts the
// threshold at ~3.5 sigma: inliers get the squared loss, only the tail (outliers,
// swaps) the linear one. Returns floor_px for no errors; throws hb::Error when
// median_factor or floor_px is not > 0.
double AdaptiveHuberPx(std::vector<double> errors_px, double median_factor, double floor_px);

// The observations with every detection whose reprojection error under
// `fit` exceeds gate_px set missing (confidence 0): the detections a robust
// initial fit contradicts (a swapped finger, a confident gross error) leave
// the objective instead of pulling on it through the Huber loss's linear
// tail. Detections the objective does not use (UsesDetection, no marker,
// behind the camera, failed frames) are kept as they are. `num_used`,
// `num_dropped` (nullable) receive the detections evaluated and those set
// missing. Same checks as EvaluateReprojectionObjective; throws hb::Error
// when gate_px is not > 0.
Observations2D GateDetectionsByReprojection(const Observations2D& observations, const Rig& rig,
                                            const KinematicModel& model, const ModelFit& fit,
                                            const ReprojectionObjectiveOptions& options,
                                            double gate_px, int64_t* num_used,
                                            int64_t* num_dropped);

}  // namespace hb
