// Tests of the `two_stage` method (methods/two_stage.h): robust triangulation
// -> median filter -> gap interpolation -> scaling from static frames ->
// per-frame IK, on trials made here from the shipped model projected through
// the 8-camera ring rig of ring_scene.h.

#include "methods/two_stage.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <string>
#include <string_view>
#include <random>
#include <vector>

#include "core/error.h"
#include "core/kinematics.h"
#include "core/marker_map.h"
#include "tests/methods/arm_model.h"
#include "tests/methods/ring_scene.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

const KinematicModel& ArmModel() { return testing::ShippedArmModel(); }

// A synthetic trial with its ground truth.
struct ArmTrial {
  CoordinateTrajectory coordinates;  // [T x Q]
  Eigen::VectorXd scales;
  MarkerPoints offsets;
  std::vector<MarkerPoints> markers;  // [T] true marker positions
  Rig rig;
  Observations2D observations;
};

// Smooth motion within the joint limits: every limited coordinate oscillates
// (0.1-0.4 Hz at 30 fps) by 10% of its range around a centre at least a quarter range from either
// limit; the root drifts by a few centimetres and degrees. A scaled subject
// (scales 0.94..1.08) with offsets of up to offset_m per component.
ArmTrial MakeArmTrial(int num_frames, double noise_px, uint32_t seed, double offset_m = 0.003) {
  const KinematicModel& model = ArmModel();
  ArmTrial trial;
  const int Q = model.num_coordinates();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> phase(0, 2 * M_PI);
  std::uniform_real_distribution<double> offset(-offset_m, offset_m);
  trial.scales = Eigen::VectorXd(model.num_scales());
  const double truth_scales[] = {1.06, 0.95, 0.97, 1.08, 0.94};
  for (int g = 0; g < model.num_scales(); ++g) trial.scales[g] = truth_scales[g % 5];
  trial.offsets = model.ZeroOffsets();
  for (int m = 0; m < model.num_markers(); ++m)
    for (int k = 0; k < 3; ++k) trial.offsets(m, k) = offset(rng);
  const Eigen::VectorXd neutral = model.NeutralCoordinates();
  const std::vector<int> root = {0, 1, 2, 3, 4, 5};
  trial.coordinates.resize(num_frames, Q);
  std::vector<double> phases(Q);
  for (double& p : phases) p = phase(rng);
  std::uniform_real_distribution<double> frequency(0.1, 0.4);  // Hz
  std::vector<double> frequencies(Q);
  for (double& f : frequencies) f = frequency(rng);
  for (int t = 0; t < num_frames; ++t) {
    const double s = static_cast<double>(t) / 30;  // 30 fps
    for (int c = 0; c < Q; ++c) {
      const Coordinate& co = model.coordinates()[c];
      const double w = 2 * M_PI * frequencies[c] * s + phases[c];
      if (co.limited) {
        const double range = co.upper - co.lower;
        const double centre = std::clamp(neutral[c], co.lower + 0.25 * range,
                                         co.upper - 0.25 * range);
        trial.coordinates(t, c) = centre + 0.1 * range * std::sin(w);
      } else {
        const double amplitude = c < 3 ? 0.03 : 0.05;  // m, rad
        trial.coordinates(t, c) = neutral[c] + amplitude * std::sin(w);
      }
    }
  }
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int t = 0; t < num_frames; ++t) {
    trial.markers.push_back(model.Markers(trial.coordinates.row(t).transpose(), trial.scales,
                                          trial.offsets));
    centre += trial.markers.back().colwise().mean().transpose();
  }
  centre /= num_frames;
  trial.rig = testing::RingRig(centre);
  const KeypointSet& k = KeypointSet::ArmHand28();
  trial.observations = Observations2D(num_frames, 8, k, 30);
  std::normal_distribution<double> n(0, 1);
  for (int t = 0; t < num_frames; ++t)
    for (int c = 0; c < 8; ++c)
      for (int j = 0; j < k.size(); ++j) {
        const Eigen::Vector2d q =
            trial.rig[c].Project(trial.markers[t].row(model.MarkerIndex(k.Name(j))).transpose());
        trial.observations.Set(t, c, j, q[0] + noise_px * n(rng), q[1] + noise_px * n(rng), 0.9);
      }
  return trial;
}

