#include "results/task_metrics.h"

#include "core/error.h"
#include "results/detector_metrics.h"

namespace hb {

namespace {

std::string MetricName(const std::string& prefix, double d_px) {
  return StrCat(prefix, "_", FormatDouble(d_px), "px");
}

// Joint angles and scales of a model-based method against the ground truth's.
void AppendModelMetrics(const Reconstruction& rec, const GroundTruth& truth, TaskRecord* record) {
  if (!rec.joint_names.empty()) {
    // Hinge coordinates only (by kind; JointAngleRmse): the free root's
    // position and rotation vector are poses, not joint angles.
    const JointAngleResult ja = JointAngleRmse(rec, truth);
    if (ja.status == MetricStatus::kOk) {
      record->metrics.emplace_back("joint_angle_rmse_deg", ja.rmse_deg);
      for (const JointGroupError& g : ja.groups)
        if (g.status == MetricStatus::kOk)
          record->metrics.emplace_back("joint_angle_rmse_" + g.name + "_deg", g.rmse_deg);
    }
    record->notes.push_back("joint_angle_rmse: " + ja.counts.ToString() + "; " + ja.selection);
  }
  if (!rec.scale_group_names.empty()) {
    const ScaleErrorResult se = ScaleError(rec, truth);
    if (se.status == MetricStatus::kOk)
      record->metrics.emplace_back("scale_error_pct", se.mean_abs_error_percent);
    record->notes.push_back("scale_error: " + se.counts.ToString());
  }
}

}  // namespace

void AppendTaskMetrics(const MetricsOptions& options, const Rig& rig, const KeypointSet& keypoints,
                       const Observations2D& obs, const Reconstruction& rec,
                       const GroundTruth* truth, TaskRecord* record) {
  const GeometricConsistencyResult gc = GeometricConsistency(rig, obs, rec, options.Gc());
  if (gc.status == MetricStatus::kOk) {
    for (size_t i = 0; i < gc.thresholds_px.size(); ++i)
      record->metrics.emplace_back(MetricName("gc", gc.thresholds_px[i]), gc.values[i]);
    record->gc_curve_thresholds_px = gc.curve_thresholds_px;
    record->gc_curve = gc.curve;
  }
  record->notes.push_back("gc: " + gc.counts.ToString());
  const PixelMpjpeResult pm = PixelDerivedMpjpe(rig, obs, rec, options.PixelMpjpe());
  if (pm.status == MetricStatus::kOk) record->metrics.emplace_back("pixel_mpjpe_mm", pm.median_mm);
  record->notes.push_back("pixel_mpjpe: " + pm.counts.ToString());
  if (truth) {
    const Points3D& points = truth->keypoints_in_world;
    const PositionErrorResult hand = Mpjpe(keypoints, rec, points, "hand");
    if (hand.status == MetricStatus::kOk)
      record->metrics.emplace_back("true_mpjpe_hand_mm", hand.mean_mm);
    record->notes.push_back("true_mpjpe_hand: " + hand.counts.ToString());
    const PositionErrorResult all = Mpjpe(keypoints, rec, points, "all");
    if (all.status == MetricStatus::kOk)
      record->metrics.emplace_back("true_mpjpe_all_mm", all.mean_mm);
    const PositionErrorResult pa = ProcrustesMpjpe(keypoints, rec, points, "hand");
    if (pa.status == MetricStatus::kOk)
      record->metrics.emplace_back("procrustes_mpjpe_hand_mm", pa.mean_mm);
    AppendModelMetrics(rec, *truth, record);
  }
  const JitterResult jitter =
      TemporalJitter(keypoints, rec.keypoints_in_world, obs.timestamps_s(), "hand");
  if (jitter.status == MetricStatus::kOk)
    record->metrics.emplace_back("jitter_rms_hand_m_s2", jitter.rms_acceleration_m_s2);
  record->notes.push_back("jitter_hand: " + jitter.counts.ToString());
}

void AppendHeldOutMetrics(const MetricsOptions& options, const Rig& rig, const Observations2D& obs,
                          const RefitWithout& refit, TaskRecord* record) {
  const size_t C = rig.size();
  std::vector<double> sums(options.gc_thresholds_px.size(), 0.0);
  int cameras = 0;
  for (size_t c = 0; c < C; ++c) {
    std::vector<int> keep;
    for (size_t k = 0; k < C; ++k)
      if (k != c) keep.push_back(static_cast<int>(k));
    const Reconstruction rec = refit(rig.Without(c), obs.SelectCameras(keep));
    const GeometricConsistencyResult gc =
        HeldOutCameraConsistency(rig, obs, rec, static_cast<int>(c), options.Gc());
    if (gc.status != MetricStatus::kOk) {
      record->notes.push_back(StrCat("held-out camera ", rig[c].name(), ": ", gc.counts.ToString()));
      continue;
    }
    ++cameras;
    for (size_t i = 0; i < sums.size(); ++i) sums[i] += gc.values[i];
  }
  if (cameras == 0) return;
  for (size_t i = 0; i < sums.size(); ++i)
    record->metrics.emplace_back(MetricName("heldout_gc", options.gc_thresholds_px[i]),
                                 sums[i] / cameras);
  record->notes.push_back(StrCat("held-out gc: mean over ", cameras, " of ", C, " cameras"));
}

std::string DetectorMetricsKey(const std::string& detections_id, const MetricsOptions& m) {
  std::vector<std::string> thresholds;
  for (double d : m.pck_thresholds_px) thresholds.push_back(FormatDouble(d));
  return StrCat(detections_id, "|", m.detector_metrics, "|", Join(thresholds, ","), "|",
                FormatDouble(m.pck_auc_max_px), "|", FormatDouble(m.detector_gross_px), "|",
                m.detector_confidence_bins);
}

DetectorMetricsEntry ComputeDetectorMetricsEntry(const MetricsOptions& m, const Rig& rig,
                                                 const Observations2D& obs,
                                                 const GroundTruth* truth,
                                                 const TriangulateFn& triangulate) {
  DetectorMetricsEntry out;
  if (m.detector_metrics == "off") return out;
  DetectorMetricsOptions o;
  o.pck_thresholds_px = m.pck_thresholds_px;
  o.auc_max_px = m.pck_auc_max_px;
  o.gross_px = m.detector_gross_px;
  o.confidence_bins = m.detector_confidence_bins;
  const bool against_truth =
      m.detector_metrics == "ground_truth" || (m.detector_metrics == "auto" && truth);
  DetectorMetricsInput input;
  if (against_truth) {
    if (!truth) {
      out.notes.push_back(
          "detector metrics: none (metrics.detector_metrics: ground_truth, and the trial has no "
          "ground truth)");
      return out;
    }
    input = GroundTruthMetricsInput(rig, obs, *truth);
  } else {
    if (rig.size() < 3) {
      out.notes.push_back(StrCat(
          "detector metrics: none (agreement needs at least 3 cameras, the rig has ", rig.size(),
          ")"));
      return out;
    }
    static const std::vector<uint8_t> kNoFlags;
    input = AgreementMetricsInput(rig, obs, triangulate, AgreementOptions{},
                                  truth ? truth->occluded : kNoFlags);
  }
  AppendDetectorMetrics(ComputeDetectorMetrics(input, obs.keypoints(), o), &out.metrics,
                        &out.notes);
  return out;
}

}  // namespace hb
