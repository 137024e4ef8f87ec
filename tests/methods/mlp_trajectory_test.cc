// The MLP trajectory of the `end_to_end` method (paper F.1, F.5) on the shipped
// model: a smooth trajectory within the limits of a scaled subject, projected
// exactly through the 8-camera ring rig of ring_scene.h.
#include "methods/mlp_trajectory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "core/error.h"
#include "core/marker_map.h"
#include "core/random.h"
#include "methods/model_fit.h"
#include "methods/reprojection_objective.h"
#include "tests/methods/ring_scene.h"
#include "tests/testing.h"
#include "tests/methods/arm_model.h"

namespace hb {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

const KinematicModel& Model() { return testing::ShippedArmModel(); }

struct Data {
  Rig rig;
  Observations2D observations;
  ModelFit truth;
  MarkerPoints truth_markers;  // [T*M x 3]
};

// A smooth motion inside the limits: every limited coordinate oscillates
// around the middle of its range with a quarter of the range, the root
// sways a few centimetres and degrees. Scaled subject, zero offsets.
Data MakeData(int num_frames) {
  const KinematicModel& model = Model();
  const int Q = model.num_coordinates();
  Data d;
  d.truth.coordinates.resize(num_frames, Q);
  const Eigen::VectorXd neutral = model.NeutralCoordinates();
  for (int t = 0; t < num_frames; ++t) {
    const double s = t / 30.0;  // seconds at 30 fps
    for (int i = 0; i < Q; ++i) {
      const Coordinate& c = model.coordinates()[i];
      const double wave = std::sin(2 * M_PI * 0.6 * s + 0.7 * i);
      if (c.limited) {
        d.truth.coordinates(t, i) = 0.5 * (c.lower + c.upper) + 0.25 * (c.upper - c.lower) * wave;
      } else if (c.unit == CoordinateUnit::kMetre) {
        d.truth.coordinates(t, i) = neutral[i] + 0.03 * wave;
      } else {
        d.truth.coordinates(t, i) = neutral[i] + 0.1 * wave;
      }
    }
  }
  d.truth.scales.resize(model.num_scales());
  d.truth.scales << 1.05, 0.96, 0.97, 1.04, 1.03;
  d.truth.offsets = model.ZeroOffsets();
  d.truth.frame_status.assign(num_frames, PointStatus::kValid);
  d.truth_markers = model.MarkersBatch(d.truth.coordinates, d.truth.scales, d.truth.offsets);
  const int M = model.num_markers();
  const Eigen::Vector3d target = d.truth_markers.topRows(M).colwise().mean().transpose();
  d.rig = testing::RingRig(target);
  const KeypointSet& keypoints = KeypointSet::ArmHand28();
  const std::vector<int> marker = MarkerIndexForKeypoints(model, keypoints);
  d.observations = Observations2D(num_frames, static_cast<int>(d.rig.size()), keypoints, 30);
  for (int t = 0; t < num_frames; ++t)
    for (int c = 0; c < static_cast<int>(d.rig.size()); ++c)
      for (int j = 0; j < keypoints.size(); ++j) {
        const Eigen::Vector3d x = d.truth_markers.row(t * M + marker[j]).transpose();
        const Eigen::Vector2d p = d.rig[c].Project(x);
        d.observations.Set(t, c, j, p[0], p[1], 0.6 + 0.4 * ((t + c + j) % 3) / 2.0);
      }
  return d;
}

// The truth moved by a constant offset per coordinate (inside the limits),
// unit scales, zero offsets: what a two-stage init might look like.
ModelFit PerturbedInit(const Data& d) {
  const KinematicModel& model = Model();
  ModelFit init = d.truth;
  for (int i = 0; i < model.num_coordinates(); ++i) {
    const Coordinate& c = model.coordinates()[i];
    const double shift = (i % 2 ? 1 : -1) * (c.unit == CoordinateUnit::kMetre ? 0.01 : 0.05);
    for (int t = 0; t < init.coordinates.rows(); ++t) {
      double& q = init.coordinates(t, i);
      q += shift;
      if (c.limited) q = std::clamp(q, c.lower, c.upper);
    }
  }
  init.scales = model.UnitScales();
  return init;
}

double MeanMarkerErrorM(const ModelFit& fit, const MarkerPoints& truth_markers) {
  const MarkerPoints markers = Model().MarkersBatch(fit.coordinates, fit.scales, fit.offsets);
  return (markers - truth_markers).rowwise().norm().mean();
}

MlpTrajectoryOptions SmallOptions() {
  MlpTrajectoryOptions o;
  o.hidden_widths = {32, 32};
  o.encoding_frequencies = 6;
  o.iterations = 400;
  o.pretrain_iterations = 400;
  o.learning_rate_initial = 3e-3;
  o.learning_rate_final = 3e-5;
  return o;
}

TEST(MlpTrajectory, PrescaledTimeAndPositionalEncoding) {
  const Eigen::VectorXd tau = PrescaledTime({2.0, 2.5, 3.0});
  EXPECT_DOUBLE_EQ(tau[0], 0);
  EXPECT_DOUBLE_EQ(tau[1], M_PI / 2);
  EXPECT_DOUBLE_EQ(tau[2], M_PI);
  // L = 3 over 9 frames: w_max = (9 - 1) / 2 = 4, geometric: 1, 2, 4.
  const Eigen::VectorXd w = EncodingFrequencies(3, 9);
  ASSERT_EQ(w.size(), 3);
  EXPECT_DOUBLE_EQ(w[0], 1);
  EXPECT_DOUBLE_EQ(w[1], 2);
  EXPECT_DOUBLE_EQ(w[2], 4);
  EXPECT_DOUBLE_EQ(EncodingFrequencies(1, 900)[0], 1);
  // Few frames: w_max is at least 1 (all frequencies 1).
  EXPECT_DOUBLE_EQ(EncodingFrequencies(4, 2)[3], 1);
  const Eigen::MatrixXd e = PositionalEncoding(tau, w);
  ASSERT_EQ(e.rows(), 6);
  ASSERT_EQ(e.cols(), 3);
  // Column t = (sin w0 tau, cos w0 tau, sin w1 tau, ...); at tau = pi/2:
  // sin(pi/2) = 1, cos(pi/2) = 0, sin(pi) = 0, cos(pi) = -1, sin(2 pi) = 0, cos(2 pi) = 1.
  const double expected[6] = {1, 0, 0, -1, 0, 1};
  for (int r = 0; r < 6; ++r) EXPECT_NEAR(e(r, 1), expected[r], 1e-15) << r;
  EXPECT_DOUBLE_EQ(e(0, 2), std::sin(M_PI));
  EXPECT_DOUBLE_EQ(e(5, 2), std::cos(4 * M_PI));
  EXPECT_THAT([] { PrescaledTime({1.0}); }, ::testing::ThrowsMessage<Error>(HasSubstr("at least 2")));
  EXPECT_THAT([] { PrescaledTime({1.0, 1.0}); },
              ::testing::ThrowsMessage<Error>(HasSubstr("timestamps must increase")));
}

TEST(MlpTrajectory, LearningRateEndpoints) {
  EXPECT_DOUBLE_EQ(LearningRate(1e-4, 1e-7, 0, 40000), 1e-4);
  EXPECT_NEAR(LearningRate(1e-4, 1e-7, 39999, 40000), 1e-7, 1e-7 * 1e-12);
  // Exponential: the middle iteration of an odd count gets the geometric mean.
  EXPECT_NEAR(LearningRate(1e-4, 1e-7, 20000, 40001), std::sqrt(1e-4 * 1e-7), 1e-17);
  // Monotone decay.
  EXPECT_LT(LearningRate(1e-4, 1e-7, 101, 1000), LearningRate(1e-4, 1e-7, 100, 1000));
  EXPECT_DOUBLE_EQ(LearningRate(1e-3, 1e-5, 0, 1), 1e-3);
}

TEST(MlpTrajectory, AdamWStepMatchesHandComputedSteps) {
  MlpTrajectoryOptions o;  // beta1 0.8, beta2 0.999, eps 1e-8, weight decay 1e-5
  o.weight_decay = 0.01;   // large enough to show in the numbers
  Eigen::VectorXd x(2), mask(2), g(2);
  x << 1.0, -2.0;
  mask << 1, 0;  // decay on x0 only
  g << 0.5, -0.1;
  AdamWState state;
  const double lr = 0.1;
  AdamWStep(g, mask, lr, o, &state, &x);
  // Step 1: m^ = g, v^ = g^2, so the Adam direction is g / (|g| + eps).
  const double x0 = 1.0 - lr * (0.5 / (0.5 + 1e-8) + 0.01 * 1.0);
  const double x1 = -2.0 - lr * (-0.1 / (0.1 + 1e-8));
  EXPECT_DOUBLE_EQ(x[0], x0);
  EXPECT_DOUBLE_EQ(x[1], x1);
  EXPECT_EQ(state.step, 1);
  // Step 2 with another gradient, written out from the moment recursions.
  Eigen::VectorXd g2(2);
  g2 << -0.2, 0.3;
  AdamWStep(g2, mask, lr, o, &state, &x);
  const double m0 = 0.8 * 0.2 * 0.5 + 0.2 * -0.2, m1 = 0.8 * 0.2 * -0.1 + 0.2 * 0.3;
  const double v0 = 0.999 * 0.001 * 0.25 + 0.001 * 0.04, v1 = 0.999 * 0.001 * 0.01 + 0.001 * 0.09;
  const double c1 = 1 - 0.8 * 0.8, c2 = 1 - 0.999 * 0.999;
  EXPECT_NEAR(x[0], x0 - lr * ((m0 / c1) / (std::sqrt(v0 / c2) + 1e-8) + 0.01 * x0), 1e-15);
  EXPECT_NEAR(x[1], x1 - lr * ((m1 / c1) / (std::sqrt(v1 / c2) + 1e-8)), 1e-15);
}

// Analytic gradient of the objective (network weights of every layer, biases,
// scales, offsets) against central differences of EvaluateReprojectionObjective.
TEST(MlpTrajectory, GradientMatchesFiniteDifferencesOfTheObjective) {
  const Data d = MakeData(8);
  ModelFit init = PerturbedInit(d);
  // Non-zero offsets so that L_beta's gradient shows.
  Rng rng(11);
  for (int m = 0; m < init.offsets.rows(); ++m)
    for (int k = 0; k < 3; ++k) init.offsets(m, k) = 0.003 * rng.Normal();
  ReprojectionObjectiveOptions objective;
  objective.huber_px = 20;  // both Huber branches occur (errors from a few px to ~100 px)
  MlpTrajectoryOptions options = SmallOptions();
  options.hidden_widths = {12, 10};
  options.encoding_frequencies = 3;
  MlpTrajectoryProblem problem(d.observations, d.rig, Model(), init, objective, options, 5);
  // Pretrain briefly so the network is at a typical (non-initial) point.
  problem.Optimize(true, 30);

  Eigen::VectorXd gradient;
  const double value = problem.Objective(&gradient);
  const double reference =
      EvaluateReprojectionObjective(d.observations, d.rig, Model(), problem.Fit(), objective).total;
  EXPECT_NEAR(value, reference, 1e-12 * reference);  // same sums, different order
  EXPECT_GT(reference, 0);

  const Eigen::VectorXd x = problem.parameters();
  const Mlp& mlp = problem.mlp();
  const int P = problem.num_network_parameters();
  const int G = Model().num_scales();
  std::vector<int> indices;
  for (int l = 0; l < mlp.num_layers(); ++l) {
    for (int i = 0; i < 6; ++i)
      indices.push_back(mlp.weight_offset(l) + (i * 37) % (mlp.bias_offset(l) - mlp.weight_offset(l)));
    for (int i = 0; i < 3; ++i) indices.push_back(mlp.bias_offset(l) + i);
  }
  for (int g = 0; g < G; ++g) indices.push_back(P + g);
  for (int i = 0; i < 12; ++i) indices.push_back(P + G + (i * 7) % (3 * Model().num_markers()));

  auto objective_at = [&](const Eigen::VectorXd& xi) {
    problem.set_parameters(xi);
    return EvaluateReprojectionObjective(d.observations, d.rig, Model(), problem.Fit(), objective)
        .total;
  };
  const double scale = gradient.cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 0);
  int nonzero = 0;
  bool any_different = false;
  for (int i : indices) {
    const double h = 1e-6 * std::max(1.0, std::abs(x[i]));
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    const double fd = (objective_at(xp) - objective_at(xm)) / (2 * h);
    // Central differences of a ~1e2 objective with h = 1e-6: error ~1e-8 relative to the largest entry.
    EXPECT_NEAR(gradient[i], fd, 1e-5 * scale + 1e-5 * std::abs(fd)) << "parameter " << i;
    nonzero += gradient[i] != 0;
    any_different |= gradient[i] != fd;
  }
  problem.set_parameters(x);
  EXPECT_GT(nonzero, static_cast<int>(indices.size()) / 2);
  EXPECT_TRUE(any_different);  // the analytic gradient is not the finite difference itself
}