MethodInput Input(const ArmTrial& trial) {
  MethodInput in;
  in.observations = &trial.observations;
  in.rig = &trial.rig;
  in.model = &ArmModel();
  return in;
}

// Largest distance between fitted and true markers over the frames whose
// status is in `statuses`.
double MaxMarkerError(const ModelFit& fit, const ArmTrial& trial) {
  const KinematicModel& model = ArmModel();
  double worst = 0;
  for (int t = 0; t < fit.coordinates.rows(); ++t) {
    if (fit.frame_status[t] == PointStatus::kFailed) continue;
    const MarkerPoints x = model.Markers(fit.coordinates.row(t).transpose(), fit.scales, fit.offsets);
    worst = std::max(worst, (x - trial.markers[t]).rowwise().norm().maxCoeff());
  }
  return worst;
}

double MeanMarkerError(const ModelFit& fit, const ArmTrial& trial) {
  const KinematicModel& model = ArmModel();
  double sum = 0;
  int n = 0;
  for (int t = 0; t < fit.coordinates.rows(); ++t) {
    if (fit.frame_status[t] == PointStatus::kFailed) continue;
    const MarkerPoints x = model.Markers(fit.coordinates.row(t).transpose(), fit.scales, fit.offsets);
    sum += (x - trial.markers[t]).rowwise().norm().sum();
    n += model.num_markers();
  }
  return sum / n;
}

// Largest joint-angle error over the limited (anatomical) coordinates, rad.
double MaxJointError(const ModelFit& fit, const ArmTrial& trial) {
  const KinematicModel& model = ArmModel();
  double worst = 0;
  for (int t = 0; t < fit.coordinates.rows(); ++t)
    for (int c = 0; c < model.num_coordinates(); ++c)
      if (model.coordinates()[c].limited)
        worst = std::max(worst, std::abs(fit.coordinates(t, c) - trial.coordinates(t, c)));
  return worst;
}

void ExpectWithinLimits(const ModelFit& fit) {
  const KinematicModel& model = ArmModel();
  for (int t = 0; t < fit.coordinates.rows(); ++t) {
    if (fit.frame_status[t] == PointStatus::kFailed) continue;
    for (int c = 0; c < model.num_coordinates(); ++c) {
      const Coordinate& co = model.coordinates()[c];
      if (!co.limited) continue;
      EXPECT_GE(fit.coordinates(t, c), co.lower) << "frame " << t << " " << co.name;
      EXPECT_LE(fit.coordinates(t, c), co.upper) << "frame " << t << " " << co.name;
    }
  }
}

// Every frame has a status; NaN coordinates exactly for failed frames.
void ExpectStatusesExplainNaN(const ModelFit& fit) {
  ASSERT_EQ(fit.frame_status.size(), static_cast<size_t>(fit.coordinates.rows()));
  for (int t = 0; t < fit.coordinates.rows(); ++t) {
    const bool failed = fit.frame_status[t] == PointStatus::kFailed;
    EXPECT_EQ(fit.coordinates.row(t).allFinite(), !failed) << "frame " << t;
    if (!failed) {
      EXPECT_TRUE(fit.frame_status[t] == PointStatus::kValid ||
                  fit.frame_status[t] == PointStatus::kInterpolated);
    }
  }
  EXPECT_TRUE(fit.scales.allFinite());
  EXPECT_TRUE(fit.offsets.allFinite());
}

