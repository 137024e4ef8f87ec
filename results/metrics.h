#pragma once

// Metrics of a reconstruction (paper section G; docs/architecture.md s.9), as library
// functions on core types that return a record (after evo's ape()): the
// value(s), a status, and how many points were used and how many were
// excluded, and why. docs/metrics.md gives every formula, option and choice.
//
// Without ground truth (paper G):
//   GeometricConsistency      q(d, lambda) and its curve (G.1), GC_5, GC_10
//   HeldOutCameraConsistency  GC on a camera the reconstruction was fitted without
//   PixelDerivedMpjpe         the paper's pixel -> angle -> mm MPJPE (G.2)
// With ground truth (synthetic data; ground truth is passed explicitly):
//   Mpjpe, ProcrustesMpjpe    3D position error, raw and per-frame similarity aligned
//   JointAngleRmse            per joint group, degrees
//   ScaleError                per scale group, percent
//   TemporalJitter            mean squared acceleration, (m/s^2)^2
//
// Units: inputs SI (metres, seconds, radians); outputs carry their unit in the
// field name (error_mm, rmse_deg). A value is NaN only when its record's
// status is kNoUsablePoints (and the counts then say why).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/data.h"
#include "core/keypoint_set.h"
#include "core/options.h"

namespace hb {

// Whether a metric could be computed.
enum class MetricStatus : uint8_t {
  kOk = 0,
  kNoUsablePoints = 1,  // every candidate was excluded; values are NaN, counts say why
};
const char* MetricStatusName(MetricStatus status);

// Why a candidate point (a detection, a reconstructed point, a joint angle, a
// frame triple) did not count normally.
enum class PointReason : uint8_t {
  kMissingDetection = 0,       // detection NaN or confidence 0 (Detection2D::IsMissing)
  kLowConfidence = 1,          // confidence not above lambda (or below it, with >=)
  kMissingReconstruction = 2,  // estimate NaN, status neither valid nor interpolated,
                               // or a joint/scale the reconstruction does not have
  kBehindCamera = 3,           // reconstructed point not in front of the camera (z <= 0)
  kProjectionFailed = 4,       // the lens model returned a non-finite pixel
  kNoGroundTruth = 5,          // ground truth NaN or absent for this point/joint/scale
  kDegenerate = 6,             // too few points to align a frame (Procrustes needs 3
                               // non-collinear ones)
  kUnobserved = 7,             // a coordinate or scale group the method marks unobserved
                               // (its keypoints do not determine it; methods/observability.h)
};
constexpr int kNumPointReasons = 8;
// "missing_detection", "low_confidence", ... (snake_case, for HDF5 and tables).
const char* PointReasonName(PointReason reason);

// How many candidates a metric considered, used and excluded. Invariant:
// considered == used + ExcludedTotal(). `failed` counts, among the used ones,
// those that entered the metric as failures for a reason (GC counts a missing
// or behind-camera reconstruction of a confident detection as "not within d").
struct PointCounts {
  int64_t considered = 0;
  int64_t used = 0;
  std::array<int64_t, kNumPointReasons> excluded{};  // not in the metric, per reason
  std::array<int64_t, kNumPointReasons> failed{};    // in the metric as failures, per reason

