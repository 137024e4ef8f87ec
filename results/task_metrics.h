#pragma once

// A task's metrics (docs/metrics.md), computed from its reconstruction, the
// detections it was made from and, on synthetic data, the ground truth; the
// runner (experiments/runner.cc) appends them to the task's record. Each
// metric that cannot be computed is left out and explained in the notes
// (metric name: MetricCounts), never written as a plausible number.

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/data.h"
#include "results/detector_stats.h"
#include "results/hdf5_store.h"
#include "results/metrics.h"

namespace hb {

// The reconstruction's metrics: GC at the configured thresholds and its curve,
// the pixel-derived MPJPE, and with `truth` (nullable) the true MPJPE (hand,
// all, Procrustes-aligned hand), joint-angle RMSE (overall and per group) and
// scale error of model-based methods; the hand's temporal jitter.
void AppendTaskMetrics(const MetricsOptions& options, const Rig& rig, const KeypointSet& keypoints,
                       const Observations2D& observations, const Reconstruction& reconstruction,
                       const GroundTruth* truth, TaskRecord* record);

// Refits the task's method without one camera (the rig without it and the
// observations of the others, in rig order).
using RefitWithout = std::function<Reconstruction(const Rig& rig, const Observations2D& observations)>;

// Held-out-camera consistency: for each camera, `refit` without it and GC on
// it; heldout_gc_<d>px = the mean over the cameras where GC could be computed.
void AppendHeldOutMetrics(const MetricsOptions& options, const Rig& rig,
                          const Observations2D& observations, const RefitWithout& refit,
                          TaskRecord* record);

// The detector metrics of one (trial, detector), which every method's task
// shares (docs/metrics.md "Detector metrics").
struct DetectorMetricsEntry {
  std::vector<std::pair<std::string, double>> metrics;
  std::vector<std::string> notes;
};
// What those metrics depend on: the detections (`detections_id`) and the
// detector-metrics options.
std::string DetectorMetricsKey(const std::string& detections_id, const MetricsOptions& options);
// As `metrics.detector_metrics` says: against `truth` (nullable), or the
// leave-one-camera-out agreement through `triangulate` (at least 3 cameras),
// or none. What could not be computed is noted.
DetectorMetricsEntry ComputeDetectorMetricsEntry(const MetricsOptions& options, const Rig& rig,
                                                 const Observations2D& observations,
                                                 const GroundTruth* truth,
                                                 const TriangulateFn& triangulate);

}  // namespace hb