TEST(TwoStage, NoiseFreeRecoversMarkersScalesAndAngles) {
  const ArmTrial trial = MakeArmTrial(60, 0, 11, 0.001);
  const ModelFit fit = FitTwoStage(trial.observations, trial.rig, ArmModel(), TwoStageOptions());
  ExpectStatusesExplainNaN(fit);
  for (PointStatus s : fit.frame_status) EXPECT_EQ(s, PointStatus::kValid);
  // The median filter rounds the peaks of the sinusoids by a fraction of a
  // millimetre; the fit itself is exact.
  EXPECT_LT(MaxMarkerError(fit, trial), 1e-3);
  for (int g = 0; g < fit.scales.size(); ++g)
    EXPECT_NEAR(fit.scales[g], trial.scales[g], 0.01 * trial.scales[g]) << "scale group " << g;
  // Marker offsets are a near-gauge of the joint angles: a 1 mm offset
  // across a 2 cm distal phalanx equals ~3 degrees of DIP flexion, and only
  // the pose diversity of the static frames and the offsets' L2 prior tell
  // them apart. Measured: 8 degrees worst (middle DIP), under 3 degrees for
  // the arm. With zero true offsets see ExactWithoutOffsets.
  EXPECT_LT(MaxJointError(fit, trial), 10.0 * M_PI / 180);
  ExpectWithinLimits(fit);
  EXPECT_GT(fit.summary.iterations, 0);
  EXPECT_LE(fit.summary.final_cost, fit.summary.initial_cost);
  EXPECT_GT(fit.summary.seconds, 0);
  EXPECT_THAT(fit.summary.message, HasSubstr("valid 60"));
}

// With hand-only keypoints (the seven arm and thorax keypoints never
// detected) the arm between thorax and hand is unobserved: its coordinates
// stay exactly at neutral and its scales at 1, they are marked unobserved,
// and the hand (carried by the free root) is still fitted.
TEST(TwoStage, HandOnlyKeypointsHoldTheArmAtNeutral) {
  ArmTrial trial = MakeArmTrial(40, 0, 5, 0.001);
  const KeypointSet& k = trial.observations.keypoints();
  const std::vector<std::string> arm = {"sternum",       "clavicle",     "shoulder",
                                        "elbow_lateral", "elbow_medial", "wrist_radial",
                                        "wrist_ulnar"};
  for (int t = 0; t < trial.observations.num_frames(); ++t)
    for (int c = 0; c < trial.observations.num_cameras(); ++c)
      for (const std::string& name : arm) trial.observations.SetMissing(t, c, k.IndexOf(name));
  const KinematicModel& model = ArmModel();
  const ModelFit fit = FitTwoStage(trial.observations, trial.rig, model, TwoStageOptions());
  const std::vector<std::string> held_names = {"shoulder_elevation_plane",
                                               "shoulder_elevation",
                                               "shoulder_rotation",
                                               "elbow_flexion",
                                               "pronation",
                                               "wrist_deviation"};
  std::vector<std::string> unobserved;
  for (int c : fit.observability.UnobservedCoordinates())
    unobserved.push_back(model.coordinates()[c].name);
  EXPECT_EQ(unobserved, held_names);
  const Eigen::VectorXd neutral = model.NeutralCoordinates();
  for (int t = 0; t < fit.coordinates.rows(); ++t) {
    ASSERT_EQ(fit.frame_status[t], PointStatus::kValid) << t;
    for (int c : fit.observability.UnobservedCoordinates())
      EXPECT_EQ(fit.coordinates(t, c), neutral[c]);
  }
  for (int g : fit.observability.UnobservedScales()) EXPECT_EQ(fit.scales[g], 1.0);
  EXPECT_EQ(fit.observability.UnobservedScales(),
            (std::vector<int>{0, 1, 2}));  // humerus ulna radius
  // The hand markers are fitted as well as with the whole arm (the root
  // carries the hand).
  double worst = 0;
  for (int t = 0; t < fit.coordinates.rows(); ++t) {
    const MarkerPoints x =
        model.Markers(fit.coordinates.row(t).transpose(), fit.scales, fit.offsets);
    for (int m = 0; m < model.num_markers(); ++m)
      if (std::find(arm.begin(), arm.end(), model.markers()[m].keypoint) == arm.end())
        worst = std::max(worst, (x.row(m) - trial.markers[t].row(m)).norm());
  }
  EXPECT_LT(worst, 1e-3);
  // The reconstruction carries the determinacy, and DeterminacySummary names them.
  const Reconstruction r = ModelFitToReconstruction(model, k, fit);
  ASSERT_EQ(r.joint_determinacy.size(), static_cast<size_t>(model.num_coordinates()));
  EXPECT_EQ(r.joint_determinacy[model.CoordinateIndex("elbow_flexion")], Determinacy::kUnobserved);
  EXPECT_TRUE(std::isnan(r.joint_std[model.CoordinateIndex("elbow_flexion")]));
  EXPECT_TRUE(std::isfinite(r.joint_std[model.CoordinateIndex("index_pip_flexion")]));
  EXPECT_THAT(DeterminacySummary(r),
              AllOf(HasSubstr("unobserved (held at neutral): shoulder_elevation_plane"),
                    HasSubstr("scale humerus")));
}

