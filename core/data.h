#pragma once

// The core data model (docs/architecture.md s.4): 2D observations, ground truth, trials
// and reconstructions. Arrays are flat, row-major, with typed accessors; SI
// units (metres, radians, seconds); missing values are NaN (with confidence 0
// for observations) and always come with a status that says why.

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/keypoint_set.h"
#include "core/kinematics.h"

namespace hb {

// One detection: pixel (u, v) and confidence in [0, 1].
struct Detection2D {
  double u;
  double v;
  double confidence;
  bool IsMissing() const { return !(confidence > 0) || u != u || v != v; }
};

// [T frames][C cameras][J keypoints] x (u, v, confidence) plus timestamps.
class Observations2D {
 public:
  Observations2D() = default;
  // All entries missing (NaN, confidence 0); timestamps i / fps_hz.
  Observations2D(int num_frames, int num_cameras, KeypointSet keypoints, double fps_hz);

  int num_frames() const { return num_frames_; }
  int num_cameras() const { return num_cameras_; }
  int num_keypoints() const { return keypoints_.size(); }
  const KeypointSet& keypoints() const { return keypoints_; }
  const std::vector<double>& timestamps_s() const { return timestamps_s_; }
  std::vector<double>& mutable_timestamps_s() { return timestamps_s_; }

  const Detection2D& at(int t, int c, int j) const { return data_[Index(t, c, j)]; }
  Detection2D& at(int t, int c, int j) { return data_[Index(t, c, j)]; }
  void Set(int t, int c, int j, double u, double v, double confidence) {
    data_[Index(t, c, j)] = {u, v, confidence};
  }
  void SetMissing(int t, int c, int j);
  const std::vector<Detection2D>& data() const { return data_; }

  // Throws hb::Error naming (frame, camera, keypoint) and the value for
  // confidences outside [0, 1], non-finite pixels with positive confidence,
  // non-increasing timestamps. `what` prefixes the message (e.g. a file name).
  void Validate(const std::string& what) const;

  // Keeps the cameras in `camera_indices`, in that order.
  Observations2D SelectCameras(const std::vector<int>& camera_indices) const;

 private:
  size_t Index(int t, int c, int j) const {
    return (static_cast<size_t>(t) * num_cameras_ + c) * keypoints_.size() + j;
  }
  int num_frames_ = 0;
  int num_cameras_ = 0;
  KeypointSet keypoints_;
  std::vector<double> timestamps_s_;
  std::vector<Detection2D> data_;
};

// [T][J] 3D points in world, metres. NaN where unknown.
class Points3D {
 public:
  Points3D() = default;
  Points3D(int num_frames, int num_points);  // all NaN
  int num_frames() const { return num_frames_; }
  int num_points() const { return num_points_; }
  Eigen::Map<Eigen::Vector3d> at(int t, int j) {
    return Eigen::Map<Eigen::Vector3d>(&data_[Index(t, j)]);
  }
  Eigen::Map<const Eigen::Vector3d> at(int t, int j) const {
    return Eigen::Map<const Eigen::Vector3d>(&data_[Index(t, j)]);
  }
  const std::vector<double>& data() const { return data_; }
  std::vector<double>& mutable_data() { return data_; }