TEST(MlpTrajectory, JointAnglesStayWithinLimits) {
  const Data d = MakeData(20);
  const ModelFit init = PerturbedInit(d);
  MlpTrajectoryProblem problem(d.observations, d.rig, Model(), init, {}, SmallOptions(), 3);
  // Wild parameters: outputs far into the sigmoid's tails.
  Eigen::VectorXd x = problem.parameters();
  Rng rng(2);
  for (int i = 0; i < problem.num_network_parameters(); ++i) x[i] = 50 * rng.Normal();
  problem.set_parameters(x);
  const CoordinateTrajectory q = problem.Coordinates();
  int at_or_near_limit = 0;
  for (int i = 0; i < Model().num_coordinates(); ++i) {
    const Coordinate& c = Model().coordinates()[i];
    if (!c.limited) continue;
    for (int t = 0; t < q.rows(); ++t) {
      EXPECT_GE(q(t, i), c.lower) << c.name << " frame " << t;
      EXPECT_LE(q(t, i), c.upper) << c.name << " frame " << t;
      at_or_near_limit += std::min(q(t, i) - c.lower, c.upper - q(t, i)) < 1e-3;
    }
  }
  EXPECT_GT(at_or_near_limit, 0);  // the test reached the tails
  EXPECT_TRUE(q.allFinite());
  // And after a fit.
  MlpTrajectoryOptions options = SmallOptions();
  options.iterations = 50;
  options.pretrain_iterations = 50;
  const ModelFit fit = FitMlpTrajectory(d.observations, d.rig, Model(), init, {}, options, 3);
  for (int i = 0; i < Model().num_coordinates(); ++i) {
    const Coordinate& c = Model().coordinates()[i];
    if (!c.limited) continue;
    EXPECT_GE(fit.coordinates.col(i).minCoeff(), c.lower) << c.name;
    EXPECT_LE(fit.coordinates.col(i).maxCoeff(), c.upper) << c.name;
  }
}