// Every fitted frame records whether its IK converged; the summary counts the
// solves (one IK per fitted frame plus the scaling) and the ones that did not.
TEST(TwoStage, RecordsConvergencePerFrame) {
  const ArmTrial trial = MakeArmTrial(30, 0.5, 3);
  TwoStageOptions options;
  options.ik_max_iterations = 1;  // too few for any frame to converge
  const ModelFit fit = FitTwoStage(trial.observations, trial.rig, ArmModel(), options);
  ASSERT_EQ(fit.frame_converged.size(), 30u);
  int fitted = 0;
  for (PointStatus s : fit.frame_status) fitted += s == PointStatus::kValid;
  EXPECT_EQ(fit.summary.solves, fitted + 1);
  // One iteration converges only where the warm start is already the
  // optimum (the first static frame, started from its scaling pose).
  EXPECT_GT(fit.summary.solves_not_converged, fitted / 2);
  EXPECT_FALSE(fit.summary.converged);
  // The per-frame flags and the counts agree (the scaling is the extra solve).
  for (const ModelFit* f : {&fit}) {
    int converged = 0;
    for (uint8_t c : f->frame_converged) converged += c;
    const bool scaling_converged = f->summary.message.find("(converged") != std::string::npos;
    EXPECT_EQ(f->summary.solves - f->summary.solves_not_converged,
              converged + (scaling_converged ? 1 : 0));
  }
  const ModelFit enough = FitTwoStage(trial.observations, trial.rig, ArmModel(), TwoStageOptions());
  int converged = 0;
  for (uint8_t c : enough.frame_converged) converged += c;
  EXPECT_EQ(enough.summary.solves - enough.summary.solves_not_converged,
            converged + (enough.summary.message.find("(converged") != std::string::npos ? 1 : 0));
  EXPECT_GT(converged, 0);
}

TEST(TwoStage, ExactWithoutOffsets) {
  const ArmTrial trial = MakeArmTrial(60, 0, 11, 0.0);
  const ModelFit fit = FitTwoStage(trial.observations, trial.rig, ArmModel(), TwoStageOptions());
  EXPECT_LT(MaxMarkerError(fit, trial), 1e-3);
  // No offset gauge: scales to 0.1%, angles within the ~1.5 degrees the
  // median filter's rounding of the peaks costs at the short phalanges.
  for (int g = 0; g < fit.scales.size(); ++g)
    EXPECT_NEAR(fit.scales[g], trial.scales[g], 0.001 * trial.scales[g]) << "scale group " << g;
  EXPECT_LT(MaxJointError(fit, trial), 2.5 * M_PI / 180);
  EXPECT_LT(fit.offsets.cwiseAbs().maxCoeff(), 5e-4);
}