  int64_t Excluded(PointReason r) const { return excluded[static_cast<int>(r)]; }
  int64_t Failed(PointReason r) const { return failed[static_cast<int>(r)]; }
  int64_t ExcludedTotal() const;
  int64_t FailedTotal() const;
  // One candidate counted normally / excluded / used as a failure.
  void AddUsed() { ++considered, ++used; }
  void AddExcluded(PointReason r) { ++considered, ++excluded[static_cast<int>(r)]; }
  void AddFailed(PointReason r) { AddUsed(), ++failed[static_cast<int>(r)]; }
  void Merge(const PointCounts& other);
  // "used 120 of 168; excluded: low_confidence 40, missing_detection 8; failed: ..."
  std::string ToString() const;
};

// Which keypoints a metric uses: "hand" (KeypointSet::hand_indices(), the
// paper's 21 hand points; all points when the set declares no hand), "all",
// or the explicit `names` when non-empty (then `subset` is ignored). Throws
// hb::Error for an unknown subset or name, listing the known ones.
std::vector<int> ResolveKeypoints(const KeypointSet& keypoints, const std::string& subset,
                                  const std::vector<std::string>& names);

// The keypoints a 2D metric evaluates: one group of fields, shared (through
// OptionFields::AddGroup, same YAML keys) by GeometricConsistencyOptions,
// PixelMpjpeOptions and the experiment's MetricsOptions, which hands it on.
struct MetricKeypointOptions {
  // "hand" (default, the paper's 21 hand points) or "all"; keypoint_names
  // overrides when non-empty. See ResolveKeypoints.
  std::string keypoint_subset = "hand";
  std::vector<std::string> keypoint_names;
  void Check() const { Fields().Check(*this); }
  static const OptionFields<MetricKeypointOptions>& Fields();
};

// ---------------------------------------------------------------------------
// Geometric consistency (paper G.1)
// ---------------------------------------------------------------------------

// q(d, lambda) = sum (delta < d)(w > lambda) / sum (w > lambda), with
// delta = ||Pi_c x_tj - y_tjc|| in pixels, over frames, cameras and keypoints.
struct GeometricConsistencyOptions {
  // lambda: detections with confidence above it count (the paper's 0.5).
  double confidence_threshold = 0.5;
  // false: w > lambda (paper's formula); true: w >= lambda (authors' code).
  bool confidence_inclusive = false;
  // false: delta < d (paper's formula and authors' code); true: delta <= d.
  bool distance_inclusive = false;
  // d values whose q(d, lambda) is reported in GeometricConsistencyResult::values, px.
  std::vector<double> thresholds_px = {5, 10};
  // The curve: d = k * curve_step_px for k = 0, 1, ... while d <= curve_max_px.
  double curve_max_px = 30;
  double curve_step_px = 1;
  // false: q(d) at d exactly; true: at the curve grid point nearest d
  // (k = round(d / step)), as the authors' code reads GC_10 off its grid.
  bool read_on_grid = false;
  MetricKeypointOptions keypoints;  // keypoint_subset, keypoint_names
  // Cameras to evaluate (indices into the rig); empty = all.
  std::vector<int> camera_indices;

  // The authors' released code (MultiCameraTracking, fit_quality.py): curve on
  // linspace(0, 200, 200), i.e. a 200/199 = 1.005 px grid, w >= lambda,
  // delta < d, GC_d read on the grid (GC_10 at d = 10.05 px).
  static GeometricConsistencyOptions AuthorsCode();
  // Throws "GeometricConsistencyOptions::field = value. Violated constraint: ...".
  void Check() const { Fields().Check(*this); }
  static const OptionFields<GeometricConsistencyOptions>& Fields();
};

// GC restricted to one camera (part of GeometricConsistencyResult).
struct CameraConsistency {
  int camera = -1;  // index into the rig
  MetricStatus status = MetricStatus::kNoUsablePoints;
  PointCounts counts;
  std::vector<double> values;  // q at GeometricConsistencyResult::effective_thresholds_px
};

struct GeometricConsistencyResult {
  MetricStatus status = MetricStatus::kNoUsablePoints;
  PointCounts counts;  // candidates = frames x evaluated cameras x keypoints
  // The requested thresholds, where they were read (== requested unless
  // read_on_grid), and q(d, lambda) there. NaN values only with kNoUsablePoints.
  std::vector<double> thresholds_px;
  std::vector<double> effective_thresholds_px;
  std::vector<double> values;
  // The paper's GC_5 = q(5, lambda) and GC_10 = q(10, lambda) (read on the grid
  // under read_on_grid), whatever thresholds_px holds.
  double gc5 = 0;
  double gc10 = 0;
  // The GC curve: q(d, lambda) at curve_thresholds_px (Fig. 5).
  std::vector<double> curve_thresholds_px;
  std::vector<double> curve;
  // Per evaluated camera, same thresholds.
  std::vector<CameraConsistency> per_camera;
  // The q(d, lambda) of the used points at any d (same comparison rule).
  double At(double d_px) const;