 private:
  size_t Index(int t, int j) const { return (static_cast<size_t>(t) * num_points_ + j) * 3; }
  int num_frames_ = 0;
  int num_points_ = 0;
  std::vector<double> data_;
};

// Ground truth of a synthetic trial. Never passed to methods (docs/architecture.md s.1).
struct GroundTruth {
  Points3D keypoints_in_world;                 // [T][J], metres
  std::vector<std::string> joint_names;        // Q coordinate names
  // [Q] what each coordinate is (hinge angle, slide, free-joint position or
  // rotation, ball rotation; core/kinematics.h), parallel to joint_names;
  // empty = unknown (files written before kinds were stored).
  std::vector<CoordinateKind> joint_kinds;
  // [T][Q] row-major, radians (metres for slides and free positions).
  std::vector<double> joint_angles;
  std::vector<std::string> scale_group_names;  // S
  std::vector<double> scales;                  // [S], dimensionless
  std::vector<double> marker_offsets_m;        // [J][3], metres, in the marker's body frame
  std::vector<uint8_t> occluded;               // [T][C][J], 1 = hidden by the model's geoms
  double JointAngle(int t, int q) const {
    return joint_angles[static_cast<size_t>(t) * joint_names.size() + q];
  }
};

// One recording (or synthetic rendering) of one subject doing one task.
struct Trial {
  std::string id;
  std::string subject;
  std::string task;
  Rig rig;
  KeypointSet keypoints;
  // Detections per detector name.
  std::map<std::string, Observations2D> observations;
  std::optional<GroundTruth> ground_truth;
  // Video file per rig camera, in rig order, as absolute paths ("" for a
  // camera without one); empty when the trial has no videos (synthetic
  // trials, recordings without data.videos). Frame t of each video is frame t
  // of the observations. Only reports read them (overlays on the real
  // frames); a path may no longer exist when the files were moved since.
  // A path may also name a folder of images, one per frame in name order.
  std::vector<std::string> video_paths;
  // Recordings with videos: the frame count of the longest video as its
  // container reports it (the detectors that read the videos, `onnx`, fail
  // naming the file and frame when one ends early); 0 = unknown (no videos,
  // or a trial read back from a results file). Synthetic trials: 0 (their
  // frames are the ground truth's).
  int num_frames = 0;
};

// Why a frame (or point) of a reconstruction has the value it has.
enum class PointStatus : uint8_t {
  kValid = 0,
  kTooFewViews = 1,    // fewer than the minimum number of cameras saw it
  kDegenerate = 2,     // rays (nearly) parallel or the system is rank deficient
  kBehindCamera = 3,   // the solution lies behind a camera that observed it
  kInterpolated = 4,   // filled in over a gap from neighbouring frames
  kFailed = 5,         // the solver failed on this frame
  kNoMarker = 6,       // a model-based method: the model has no marker for this keypoint
};
const char* PointStatusName(PointStatus s);

// What a solver did (after ceres::Solver::Summary).
struct SolverSummary {
  int iterations = 0;
  double initial_cost = 0;
  double final_cost = 0;
  double seconds = 0;
  bool converged = false;
  // Solves run (one per IK frame, scaling and trajectory fit) and how many of
  // them stopped without meeting their convergence test (e.g. at their
  // iteration limit). 0 / 0 for methods without iterative solves.
  int solves = 0;
  int solves_not_converged = 0;
  std::string message;
};

// How well the available keypoints determine a coordinate or scale group of
// a model-based fit (methods/observability.h):
enum class Determinacy : uint8_t {
  kDetermined = 0,  // fitted from the data
  kWeak = 1,        // fitted, but strongly confounded with other parameters
                    // (variance inflation above the threshold): see its std
  kUnobserved = 2,  // no available keypoint constrains it: held at its
                    // neutral value (scales: 1), not a result
};
// "determined", "weak", "unobserved" (the strings stored in HDF5 results).
const char* DeterminacyName(Determinacy d);
std::optional<Determinacy> DeterminacyFromName(const std::string& name);

// The output of a reconstruction method.
struct Reconstruction {
  Points3D keypoints_in_world;              // [T][J], metres; NaN where status != valid/interpolated
  std::vector<PointStatus> point_status;    // [T][J]
  std::vector<double> point_confidence;     // [T][J] in [0, 1] (empty if the method has none)
  std::vector<std::string> joint_names;     // Q (empty for triangulation-only methods)
  // [Q] kind of each coordinate, parallel to joint_names (core/kinematics.h);
  // empty = unknown (files written before kinds were stored).
  std::vector<CoordinateKind> joint_kinds;
  std::vector<double> joint_angles;         // [T][Q], rad (m for slides, free positions)
  std::vector<std::string> scale_group_names;
  std::vector<double> scales;               // [S]
  std::vector<double> marker_offsets_m;     // [J][3]
  SolverSummary summary;
  // [T] 1 = the solve that produced this frame met its convergence test
  // (two_stage: the frame's IK; end_to_end: the trajectory fit); empty for
  // methods without iterative solves.
  std::vector<uint8_t> frame_converged;
  // Observability of each coordinate [Q] and scale group [S] (empty = not
  // analysed) and the posterior standard deviation of each, SI units (rad,
  // m; scales dimensionless) at the method's marker noise, median over the
  // analysed frames; NaN for unobserved ones. methods/observability.h.
  std::vector<Determinacy> joint_determinacy;
  std::vector<double> joint_std;
  std::vector<Determinacy> scale_determinacy;
  std::vector<double> scale_std;

  PointStatus status(int t, int j) const {
    return point_status[static_cast<size_t>(t) * keypoints_in_world.num_points() + j];
  }
};

// One line on a reconstruction's observability: "unobserved (held at
// neutral): shoulder_elevation, scale humerus; weak: thumb_mcp_flexion (std
// 12.3 deg)"; "" when it was not analysed or everything is determined.
std::string DeterminacySummary(const Reconstruction& reconstruction);

}  // namespace hb