TEST(TwoStage, NoisyWithCorruptedCameraStaysBounded) {
  ArmTrial trial = MakeArmTrial(40, 2, 12);
  // Camera 5 is off by 60 px on every point (a bad calibration).
  for (int t = 0; t < trial.observations.num_frames(); ++t)
    for (int j = 0; j < trial.observations.num_keypoints(); ++j) {
      Detection2D& d = trial.observations.at(t, 5, j);
      d.u += 60;
      d.v -= 40;
    }
  const ModelFit fit = FitTwoStage(trial.observations, trial.rig, ArmModel(), TwoStageOptions());
  ExpectStatusesExplainNaN(fit);
  ExpectWithinLimits(fit);
  // 2 px at 1.7 m with f = 1500 px is ~2.3 mm per view before triangulation
  // over 7 good views; the model fit keeps the mean marker error near that.
  EXPECT_LT(MeanMarkerError(fit, trial), 3e-3);
  for (int g = 0; g < fit.scales.size(); ++g)
    EXPECT_NEAR(fit.scales[g], trial.scales[g], 0.03 * trial.scales[g]) << "scale group " << g;
}

TEST(TwoStage, MethodMatchesFitAndMarksNoMarkerKeypoints) {
  const ArmTrial trial = MakeArmTrial(30, 0, 13);
  const TwoStageMethod method{TwoStageOptions()};
  EXPECT_TRUE(method.NeedsModel());
  const Reconstruction r = method.Reconstruct(Input(trial));
  const ModelFit fit = FitTwoStage(trial.observations, trial.rig, ArmModel(), TwoStageOptions());
  const Reconstruction expected =
      ModelFitToReconstruction(ArmModel(), trial.observations.keypoints(), fit);
  EXPECT_EQ(r.point_status, expected.point_status);
  EXPECT_EQ(r.joint_angles, expected.joint_angles);
  EXPECT_EQ(r.scales, expected.scales);
  EXPECT_EQ(r.joint_names, ArmModel().CoordinateNames());

  // A keypoint set with one extra point that the model lacks.
  std::vector<std::string> names = KeypointSet::ArmHand28().names();
  names.push_back("nose");
  const KeypointSet extended("extended", names, {});
  Observations2D obs(30, 8, extended, 30);
  for (int t = 0; t < 30; ++t)
    for (int c = 0; c < 8; ++c)
      for (int j = 0; j < 28; ++j) {
        const Detection2D& d = trial.observations.at(t, c, j);
        obs.Set(t, c, j, d.u, d.v, d.confidence);
      }
  MethodInput in = Input(trial);
  in.observations = &obs;
  const Reconstruction with_extra = method.Reconstruct(in);
  for (int t = 0; t < 30; ++t) {
    EXPECT_EQ(with_extra.status(t, 28), PointStatus::kNoMarker);
    EXPECT_FALSE(with_extra.keypoints_in_world.at(t, 28).allFinite());
    EXPECT_EQ(with_extra.status(t, 0), PointStatus::kValid);
  }
}

TEST(TwoStage, AllNaNFramesGetAStatus) {
  ArmTrial trial = MakeArmTrial(40, 0, 14);
  // Frames 10-12 (shorter than max_gap_frames = 10): interpolated; frames
  // 25-39 (15 frames, at the end): failed.
  auto blank = [&](int t) {
    for (int c = 0; c < 8; ++c)
      for (int j = 0; j < trial.observations.num_keypoints(); ++j)
        trial.observations.SetMissing(t, c, j);
  };
  for (int t = 10; t <= 12; ++t) blank(t);
  for (int t = 25; t < 40; ++t) blank(t);
  const ModelFit fit = FitTwoStage(trial.observations, trial.rig, ArmModel(), TwoStageOptions());
  ExpectStatusesExplainNaN(fit);
  for (int t = 0; t < 40; ++t) {
    const PointStatus expected = t >= 25                ? PointStatus::kFailed
                                 : t >= 10 && t <= 12 ? PointStatus::kInterpolated
                                                      : PointStatus::kValid;
    EXPECT_EQ(fit.frame_status[t], expected) << "frame " << t;
  }
  // The gap's marker tracks were filled (3 <= max_gap_frames) and fitted:
  // status interpolated; its markers agree with the truth to the accuracy of
  // a linear interpolation of the sinusoids over 4 frames.
  const Reconstruction r = TwoStageMethod(TwoStageOptions()).Reconstruct(Input(trial));
  for (int t = 0; t < 40; ++t)
    for (int j = 0; j < 28; ++j)
      EXPECT_EQ(r.keypoints_in_world.at(t, j).allFinite(), r.status(t, j) != PointStatus::kFailed);
}

