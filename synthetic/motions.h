#pragma once

// Synthetic motions (docs/architecture.md s.7): joint-coordinate trajectories [T][Q] of
// the paper's tasks and of a few free movements, at any frame rate and
// duration, seeded.
//
// Tasks (docs/synthetic.md "Motions" has the key poses and hand shapes):
//   A, B, D, F, L, O   the paper's ASL letters (section II.A "Data
//                      Acquisition"): seated, forearm on an armrest, elbow near
//                      90 deg; the hand shape is formed from a relaxed rest
//                      hand with the forearm supinated, held, and the forearm
//                      turns supinated -> mid-prone -> fully pronated, with a
//                      hold at each of the three positions.
//   reach_grasp        reach forward from the armrest with an opening hand,
//                      close a cylindrical grasp, move the object medially,
//                      release and return to rest.
//   calibration        a static pose (elbow 90 deg, mid-prone, fingers extended
//                      and slightly spread, thumb abducted) for the two-stage
//                      method's scaling from static frames.
//
// Trajectories are built from key poses: each coordinate moves between
// consecutive key poses along a minimum-jerk profile (Flash & Hogan 1985,
// J Neurosci 5(7):1688-1703: s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, zero
// velocity and acceleration at both ends, peak velocity mid-segment), plus a
// small physiological tremor (8-12 Hz) and a clamp into the joint limits with
// a margin.
//
// Coordinates are addressed by NAME only (the caller passes the coordinate
// list the kinematics uses, e.g. KinematicModel::CoordinateNames()), and the
// joint limits are read from the mjModel, so the motion library does not
// depend on the kinematics' internals. Coordinate naming (core/kinematics.h):
// a free joint J gives J_tx, J_ty, J_tz (metres, position of its body in
// world) and J_rx, J_ry, J_rz (Rodrigues vector of world_from_body, radians);
// a hinge or slide joint gives one coordinate named as the joint; a joint that
// is joint1 of an active joint equality is dependent and has no coordinate.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/options.h"

struct mjModel_;

namespace hb {

// Range of one hinge or slide joint, SI (radians or metres).
struct JointRange {
  double lower = -Rule::kInf;
  double upper = Rule::kInf;
  bool limited = false;
  bool angular = true;  // hinge (radians) vs slide (metres)
};

// What the motion library needs to know about a model, read from an mjModel
// by name: the ranges of the hinge/slide joints, which joints are dependent
// (joint1 of an active joint equality) and the name of the free root joint.
struct JointLimits {
  std::map<std::string, JointRange> ranges;  // independent hinge/slide joints
  std::set<std::string> dependent;           // dependent joints (no coordinate)
  std::string root_joint;                    // free joint name ("" if none)

  // Reads every joint of `model`. Ball joints other than a root are not
  // supported by the motion library and are listed in `unsupported`.
  static JointLimits FromModel(const mjModel_* model);
  std::vector<std::string> unsupported;
};

// Coordinate names of `model` in the kinematics' order (see the file
// comment): free joints expand to _tx, _ty, _tz, _rx, _ry, _rz, ball joints
// to _rx, _ry, _rz, dependent joints are skipped.
std::vector<std::string> ModelCoordinateNames(const mjModel_* model);

// MuJoCo qpos [T][nq] for coordinates [T][Q] named `names` (a subset or
// permutation of ModelCoordinateNames; joints not named keep qpos0). Free
// joints take the rotation vector to a quaternion; dependent joints follow
// their equality's polynomial (polycoef) of joint2, as mj_kinematics' users
// and the kinematics expect. Throws hb::Error for an unknown or dependent
// name, or values.size() != T * names.size().
std::vector<double> QposFromCoordinates(const mjModel_* model,
                                        const std::vector<std::string>& names,
                                        const std::vector<double>& values, int num_frames);

// Pose of the thorax (the free root body) in world.
struct ThoraxPose {
  // World, metres. Default: the seated reference adult of SampleSubject
  // (seat 0.45 m + 0.36 x 1.75 m), which puts the right hand of the letter
  // posture near the rig presets' target (0.35, -0.25, 0.75).
  Eigen::Vector3d position_m = Eigen::Vector3d(0, 0, 1.08);
  // world_from_thorax. Identity: the subject faces world +x, +z up
  // (synthetic/rigs.h world frame).
  Eigen::Quaterniond world_from_thorax = Eigen::Quaterniond::Identity();
};

// Options of a motion.
struct MotionOptions {
  std::string task = "A";          // one of MotionTaskNames()
  double duration_s = 10;          // trial length, seconds
  double fps_hz = 30;              // frame rate, Hz
  double tremor_amplitude_deg = 0.2;  // peak tremor per angular coordinate (8-12 Hz), degrees; 0 = none
  double pose_variability_deg = 3;    // sd of the per-trial perturbation of each key-pose angle, degrees
  double timing_variability = 0.1;    // sd of key-time jitter, as a fraction of the shorter adjacent segment
  double limit_margin_deg = 1;        // samples are clamped into [lower + margin, upper - margin], degrees
  uint64_t seed = 0;                  // seed of variability and tremor