TEST(MlpTrajectory, NoiseFreeFitRecoversMarkersFromAPerturbedInit) {
  const Data d = MakeData(30);
  const ModelFit init = PerturbedInit(d);
  const ReprojectionObjectiveOptions objective;
  const double init_error = MeanMarkerErrorM(init, d.truth_markers);
  const double init_objective =
      EvaluateReprojectionObjective(d.observations, d.rig, Model(), init, objective).total;
  const ModelFit fit =
      FitMlpTrajectory(d.observations, d.rig, Model(), init, objective, SmallOptions(), 1);
  const double fit_objective =
      EvaluateReprojectionObjective(d.observations, d.rig, Model(), fit, objective).total;
  const double fit_error = MeanMarkerErrorM(fit, d.truth_markers);
  EXPECT_GT(init_error, 0.01);  // the init is centimetres off
  EXPECT_LT(fit_error, 0.003) << "init " << init_error;
  // 400 iterations of a first-order method: two orders of magnitude, not to zero.
  EXPECT_LT(fit_objective, 0.02 * init_objective);
  std::printf("marker error %.2f mm -> %.2f mm, objective %.4g -> %.4g\n", 1e3 * init_error,
              1e3 * fit_error, init_objective, fit_objective);
  EXPECT_LT(fit.summary.final_cost, fit.summary.initial_cost);
  EXPECT_DOUBLE_EQ(fit.summary.final_cost, fit_objective);
  EXPECT_EQ(fit.summary.iterations, SmallOptions().iterations);
  EXPECT_TRUE(fit.summary.converged);
  EXPECT_GT(fit.summary.seconds, 0);
  // Ulna and radius both set the forearm's length and trade off against each
  // other on one second of motion: 5 %; the other groups 3 %.
  for (int g = 0; g < Model().num_scales(); ++g) {
    const std::string& name = Model().scale_groups()[g].name;
    EXPECT_NEAR(fit.scales[g], d.truth.scales[g], name == "ulna" || name == "radius" ? 0.05 : 0.03)
        << name;
  }
  for (PointStatus s : fit.frame_status) EXPECT_EQ(s, PointStatus::kValid);
}