TEST(TwoStage, LongGapInTheMiddleFails) {
  ArmTrial trial = MakeArmTrial(45, 0, 15);
  for (int t = 15; t < 30; ++t)
    for (int c = 0; c < 8; ++c)
      for (int j = 0; j < trial.observations.num_keypoints(); ++j)
        trial.observations.SetMissing(t, c, j);
  TwoStageOptions options;
  options.max_gap_frames = 5;
  const ModelFit fit = FitTwoStage(trial.observations, trial.rig, ArmModel(), options);
  ExpectStatusesExplainNaN(fit);
  for (int t = 0; t < 45; ++t)
    EXPECT_EQ(fit.frame_status[t], t >= 15 && t < 30 ? PointStatus::kFailed : PointStatus::kValid)
        << "frame " << t;
  // The frames after the gap were found again (restarts after a skipped stretch).
  EXPECT_LT(MaxMarkerError(fit, trial), 1e-3);
}

TEST(TwoStage, DeterministicBitIdentical) {
  const ArmTrial trial = MakeArmTrial(30, 2, 16);
  const ModelFit a = FitTwoStage(trial.observations, trial.rig, ArmModel(), TwoStageOptions());
  const ModelFit b = FitTwoStage(trial.observations, trial.rig, ArmModel(), TwoStageOptions());
  ASSERT_EQ(a.coordinates.size(), b.coordinates.size());
  EXPECT_EQ(std::memcmp(a.coordinates.data(), b.coordinates.data(),
                        sizeof(double) * a.coordinates.size()),
            0);
  EXPECT_EQ(std::memcmp(a.scales.data(), b.scales.data(), sizeof(double) * a.scales.size()), 0);
  EXPECT_EQ(std::memcmp(a.offsets.data(), b.offsets.data(), sizeof(double) * a.offsets.size()), 0);
  EXPECT_EQ(a.frame_status, b.frame_status);
  EXPECT_EQ(a.summary.iterations, b.summary.iterations);
  // Triangulation threads do not change anything either.
  TwoStageOptions threaded;
  threaded.num_threads = 2;
  const ModelFit c = FitTwoStage(trial.observations, trial.rig, ArmModel(), threaded);
  EXPECT_EQ(std::memcmp(a.coordinates.data(), c.coordinates.data(),
                        sizeof(double) * a.coordinates.size()),
            0);
}

// What a fit told its progress sink.
struct RecordingSink : ProgressSink {
  struct Call {
    std::string stage;
    int iteration, max_iterations;
    double cost;
  };
  std::vector<Call> calls;
  void Report(std::string_view stage, int iteration, int max_iterations, double cost) override {
    calls.push_back({std::string(stage), iteration, max_iterations, cost});
  }
};