  // Throws "MotionOptions::field = value. Violated constraint: rule".
  void Check() const;
  static const OptionFields<MotionOptions>& Fields();
};

// Names of the library's tasks: A, B, D, F, L, O, calibration, reach_grasp.
std::vector<std::string> MotionTaskNames();

// One key pose: the coordinates it sets (name -> value, SI) at time_s.
// Coordinates a key pose does not name keep the value of the previous key
// pose (the first key pose: the rest pose of the library).
struct KeyPose {
  double time_s = 0;
  std::map<std::string, double> values;
};

// A sampled motion.
struct Motion {
  std::string task;
  double fps_hz = 0;
  std::vector<std::string> coordinate_names;  // Q, as passed in
  std::vector<double> timestamps_s;           // [T], i / fps_hz
  std::vector<double> values;                 // [T][Q] row-major, SI (radians, metres)
  std::vector<double> key_times_s;            // times of the key poses (after timing jitter)
  // [T]: 1 where the frame lies in a hold between two equal key poses (only
  // tremor moves): the static frames that a two-stage scaling may use.
  std::vector<uint8_t> static_frame;
  // Warnings raised while sampling (e.g. a sample clamped by more than the
  // tremor amplitude); empty normally.
  std::vector<std::string> warnings;

  int num_frames() const { return static_cast<int>(timestamps_s.size()); }
  int num_coordinates() const { return static_cast<int>(coordinate_names.size()); }
  double at(int t, int q) const {
    return values[static_cast<size_t>(t) * coordinate_names.size() + q];
  }
  // Column index of a coordinate; throws hb::Error listing the names.
  int CoordinateIndex(const std::string& name) const;
};

// The key poses of a library task (before per-trial variability), with times
// for `duration_s`, using the joint names of the shipped model
// (models/arm_hand_right.xml). Throws hb::Error for an unknown task, listing
// the known ones.
std::vector<KeyPose> TaskKeyPoses(const std::string& task, double duration_s);

// The rest pose of the library (armrest posture, relaxed hand, mid-prone), by
// joint name, radians.
std::map<std::string, double> RestPose();

// Generates a library task. `coordinate_names` is the kinematics' coordinate
// list; every joint the task moves must be among them or be absent from the
// model (then it is ignored); root coordinates take `thorax`. Coordinates the
// task does not mention stay at 0 (hinges) for the whole motion.
// Throws hb::Error for options that fail Check(), an unknown task (listing
// the known ones), a coordinate name that is neither a root coordinate nor an
// independent joint of `limits` (naming it), a dependent joint among the
// names, or a key pose outside the joint limits (naming the key pose, joint,
// value and limit in degrees).
Motion GenerateMotion(const MotionOptions& options,
                      const std::vector<std::string>& coordinate_names,
                      const JointLimits& limits, const ThoraxPose& thorax = ThoraxPose());

// Same from user-given key poses (times strictly increasing, within
// [0, duration_s]; before the first key the first pose holds, after the last
// the last). options.task is only recorded. Same errors, plus non-increasing
// key times and key poses naming unknown coordinates.
Motion GenerateMotionFromKeyPoses(const MotionOptions& options,
                                  const std::vector<KeyPose>& key_poses,
                                  const std::vector<std::string>& coordinate_names,
                                  const JointLimits& limits,
                                  const ThoraxPose& thorax = ThoraxPose());

// Minimum-jerk position profile s(tau) in [0, 1] for tau in [0, 1] (clamped
// outside), and its derivative ds/dtau.
double MinimumJerk(double tau);
double MinimumJerkVelocity(double tau);

}  // namespace hb
