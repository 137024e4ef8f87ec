#pragma once

// Which coordinates and scale groups of a kinematic model the available
// keypoints determine (docs/methods/observability.md).
//
// A model-based fit (`two_stage`, `end_to_end`) sees the model only through
// the markers that have data. A coordinate that moves none of them (the
// shoulder with hand-only keypoints), or whose motion of them the earlier
// coordinates of the model already produce (the shoulder, elbow and wrist
// with hand-only keypoints: their motion of the hand is a rigid motion that
// the free root reproduces), is not determined by the data; neither is a
// scale group whose effect the coordinates absorb (the arm lengths with
// hand-only keypoints). Such parameters are "unobserved": the methods hold
// them at their neutral value (scales at 1) and store them as such, and
// joint-angle metrics and figures leave them out.
//
// The decision is numerical, from the Jacobian of the observed markers:
// 1. Gauge (UnobservedParameters). At a few generic poses inside the joint
//    limits (fixed, not random: the same result every run), the columns of
//    d markers / d (coordinates, scales), rows of the observed markers only,
//    are taken in model order (root first, then along each chain, then the
//    scale groups); a column is kept when its part outside the span of the
//    columns kept before it is at least `rank_tolerance` of its norm at some
//    pose. The order makes the choice of gauge explicit: between the root and
//    a more distal coordinate that produce the same motion, the root is kept.
//    Generic poses avoid the coincidences of the neutral pose (the shoulder's
//    elevation plane and axial rotation share an axis at zero elevation).
// 2. Strength (AnalyzeObservability). The Fisher information of the whole
//    trial under the methods' own model -- per-frame coordinates, and shared
//    by every frame the kept scale groups and the marker offsets (with their
//    Gaussian prior offset_sigma_m), marker noise sigma -- is inverted by
//    block elimination: per frame A_t = J_q^T J_q / sigma^2, the shared
//    parameters' S = prior + sum_t (B_t - C_t^T A_t^-1 C_t), and each frame's
//    coordinate covariance A_t^-1 + A_t^-1 C_t S^-1 C_t^T A_t^-1. A
//    coordinate's posterior standard deviation is the square root of its
//    diagonal entry, its variance inflation factor VIF = that variance x
//    A_t,cc (how much the other coordinates and the offsets inflate it;
//    1 = independent); medians over the analysed frames are reported. The
//    scale groups get the same from S^-1. An angular coordinate whose std
//    exceeds `weak_std_deg` is "weak": fitted, but not to the accuracy a
//    joint angle needs (typically because it trades against other
//    parameters: a constant thumb MCP flexion against the thumb markers'
//    offsets when the thumb does not move). Translations and scales are
//    never weak (no accepted threshold); their std is reported.

#include <string>
#include <vector>

#include "core/data.h"
#include "core/kinematics.h"
#include "core/options.h"

namespace hb {

struct ObservabilityOptions {
  // Relative residual below which a Jacobian column is taken to lie in the
  // span of the earlier ones (exact rigid-motion equivalences give ~1e-15;
  // genuinely constraining columns give > 1e-3).
  double rank_tolerance = 1e-6;
  // Posterior std above which an angular coordinate is weak, degrees. 5
  // degrees: the error above which joint-angle measurements "should raise
  // concern" in the systematic review of 3D gait kinematics by McGinley et
  // al. (Gait Posture 2009; 2-5 degrees "reasonable").
  double weak_std_deg = 5;
  // 3D error of an observed marker, metres (the methods pass the RMS
  // residual of their fit; scales every std).
  double marker_sigma_m = 0.005;
  // Prior standard deviation of each marker-offset component, metres: the
  // offsets are shared by every frame and can imitate a constant error of
  // the distal coordinates, which is only as bounded as this prior.
  double offset_sigma_m = 0.01;
  // Frames analysed for the strength (evenly spaced over the fitted ones).
  int max_frames = 60;
  // The model is linearised at the fitted poses averaged over this many
  // frames (15 = 0.5 s at 30 fps: keeps voluntary movement, removes the
  // frame-to-frame jitter of detector noise and 8-12 Hz tremor, which would
  // otherwise count as motion and make a still joint look determined).
  int smoothing_frames = 15;

  void Check() const { Fields().Check(*this); }
  static const OptionFields<ObservabilityOptions>& Fields();
};

// Per-parameter result, coordinates [Q] then scale groups [G].
struct Observability {
  std::vector<Determinacy> coordinates;
  std::vector<double> coordinate_std;  // SI (rad, m); NaN for unobserved
  std::vector<double> coordinate_vif;  // NaN for unobserved
  std::vector<Determinacy> scales;
  std::vector<double> scale_std;
  std::vector<double> scale_vif;
  double marker_sigma_m = 0;  // the marker noise the std were computed with

  std::vector<int> UnobservedCoordinates() const;
  std::vector<int> UnobservedScales() const;
};

// Markers with data: marker m is observed when a keypoint mapped to it is
// detected (confidence >= min_confidence, not missing) by at least
// `min_cameras` cameras in at least one frame. `marker_of` from
// MarkerIndexForKeypoints. [M].
std::vector<bool> ObservedMarkers(const Observations2D& observations,
                                  const std::vector<int>& marker_of, int num_markers,
                                  double min_confidence, int min_cameras = 2);
// The same per frame: [T][M], row-major.
std::vector<bool> ObservedMarkersPerFrame(const Observations2D& observations,
                                          const std::vector<int>& marker_of, int num_markers,
                                          double min_confidence, int min_cameras = 2);

// Step 1: the parameters the observed markers cannot determine (determinacy
// kUnobserved, the rest kDetermined; std and VIF left NaN). Throws hb::Error
// when `observed` has the wrong size.
Observability UnobservedParameters(const KinematicModel& model, const std::vector<bool>& observed,
                                   const ObservabilityOptions& options);

// Step 2: the strength of the parameters that `gauge` keeps, at the poses of
// `coordinates` [T x Q] on the frames with status kValid, with the markers
// seen per frame `observed_per_frame` [T][M]. Returns `gauge` with std, VIF
// and kWeak filled in. Frames whose information is singular are skipped; a
// parameter with no analysable frame keeps kDetermined with NaN std.
Observability AnalyzeObservability(
    const KinematicModel& model, const Observability& gauge,
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& coordinates,
    const std::vector<PointStatus>& frame_status, const Eigen::VectorXd& scales,
    const MarkerPoints& offsets, const std::vector<bool>& observed_per_frame,
    const ObservabilityOptions& options);

}  // namespace hb
