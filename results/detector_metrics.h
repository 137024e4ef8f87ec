#pragma once

// Detector-level 2D metrics of one (trial, detector) as task metrics, and the
// data of the report's detector leaderboard (docs/metrics.md "Detector
// metrics"; docs/reports.md "Detector leaderboard").
//
// From the per-detection errors of results/detector_stats.h against one
// reference, either the projected ground truth (synthetic data) or the
// leave-one-camera-out agreement with the other cameras (real data):
//   EPE (end-point error) mean and median over the detected keypoints, px;
//   PCK@d: the share of the keypoints with a reference whose detection lies
//          within d px (e < d), a missing detection counted as a failure;
//   AUC:   the area under PCK(d) over 0 <= d <= D, divided by D, integrated
//          exactly (PCK is a step function of d; no grid);
//   the detected share (detection rate), per keypoint group (hand, arm,
//   fingertips) and per visibility (visible, occluded: synthetic trials);
//   confidence calibration: error median and 90th percentile per
//   equal-count confidence bin, Spearman's rho and the AUROC of confidence
//   for "error > gross_px" (ConfidenceErrorStatistics).
// Names: "det_" + quantity (ground truth) or "det_agree_" + quantity
// (agreement), so that the two references are never mixed.
//
// Units: px for errors and thresholds; shares and AUC in [0, 1]. A metric
// that is not defined (no keypoint with a reference, no detection) is absent,
// never NaN, and the notes say why.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "core/data.h"
#include "core/keypoint_set.h"
#include "results/detector_stats.h"
#include "results/hdf5_store.h"  // TaskRecord
#include "results/plot.h"
#include "results/report.h"  // CurveBand