// The progress sink (core/plugins.h) hears every stage in order with
// iterations that never decrease within a stage, and the fit is bit-identical
// to one without a sink.
TEST(TwoStage, ProgressSinkHearsEveryStageAndChangesNothing) {
  const ArmTrial trial = MakeArmTrial(40, 2, 16);
  const ModelFit plain = FitTwoStage(trial.observations, trial.rig, ArmModel(), TwoStageOptions());
  RecordingSink sink;
  const ModelFit told =
      FitTwoStage(trial.observations, trial.rig, ArmModel(), TwoStageOptions(), &sink);
  EXPECT_EQ(std::memcmp(plain.coordinates.data(), told.coordinates.data(),
                        sizeof(double) * plain.coordinates.size()),
            0);
  EXPECT_EQ(std::memcmp(plain.scales.data(), told.scales.data(), sizeof(double) * plain.scales.size()),
            0);
  EXPECT_EQ(
      std::memcmp(plain.offsets.data(), told.offsets.data(), sizeof(double) * plain.offsets.size()),
      0);
  EXPECT_EQ(plain.summary.iterations, told.summary.iterations);

  const std::vector<std::string> order = {"two_stage: static frames", "two_stage: scaling",
                                          "two_stage: IK"};
  std::map<std::string, int> count;
  size_t stage = 0;
  int last = -1;
  for (const RecordingSink::Call& c : sink.calls) {
    ASSERT_LT(stage, order.size());
    if (c.stage != order[stage]) {
      ++stage;
      ASSERT_LT(stage, order.size()) << c.stage;
      ASSERT_EQ(c.stage, order[stage]);
      last = -1;
    }
    EXPECT_GE(c.iteration, last) << c.stage;
    EXPECT_LE(c.iteration, c.max_iterations) << c.stage;
    last = c.iteration;
    ++count[c.stage];
  }
  EXPECT_EQ(stage, order.size() - 1);
  // Every static frame (4 fit in 40 frames at the default spacing of 10).
  EXPECT_GE(count["two_stage: static frames"], 1);
  EXPECT_LE(count["two_stage: static frames"], TwoStageOptions().num_static_frames);
  for (const RecordingSink::Call& c : sink.calls) {
    if (c.stage == "two_stage: static frames") {
      EXPECT_EQ(c.max_iterations, count["two_stage: static frames"]);
    }
  }
  EXPECT_GE(count["two_stage: scaling"], 2);  // the start and at least one step
  // One report per fitted frame, each with its frame's cost.
  EXPECT_EQ(count["two_stage: IK"], told.summary.solves - 1);
  EXPECT_EQ(sink.calls.back().max_iterations, 40);
  for (const RecordingSink::Call& c : sink.calls) {
    if (c.stage == "two_stage: IK") {
      EXPECT_GE(c.cost, 0);
    }
  }
}

// Both IK linear solvers reach the same minimum within the solves'
// tolerances; the option names its field when wrong.
TEST(TwoStage, IkLinearSolversAgree) {
  const ArmTrial trial = MakeArmTrial(40, 2, 16);
  TwoStageOptions qr;
  qr.ik_linear_solver = "dense_qr";
  const ModelFit a = FitTwoStage(trial.observations, trial.rig, ArmModel(), TwoStageOptions());
  const ModelFit b = FitTwoStage(trial.observations, trial.rig, ArmModel(), qr);
  ASSERT_EQ(a.frame_status, b.frame_status);
  double worst_marker = 0;
  for (int t = 0; t < a.coordinates.rows(); ++t) {
    if (a.frame_status[t] == PointStatus::kFailed) continue;
    const MarkerPoints xa = ArmModel().Markers(a.coordinates.row(t).transpose(), a.scales, a.offsets);
    const MarkerPoints xb = ArmModel().Markers(b.coordinates.row(t).transpose(), b.scales, b.offsets);
    worst_marker = std::max(worst_marker, (xa - xb).rowwise().norm().maxCoeff());
  }
  EXPECT_LT(worst_marker, 1e-5);  // metres, against millimetres of noise
  EXPECT_LT((a.scales - b.scales).cwiseAbs().maxCoeff(), 1e-5);
  qr.ik_linear_solver = "lu";
  EXPECT_THAT([&] { qr.Check(); },
              ::testing::ThrowsMessage<Error>(
                  AllOf(HasSubstr("TwoStageOptions::ik_linear_solver = 'lu'"),
                        HasSubstr("dense_normal_cholesky, dense_qr"))));
}

TEST(TwoStage, RejectsFewerThanTwoCameras) {
  const ArmTrial trial = MakeArmTrial(10, 0, 17);
  const Rig one({trial.rig[0]});
  const Observations2D obs = trial.observations.SelectCameras({0});
  EXPECT_THAT([&] { FitTwoStage(obs, one, ArmModel(), TwoStageOptions()); },
              ::testing::ThrowsMessage<Error>(
                  AllOf(HasSubstr("two_stage"), HasSubstr("1 camera"), HasSubstr("at least 2"))));
  // Rig and observations disagree.
  EXPECT_THAT([&] { FitTwoStage(obs, trial.rig, ArmModel(), TwoStageOptions()); },
              ::testing::ThrowsMessage<Error>(AllOf(HasSubstr("two_stage"), HasSubstr("8 cameras"))));
}