TEST(MlpTrajectory, FramesWithoutDetectionsAreInterpolated) {
  Data d = MakeData(12);
  for (int c = 0; c < d.observations.num_cameras(); ++c)
    for (int j = 0; j < d.observations.num_keypoints(); ++j) d.observations.SetMissing(5, c, j);
  ModelFit init = PerturbedInit(d);
  init.frame_status[5] = PointStatus::kFailed;
  init.coordinates.row(5).setConstant(std::numeric_limits<double>::quiet_NaN());
  MlpTrajectoryOptions options = SmallOptions();
  options.iterations = 20;
  options.pretrain_iterations = 20;
  const ModelFit fit = FitMlpTrajectory(d.observations, d.rig, Model(), init, {}, options, 1);
  EXPECT_EQ(fit.frame_status[5], PointStatus::kInterpolated);
  EXPECT_EQ(fit.frame_status[4], PointStatus::kValid);
  EXPECT_TRUE(fit.coordinates.allFinite());
}

TEST(MlpTrajectory, DeterministicForASeed) {
  const Data d = MakeData(10);
  const ModelFit init = PerturbedInit(d);
  MlpTrajectoryOptions options = SmallOptions();
  options.iterations = 30;
  options.pretrain_iterations = 30;
  const ModelFit a = FitMlpTrajectory(d.observations, d.rig, Model(), init, {}, options, 7);
  const ModelFit b = FitMlpTrajectory(d.observations, d.rig, Model(), init, {}, options, 7);
  const ModelFit c = FitMlpTrajectory(d.observations, d.rig, Model(), init, {}, options, 8);
  ASSERT_EQ(a.coordinates.size(), b.coordinates.size());
  EXPECT_EQ(std::memcmp(a.coordinates.data(), b.coordinates.data(), a.coordinates.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(a.scales.data(), b.scales.data(), a.scales.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(a.offsets.data(), b.offsets.data(), a.offsets.size() * sizeof(double)), 0);
  EXPECT_EQ(a.summary.final_cost, b.summary.final_cost);
  EXPECT_NE(std::memcmp(a.coordinates.data(), c.coordinates.data(), a.coordinates.size() * sizeof(double)), 0);
}

// The progress sink (core/plugins.h) hears every AdamW iteration of both
// stages, in order, with the loss of each; the fit is bit-identical to one
// without a sink.
TEST(MlpTrajectory, ProgressSinkHearsEveryIterationAndChangesNothing) {
  struct RecordingSink : ProgressSink {
    std::vector<std::tuple<std::string, int, int, double>> calls;
    void Report(std::string_view stage, int iteration, int max_iterations, double cost) override {
      calls.emplace_back(std::string(stage), iteration, max_iterations, cost);
    }
  };
  const Data d = MakeData(10);
  const ModelFit init = PerturbedInit(d);
  MlpTrajectoryOptions options = SmallOptions();
  options.iterations = 30;
  options.pretrain_iterations = 20;
  const ModelFit plain = FitMlpTrajectory(d.observations, d.rig, Model(), init, {}, options, 7);
  RecordingSink sink;
  const ModelFit told =
      FitMlpTrajectory(d.observations, d.rig, Model(), init, {}, options, 7, &sink);
  EXPECT_EQ(std::memcmp(plain.coordinates.data(), told.coordinates.data(),
                        plain.coordinates.size() * sizeof(double)),
            0);
  EXPECT_EQ(std::memcmp(plain.scales.data(), told.scales.data(), plain.scales.size() * sizeof(double)), 0);
  EXPECT_EQ(plain.summary.final_cost, told.summary.final_cost);
  ASSERT_EQ(sink.calls.size(), 50u);
  for (int k = 0; k < 50; ++k) {
    const auto& [stage, iteration, max_iterations, cost] = sink.calls[k];
    EXPECT_EQ(stage, k < 20 ? "mlp: pretraining" : "mlp: AdamW") << k;
    EXPECT_EQ(iteration, k < 20 ? k : k - 20);
    EXPECT_EQ(max_iterations, k < 20 ? 20 : 30);
    EXPECT_TRUE(std::isfinite(cost) && cost >= 0) << k;
  }
  // The objective the AdamW stage starts from is the fit's initial cost.
  EXPECT_DOUBLE_EQ(std::get<3>(sink.calls[20]), told.summary.initial_cost);
}

TEST(MlpTrajectoryOptions, CheckNamesFieldValueAndRule) {
  EXPECT_NO_THROW(MlpTrajectoryOptions().Check());
  EXPECT_NO_THROW(MlpTrajectoryOptions::PaperPreset().Check());
  const MlpTrajectoryOptions paper = MlpTrajectoryOptions::PaperPreset();
  EXPECT_EQ(paper.hidden_widths, (std::vector<int>{128, 256, 512, 1024, 2048, 2048, 4096}));
  EXPECT_EQ(paper.iterations, 40000);
  EXPECT_EQ(paper.learning_rate_initial, 1e-4);
  EXPECT_EQ(paper.learning_rate_final, 1e-7);
  EXPECT_EQ(paper.encoding_frequencies, 17);
  auto expect_error = [](MlpTrajectoryOptions o, const std::string& field_and_value,
                         const std::string& rule) {
    EXPECT_THAT([&] { o.Check(); },
                ::testing::ThrowsMessage<Error>(AllOf(
                    HasSubstr("MlpTrajectoryOptions::" + field_and_value),
                    HasSubstr("Violated constraint: " + rule))));
  };
  MlpTrajectoryOptions o;
  o.beta1 = 1;
  expect_error(o, "beta1 = 1", "0 <= beta1 < 1");
  o = {};
  o.hidden_widths = {64, 0};
  expect_error(o, "hidden_widths", "hidden_widths >= 1");
  o = {};
  o.encoding_frequencies = 0;
  expect_error(o, "encoding_frequencies = 0", "1 <= encoding_frequencies <= 64");
  o = {};
  o.learning_rate_final = 0;
  expect_error(o, "learning_rate_final = 0", "learning_rate_final > 0");
  o = {};
  // At least one AdamW iteration on the objective (the end_to_end plugin's
  // rule, now the struct's own: the plugin reaches these fields directly).
  o.iterations = 0;
  expect_error(o, "iterations = 0", "iterations >= 1");
  o = {};
  o.weight_decay = -1e-5;
  expect_error(o, "weight_decay = -1e-05", "weight_decay >= 0");
}

TEST(MlpTrajectory, BadInputIsAnError) {
  const Data d = MakeData(6);
  ModelFit init = PerturbedInit(d);
  const MlpTrajectoryOptions options = SmallOptions();
  ModelFit short_init = init;
  short_init.coordinates.conservativeResize(4, Eigen::NoChange);
  EXPECT_THAT([&] { FitMlpTrajectory(d.observations, d.rig, Model(), short_init, {}, options, 1); },
              ::testing::ThrowsMessage<Error>(HasSubstr("expected 6 frames x 34 coordinates")));
  ModelFit failed = init;
  failed.frame_status.assign(6, PointStatus::kFailed);
  EXPECT_THAT([&] { FitMlpTrajectory(d.observations, d.rig, Model(), failed, {}, options, 1); },
              ::testing::ThrowsMessage<Error>(HasSubstr("no usable frame")));
  EXPECT_THAT([&] { FitMlpTrajectory(d.observations, d.rig.Without(0), Model(), init, {}, options, 1); },
              ::testing::ThrowsMessage<Error>(HasSubstr("the rig has 7")));
  MlpTrajectoryOptions bad = options;
  bad.beta2 = -0.5;
  EXPECT_THAT([&] { FitMlpTrajectory(d.observations, d.rig, Model(), init, {}, bad, 1); },
              ::testing::ThrowsMessage<Error>(HasSubstr("MlpTrajectoryOptions::beta2 = -0.5")));
  bad = options;
  bad.hidden_widths = {16, 0};  // an error, not an abort in the network's constructor
  EXPECT_THAT([&] { FitMlpTrajectory(d.observations, d.rig, Model(), init, {}, bad, 1); },
              ::testing::ThrowsMessage<Error>(HasSubstr("MlpTrajectoryOptions::hidden_widths")));
  ReprojectionObjectiveOptions bad_objective;
  bad_objective.huber_px = 0;
  EXPECT_THAT(
      [&] { FitMlpTrajectory(d.observations, d.rig, Model(), init, bad_objective, options, 1); },
      ::testing::ThrowsMessage<Error>(HasSubstr("huber_px = 0")));
}

}  // namespace
}  // namespace hb