namespace hb {

// What a detection is compared with.
enum class DetectorReference : uint8_t {
  kGroundTruth = 0,  // the projection of the true point (GroundTruthErrors)
  kAgreement = 1,    // the reprojection of the other cameras' triangulation (AgreementErrors)
};
// "ground_truth", "agreement".
const char* DetectorReferenceName(DetectorReference reference);
// The metric name prefix: "det_" (ground truth) or "det_agree_" (agreement).
const char* DetectorMetricPrefix(DetectorReference reference);

struct DetectorMetricsOptions {
  // d of the reported PCK@d, px; finite, > 0, strictly increasing.
  std::vector<double> pck_thresholds_px = {2, 5, 10};
  // D: the AUC integrates PCK(d) over 0 <= d <= D, px; finite, > 0.
  double auc_max_px = 30;
  // "Gross" error for the AUROC of confidence, px; finite, > 0.
  double gross_px = 10;
  // Equal-count confidence bins of the calibration metrics (bin 1 = the least
  // confident detections); >= 1.
  int confidence_bins = 5;
  // Throws "DetectorMetricsOptions::field = value. Violated constraint: ...".
  void Check() const;
};

// The per-detection inputs, [T][C][J] row-major (DetectionErrors::Index).
struct DetectorMetricsInput {
  DetectorReference reference = DetectorReference::kGroundTruth;
  int num_frames = 0;
  int num_cameras = 0;
  int num_keypoints = 0;
  // 1 where the reference pixel exists and lies on camera c's imager
  // (Camera::InImage): only these keypoints are candidates of every metric.
  std::vector<uint8_t> has_reference;
  // Distance detection - reference, px; NaN where there is no reference or no
  // detection (Detection2D::IsMissing).
  std::vector<double> error_px;
  // The detections' confidences, 0 where missing (Confidences()).
  std::vector<double> confidence;
  // Empty, or 1 where the keypoint is hidden in camera c (GroundTruth::occluded).
  std::vector<uint8_t> occluded;
  size_t size() const { return static_cast<size_t>(num_frames) * num_cameras * num_keypoints; }
};

// Against the projected ground truth (GroundTruthErrors); occlusion flags from
// `truth.occluded` when it has T x C x J entries (empty: no visibility split).
// Throws hb::Error when the sizes disagree (a non-empty `occluded` of another
// size included).
DetectorMetricsInput GroundTruthMetricsInput(const Rig& rig, const Observations2D& observations,
                                             const GroundTruth& truth);
// Against the leave-one-camera-out agreement (AgreementErrors with its
// reference pixels; `triangulate` as there). `occluded` may be empty. Throws
// hb::Error as AgreementErrors does (e.g. fewer than 3 cameras).
DetectorMetricsInput AgreementMetricsInput(const Rig& rig, const Observations2D& observations,
                                           const TriangulateFn& triangulate,
                                           const AgreementOptions& options = {},
                                           const std::vector<uint8_t>& occluded = {});

// A named subset of keypoint indices.
struct KeypointGroup {
  std::string name;
  std::vector<int> indices;  // increasing
};
// The groups the detector metrics report, each only when non-empty:
//   hand        KeypointSet::hand_indices() (all keypoints when the set declares none);
//   arm         the other keypoints (arm_hand_28: its 7 arm markers; a
//               whole-body set: body, face and feet);
//   fingertips  hand keypoints named "*_tip" (thumb_tip, index_tip, ...), or
//               whose hand_21 name is (KeypointSet::HandAliases of the
//               whole-body built-ins: right_thumb4 -> thumb_tip).
std::vector<KeypointGroup> DetectorKeypointGroups(const KeypointSet& keypoints);

// The metrics of one selection of detections.
struct DetectionSummary {
  int64_t candidates = 0;      // detections in the selection
  int64_t with_reference = 0;  // of those, with a reference (the PCK denominator)
  int64_t detected = 0;        // of those, not missing (the EPE samples)
  // Present (has_pck) iff with_reference > 0:
  bool has_pck = false;
  double detected_share = 0;  // detected / with_reference
  std::vector<double> pck;    // per threshold: #(detected, e < d) / with_reference
  double auc = 0;             // (1 / with_reference) sum over detected of max(0, 1 - e / D)
  // Present (has_epe) iff detected > 0:
  bool has_epe = false;
  double epe_mean_px = 0;
  double epe_median_px = 0;  // QuantileOfSorted(0.5)
  // "142 keypoints with a reference of 168, 130 detected" (for the notes).
  std::string CountsText() const;
};

struct DetectorMetricsResult {
  DetectorReference reference = DetectorReference::kGroundTruth;
  DetectorMetricsOptions options;
  DetectionSummary all;
  // "hand", "arm", "fingertips" (DetectorKeypointGroups), then "visible" and
  // "occluded" when the input has occlusion flags.
  std::vector<std::pair<std::string, DetectionSummary>> groups;
  // Over every detected keypoint with a reference: (confidence, error) with
  // gross_threshold = gross_px and num_rank_bins = confidence_bins.
  ConfidenceErrorStats calibration;
};

// The metrics of `input` (keypoint groups of `keypoints`). Throws hb::Error for
// bad options, inconsistent input sizes or a keypoint set of another size.
DetectorMetricsResult ComputeDetectorMetrics(const DetectorMetricsInput& input,
                                             const KeypointSet& keypoints,
                                             const DetectorMetricsOptions& options = {});

// PCK(d) of one selection at any d (the same rule as DetectionSummary::pck),
// for curves: `sorted_errors_px` the detected errors, sorted; `with_reference`
// the denominator. NaN when with_reference == 0.
double PckAt(const std::vector<double>& sorted_errors_px, int64_t with_reference, double d_px);

// The task-record entries of a result, by DetectorMetricPrefix (p):
//   p + "epe_px", p + "epe_median_px", p + "pck_<d>px" (per threshold),
//   p + "auc_<D>px", p + "detected_share";
//   per group g the same with "_<g>" before the unit: p + "epe_hand_px",
//   p + "epe_median_hand_px", p + "pck_hand_5px", p + "auc_hand_30px",
//   p + "detected_share_hand";
//   calibration: p + "auroc_gross_<g>px", p + "conf_spearman",
//   p + "epe_median_confbin<k>_px", p + "epe_p90_confbin<k>_px" (k = 1..bins,
//   1 = least confident).
// Each value only when defined; `notes` receives one line per selection with
// its counts and what was left out and why.
void AppendDetectorMetrics(const DetectorMetricsResult& result,
                           std::vector<std::pair<std::string, double>>* metrics,
                           std::vector<std::string>* notes);

// ---------------------------------------------------------------------------
// The detector leaderboard (handbench report)
// ---------------------------------------------------------------------------

// One detector's row: a metric's mean over trials with a t CI across trials.
struct LeaderboardValue {
  double mean = 0;
  double lower = 0;  // NaN with fewer than 2 trials
  double upper = 0;
  int n = 0;  // trials with the metric
};

struct LeaderboardEntry {
  std::string detector;     // the records' detector label
  LeaderboardValue epe_px;  // prefix + "epe_px"
  LeaderboardValue pck;     // prefix + "pck_<rank_threshold>px"
  // PCK at every threshold the records share (x = thresholds_px of the
  // leaderboard), mean and band across trials.
  CurveBand pck_curve;
  std::vector<std::string> trials;   // trial ids with metrics, record order
  std::vector<double> trial_epe_px;  // their EPE, same order (drawn when n < kMinGroupsForBand)
};

struct DetectorLeaderboard {
  DetectorReference reference = DetectorReference::kGroundTruth;
  std::string prefix;                 // "det_" or "det_agree_"
  double rank_threshold_px = 5;       // the PCK of the ranking
  std::vector<double> thresholds_px;  // PCK thresholds every detector has, increasing
  // Ranked: highest PCK@rank_threshold first; ties by lower EPE, then label.
  std::vector<LeaderboardEntry> entries;
  std::vector<std::string> notes;  // detectors or trials left out and why
};

// The leaderboard of the records' detector metrics under `reference`: one
// value per (trial, detector), from the first ok record of that pair (every
// method of a trial x detector carries the same detector metrics), then per
// detector the mean and 95% t interval across its trials. A detector without
// prefix + "pck_<rank_threshold>px" or prefix + "epe_px" in any record is
// left out (and noted, when some other detector has them). `entries` is
// empty (and `notes` too) when no record has them.
DetectorLeaderboard BuildDetectorLeaderboard(const std::vector<TaskRecord>& records,
                                             DetectorReference reference,
                                             double rank_threshold_px = 5,
                                             double confidence_level = 0.95);

// Two panels: PCK against the threshold per detector (mean, from PCK(0) = 0,
// with a band when a detector has >= kMinGroupsForBand trials), and the
// ranked EPE (mean and CI as a vertical bar per rank; with fewer trials the
// trials' own values as small dots). Throws hb::Error for an empty leaderboard.
Figure DetectorLeaderboardFigure(const DetectorLeaderboard& leaderboard);

}  // namespace hb