  // Sorted pixel errors of the used points (+inf for failures); At() reads them.
  std::vector<double> sorted_errors_px;
  bool distance_inclusive = false;
};

// GC of `points_in_world` ([T][J], world, metres) reprojected through `rig`
// against `observations` ([T][C][J]). `point_status` ([T][J]) may be empty
// (then finiteness decides); otherwise a point counts as reconstructed when it
// is finite and its status is kValid or kInterpolated. A confident detection
// whose point is missing, behind the camera or unprojectable counts as a
// failure (in the denominator, not within d) and is reported in counts.failed.
// Throws hb::Error on mismatched sizes, bad options or camera indices.
GeometricConsistencyResult GeometricConsistency(const Rig& rig,
                                                const Observations2D& observations,
                                                const Points3D& points_in_world,
                                                const std::vector<PointStatus>& point_status,
                                                const GeometricConsistencyOptions& options = {});
// Same for a method's output.
GeometricConsistencyResult GeometricConsistency(const Rig& rig,
                                                const Observations2D& observations,
                                                const Reconstruction& reconstruction,
                                                const GeometricConsistencyOptions& options = {});

// Held-out-camera consistency: `fitted_without_camera` was reconstructed from
// every camera but `held_out_camera` (rig.Without(c), observations with that
// camera removed); this is GC on camera c alone, against its observations.
// `rig` and `observations` are the full ones (all cameras, c included).
// options.camera_indices is ignored. Throws hb::Error when c is out of range.
GeometricConsistencyResult HeldOutCameraConsistency(
    const Rig& rig, const Observations2D& observations,
    const Reconstruction& fitted_without_camera, int held_out_camera,
    const GeometricConsistencyOptions& options = {});

// ---------------------------------------------------------------------------
// The paper's pixel-derived MPJPE (G.2)
// ---------------------------------------------------------------------------

struct PixelMpjpeOptions {
  // Detections used: the paper does not say; by default the same filter as GC
  // (confidence > 0.5). 0 with confidence_inclusive = false uses every
  // non-missing detection.
  double confidence_threshold = 0.5;
  bool confidence_inclusive = false;
  // Angle of a pixel error: "paper": dtheta = delta * (fov / resolution) per
  // axis (fov from Camera::FieldOfView, 2 atan(W / 2 f)); "focal_length":
  // dtheta = atan(delta / f) per axis, the angle at the principal point.
  std::string angle_model = "paper";
  MetricKeypointOptions keypoints;  // keypoint_subset, keypoint_names
  std::vector<int> camera_indices;  // empty = all
  void Check() const { Fields().Check(*this); }
  static const OptionFields<PixelMpjpeOptions>& Fields();
};

struct CameraMpjpe {
  int camera = -1;
  MetricStatus status = MetricStatus::kNoUsablePoints;
  PointCounts counts;
  double mpjpe_mm = 0;  // mean over (t, j) of ||D tan(dtheta_xy)||; NaN iff no points
};

struct PixelMpjpeResult {
  MetricStatus status = MetricStatus::kNoUsablePoints;
  PointCounts counts;       // over all evaluated cameras
  double median_mm = 0;     // median over cameras with points (mean of the middle two if even)
  double mean_mm = 0;       // mean over those cameras (for reference)
  int cameras_used = 0;     // cameras with at least one point
  std::vector<CameraMpjpe> per_camera;
};

// MPJPE_c = 1 / (J T) sum ||D_j tan(dtheta^{x,y}_{t,j,c})|| per camera, D_j the
// distance from camera c's centre to the reconstructed point, then the median
// over cameras, in mm. Missing, behind-camera and unprojectable points are
// excluded (and counted): this metric cannot score a point it cannot measure;
// GC is the one that counts them as failures. Throws hb::Error on mismatched
// sizes, bad options, or a camera whose lens model has no focal length.
PixelMpjpeResult PixelDerivedMpjpe(const Rig& rig, const Observations2D& observations,
                                   const Reconstruction& reconstruction,
                                   const PixelMpjpeOptions& options = {});

// ---------------------------------------------------------------------------
// With ground truth
// ---------------------------------------------------------------------------

// 3D keypoint error against ground truth.
struct PositionErrorResult {
  MetricStatus status = MetricStatus::kNoUsablePoints;
  PointCounts counts;            // candidates = frames x selected keypoints
  double mean_mm = 0;            // MPJPE: mean Euclidean distance over used points
  double median_mm = 0;
  double rmse_mm = 0;
  std::vector<double> per_keypoint_mm;  // mean per selected keypoint (NaN where it had none)
  std::vector<int> keypoint_indices;    // the selected keypoints, in order
  // ProcrustesMpjpe only: mean scale of the per-frame alignments (1 = no scale
  // difference) and the number of frames aligned.
  double mean_alignment_scale = 1;
  int frames_aligned = 0;
};

// MPJPE of `reconstruction` against `ground_truth` ([T][J], world, metres), on
// the keypoints selected by subset/names (see ResolveKeypoints). Points whose
// estimate is missing or whose ground truth is NaN are excluded and counted.
PositionErrorResult Mpjpe(const KeypointSet& keypoints, const Reconstruction& reconstruction,
                          const Points3D& ground_truth, const std::string& subset = "hand",
                          const std::vector<std::string>& names = {});

// Procrustes-aligned MPJPE: per frame, the similarity transform (rotation,
// translation, isotropic scale; Umeyama 1991, Eigen::umeyama) that best maps
// the frame's usable estimated points onto ground truth, then MPJPE. A frame
// with fewer than 3 usable points, or collinear ones, is excluded (kDegenerate).
PositionErrorResult ProcrustesMpjpe(const KeypointSet& keypoints,
                                    const Reconstruction& reconstruction,
                                    const Points3D& ground_truth,
                                    const std::string& subset = "hand",
                                    const std::vector<std::string>& names = {});

// A named group of joint coordinates for joint-angle errors.
struct JointGroup {
  std::string name;
  std::vector<std::string> prefixes;  // a joint belongs if its name starts with one
  std::vector<std::string> joints;    // ... or is listed here exactly
};

struct JointGroupError {
  std::string name;
  MetricStatus status = MetricStatus::kNoUsablePoints;
  PointCounts counts;   // candidates = frames x ground-truth joints in the group
  double rmse_deg = 0;
  std::vector<std::string> joints;  // ground-truth joints that fell in the group
};

struct JointAngleResult {
  MetricStatus status = MetricStatus::kNoUsablePoints;
  PointCounts counts;   // over the ground-truth joint angles (frames x selected coordinates)
  double rmse_deg = 0;  // over every used (frame, joint)
  std::vector<JointGroupError> groups;
  // Reconstruction joint angles (selected by the same rule) absent from the
  // ground truth.
  std::vector<std::string> unmatched_joints;
  // Ground-truth coordinates that are not joint angles (see JointAngleRmse),
  // in ground-truth order; they are not candidates and not in `counts`.
  std::vector<std::string> excluded_coordinates;
  // One line saying how the coordinates were selected and what was excluded
  // and why, e.g. "joint angles: 28 of 34 coordinates, hinge by kind (from the
  // ground truth); excluded 6: free_position 3, free_rotation 3".
  std::string selection;
};

// Joint-angle RMSE in degrees over the coordinates that are angles of
// anatomical joints, matching joints by name. A ground-truth coordinate is a
// joint angle when its kind (GroundTruth::joint_kinds, else the
// reconstruction's kind for the same name) is CoordinateKind::kHinge; slides,
// free-joint positions and rotations and ball rotations are excluded. With
// no kind known (files written before kinds were stored) the name-suffix rule
// of core/kinematics.h applies: names ending in _tx _ty _tz _rx _ry _rz
// (free and ball joints) are excluded, every other coordinate counts.
// `groups` empty: one group per selected name's prefix up to the first '_'
// ("thumb_cmc_flexion" -> "thumb"). Differences are wrapped to [-180, 180)
// degrees. Throws hb::Error when the reconstruction's or ground truth's
// angle array does not match its names and frame count, when a non-empty
// kind vector does not have one kind per name, or when the two give the same
// coordinate different kinds.
JointAngleResult JointAngleRmse(const Reconstruction& reconstruction,
                                const GroundTruth& ground_truth,
                                const std::vector<JointGroup>& groups = {});

struct ScaleErrorResult {
  MetricStatus status = MetricStatus::kNoUsablePoints;
  PointCounts counts;                 // candidates = ground-truth scale groups
  std::vector<std::string> names;     // ground-truth scale groups
  std::vector<double> error_percent;  // 100 (estimate / truth - 1); NaN where excluded
  double mean_abs_error_percent = 0;
};

// Scale error per scale group, matched by name.
ScaleErrorResult ScaleError(const Reconstruction& reconstruction,
                            const GroundTruth& ground_truth);

struct JitterResult {
  MetricStatus status = MetricStatus::kNoUsablePoints;
  PointCounts counts;  // candidates = interior frames (1..T-2) x selected keypoints
  double mean_squared_acceleration_m2_s4 = 0;  // mean ||a||^2, (m/s^2)^2
  double rms_acceleration_m_s2 = 0;            // its square root
};

// Temporal jitter of `points_in_world` ([T][J], metres) at `timestamps_s`:
// the acceleration at frame t from the second divided difference of frames
// t-1, t, t+1 (exact for a quadratic trajectory, also with uneven timestamps),
// averaged as ||a||^2. A triple with a missing point is excluded
// (kMissingReconstruction). Throws hb::Error when timestamps do not match or
// do not increase.
JitterResult TemporalJitter(const KeypointSet& keypoints, const Points3D& points_in_world,
                            const std::vector<double>& timestamps_s,
                            const std::string& subset = "hand",
                            const std::vector<std::string>& names = {});

// ---------------------------------------------------------------------------
// The experiment's `metrics:` block
// ---------------------------------------------------------------------------

// One flat options map for an experiment file (docs/architecture.md s.8):
//   metrics: {gc_thresholds_px: [5, 10], confidence_threshold: 0.5, held_out_camera: true}
// from which the per-metric options are derived.
struct MetricsOptions {
  std::vector<double> gc_thresholds_px = {5, 10};  // GC_d reported, px
  double confidence_threshold = 0.5;               // lambda, for GC and the pixel MPJPE
  // "paper": the formula (w > lambda, delta < d, GC_d at d); "authors_code":
  // GeometricConsistencyOptions::AuthorsCode() (overrides the two *_inclusive
  // fields and curve_step_px).
  std::string gc_convention = "paper";
  bool confidence_inclusive = false;  // w >= lambda instead of w > lambda
  bool distance_inclusive = false;    // delta <= d instead of delta < d
  double curve_max_px = 30;           // GC curve 0..curve_max_px
  double curve_step_px = 1;
  std::string mpjpe_angle_model = "paper";  // PixelMpjpeOptions::angle_model
  // keypoint_subset and keypoint_names, handed on to GC and the pixel MPJPE.
  MetricKeypointOptions keypoints;
  // Whether the runner also fits each trial once per held-out camera and
  // reports HeldOutCameraConsistency (C extra fits per task).
  bool held_out_camera = false;
  // Whether a task whose method reports a solve that stopped without meeting
  // its convergence test (SolverSummary::solves_not_converged > 0) is a
  // failure; false: it is ok and counted as not converged.
  bool require_convergence = false;
  // Detector-level 2D metrics of every task's detections (docs/metrics.md
  // "Detector metrics"; results/detector_metrics.h): "auto" = against the
  // projected ground truth when the trial has it, else the leave-one-camera-
  // out agreement with the other cameras; "ground_truth" (trials without it
  // get none, noted); "agreement" (also on synthetic trials); "off".
  std::string detector_metrics = "auto";
  // d of the reported det_pck_<d>px, px (finite, > 0, strictly increasing).
  std::vector<double> pck_thresholds_px = {2, 5, 10};
  // D of det_auc_<D>px: PCK(d) integrated over 0..D and divided by D, px.
  double pck_auc_max_px = 30;
  // "Gross" detector error of det_auroc_gross_<g>px, px.
  double detector_gross_px = 10;
  // Equal-count confidence bins of det_epe_median_confbin<k>_px (1 = least confident).
  int detector_confidence_bins = 5;

  GeometricConsistencyOptions Gc() const;
  PixelMpjpeOptions PixelMpjpe() const;
  // The field rules, then the detector metrics' own (finite, increasing
  // thresholds; DetectorMetricsOptions::Check) with MetricsOptions' field names.
  void Check() const;
  static const OptionFields<MetricsOptions>& Fields();
};

}  // namespace hb