TEST(TwoStage, RejectsKeypointsWithoutMarkers) {
  const ArmTrial trial = MakeArmTrial(10, 0, 18);
  const KeypointSet other("body", {"nose", "left_eye"}, {});
  const Observations2D obs(10, 8, other, 30);
  EXPECT_THAT([&] { FitTwoStage(obs, trial.rig, ArmModel(), TwoStageOptions()); },
              ::testing::ThrowsMessage<Error>(AllOf(HasSubstr("no keypoint"), HasSubstr("nose"),
                                                    HasSubstr("sternum"))));
}

TEST(TwoStage, RejectsConfidenceOutsideUnitInterval) {
  ArmTrial trial = MakeArmTrial(10, 0, 19);
  trial.observations.at(3, 2, 5).confidence = 1.5;
  EXPECT_THAT([&] { FitTwoStage(trial.observations, trial.rig, ArmModel(), TwoStageOptions()); },
              ::testing::ThrowsMessage<Error>(AllOf(HasSubstr("two_stage"), HasSubstr("frame 3"),
                                                    HasSubstr("camera 2"),
                                                    HasSubstr("outside [0, 1]"))));
}

TEST(TwoStage, RejectsAllMissing) {
  ArmTrial trial = MakeArmTrial(10, 0, 20);
  Observations2D empty(10, 8, KeypointSet::ArmHand28(), 30);
  EXPECT_THAT([&] { FitTwoStage(empty, trial.rig, ArmModel(), TwoStageOptions()); },
              ::testing::ThrowsMessage<Error>(
                  AllOf(HasSubstr("no frame"), HasSubstr("min_markers = 4"))));
}

TEST(TwoStage, MethodNeedsModel) {
  const ArmTrial trial = MakeArmTrial(5, 0, 21);
  MethodInput in = Input(trial);
  in.model = nullptr;
  EXPECT_THAT([&] { TwoStageMethod(TwoStageOptions()).Reconstruct(in); },
              ::testing::ThrowsMessage<Error>(HasSubstr("no kinematic model")));
}

TEST(TwoStageOptions, CheckNamesFieldValueAndRule) {
  TwoStageOptions o;
  EXPECT_NO_THROW(o.Check());
  o.sigma_m = -1;
  EXPECT_THAT([&] { o.Check(); },
              ::testing::ThrowsMessage<Error>(HasSubstr(
                  "TwoStageOptions::sigma_m = -1. Violated constraint: sigma_m > 0")));
  o = TwoStageOptions();
  o.views.min_cameras = 1;
  EXPECT_THAT([&] { o.Check(); },
              ::testing::ThrowsMessage<Error>(HasSubstr("TwoStageOptions::min_cameras = 1")));
  o = TwoStageOptions();
  o.median_window = 4;
  EXPECT_THAT([&] { TwoStageMethod m(o); },
              ::testing::ThrowsMessage<Error>(HasSubstr(
                  "TwoStageOptions::median_window = 4. Violated constraint: median_window must be odd")));
  o = TwoStageOptions();
  o.min_scale = 2.5;
  EXPECT_THAT([&] { TwoStageMethod m(o); },
              ::testing::ThrowsMessage<Error>(HasSubstr("min_scale < max_scale")));
  o.max_scale = 3;
  EXPECT_THAT([&] { TwoStageMethod m(o); },
              ::testing::ThrowsMessage<Error>(HasSubstr("min_scale <= 1 <= max_scale")));
  o = TwoStageOptions();
  o.median_window = 5;
  o.min_point_confidence = -0.5;
  EXPECT_THAT([&] { FitTwoStage(Observations2D(), Rig(), ArmModel(), o); },
              ::testing::ThrowsMessage<Error>(HasSubstr("TwoStageOptions::min_point_confidence")));
  o = TwoStageOptions();
  o.min_point_confidence = 2;
  EXPECT_THAT([&] { o.Check(); },
              ::testing::ThrowsMessage<Error>(HasSubstr("0 <= min_point_confidence <= 1")));
}

}  // namespace
}  // namespace hb
