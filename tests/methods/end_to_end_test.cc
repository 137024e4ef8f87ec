// The B-spline end-to-end fit on synthetic data made here: the shipped arm +
// hand model, a smooth trajectory inside the joint limits, a scaled subject,
// exact (or noisy) projections through the 8-camera ring rig.
#include "methods/end_to_end.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <tuple>

#include "core/config.h"
#include "core/error.h"
#include "core/marker_map.h"
#include "core/registry.h"
#include "methods/reprojection_objective.h"
#include "methods/two_stage.h"
#include "tests/methods/arm_model.h"
#include "tests/methods/ring_scene.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::AllOf;
using ::testing::AnyOf;
using ::testing::Eq;
using ::testing::HasSubstr;
using ::testing::Not;
using hb::testing::ErrorOf;

const KinematicModel& Model() { return testing::ShippedArmModel(); }

// Sinusoids around a mid-range pose, inside the limits.
CoordinateTrajectory SmoothTrajectory(const KinematicModel& model, int num_frames, double fps) {
  const Eigen::VectorXd neutral = model.NeutralCoordinates();
  CoordinateTrajectory q(num_frames, model.num_coordinates());
  for (int i = 0; i < model.num_coordinates(); ++i) {
    const Coordinate& c = model.coordinates()[i];
    double centre = neutral[i], amplitude = i < 3 ? 0.02 : 0.05;
    if (c.limited) {
      const double range = c.upper - c.lower;
      centre = std::min(std::max(neutral[i], c.lower + 0.3 * range), c.upper - 0.3 * range);
      amplitude = 0.15 * range;
    }
    for (int t = 0; t < num_frames; ++t)
      q(t, i) = centre + amplitude * std::sin(2 * M_PI * (0.2 + 0.02 * i) * t / fps + i);
  }
  return q;
}

struct Synthetic {
  Rig rig;
  Observations2D observations;
  CoordinateTrajectory coordinates;
  Eigen::VectorXd scales;
  MarkerPoints offsets;
  MarkerPoints markers;  // [T*M x 3] truth
};

Synthetic MakeSynthetic(int num_frames, double noise_px, bool with_offsets, uint32_t seed = 3) {
  const KinematicModel& model = Model();
  Synthetic s;
  const double fps = 30;
  s.coordinates = SmoothTrajectory(model, num_frames, fps);
  s.scales = Eigen::VectorXd(5);
  s.scales << 1.04, 0.97, 1.02, 0.96, 1.03;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  s.offsets = model.ZeroOffsets();
  if (with_offsets)
    for (int m = 0; m < model.num_markers(); ++m)
      for (int k = 0; k < 3; ++k) s.offsets(m, k) = 0.002 * n(rng);
  s.markers = model.MarkersBatch(s.coordinates, s.scales, s.offsets);
  const int M = model.num_markers();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int m = 0; m < M; ++m) centroid += s.markers.row(m).transpose() / M;
  s.rig = testing::RingRig(centroid);
  s.observations = Observations2D(num_frames, 8, KeypointSet::ArmHand28(), fps);
  for (int t = 0; t < num_frames; ++t)
    for (int c = 0; c < 8; ++c)
      for (int j = 0; j < M; ++j) {
        const Eigen::Vector2d p = s.rig[c].Project(s.markers.row(t * M + j).transpose());
        s.observations.Set(t, c, j, p.x() + noise_px * n(rng), p.y() + noise_px * n(rng),
                           0.6 + 0.4 * u(rng));
      }
  return s;
}

// The truth with a slow drift, per-frame jitter (like a per-frame IK) and
// wrong scales: what the two-stage fit might hand over.
ModelFit PerturbedInit(const Synthetic& s, double jitter_rad, uint32_t seed = 8) {
  const KinematicModel& model = Model();
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  ModelFit init;
  init.coordinates = s.coordinates;
  for (int t = 0; t < init.coordinates.rows(); ++t)
    for (int i = 0; i < model.num_coordinates(); ++i) {
      const double scale = i < 3 ? 0.1 : 1;  // metres for the root position
      init.coordinates(t, i) += scale * (0.04 * std::sin(0.1 * t + i) + jitter_rad * n(rng));
      const Coordinate& c = model.coordinates()[i];
      if (c.limited) init.coordinates(t, i) = std::min(std::max(init.coordinates(t, i), c.lower), c.upper);
    }
  init.scales = s.scales.cwiseProduct(Eigen::VectorXd::Constant(5, 1.0) +
                                      0.03 * Eigen::VectorXd::LinSpaced(5, -1, 1));
  init.offsets = model.ZeroOffsets();
  init.frame_status.assign(init.coordinates.rows(), PointStatus::kValid);
  return init;
}

// Mean and max 3D marker error of a fit against the truth, metres.
std::pair<double, double> MarkerError(const ModelFit& fit, const Synthetic& s) {
  const MarkerPoints markers = Model().MarkersBatch(fit.coordinates, fit.scales, fit.offsets);
  const Eigen::VectorXd e = (markers - s.markers).rowwise().norm();
  return {e.mean(), e.maxCoeff()};
}

ModelFit Fit(const Synthetic& s, const ModelFit& init, BSplineTrajectoryOptions options = {}) {
  return FitBSplineTrajectory(s.observations, s.rig, Model(), init, ReprojectionObjectiveOptions(),
                              options);
}

TEST(CoordinateGroups, ChainsOfTheShippedModel) {
  const std::vector<std::vector<int>> groups = CoordinateGroups(Model());
  ASSERT_EQ(groups.size(), 6u);  // root + arm, thumb, index, middle, ring, little
  EXPECT_EQ(groups[0].size(), 13u);
  EXPECT_EQ(groups[1].size(), 5u);
  for (size_t g = 2; g < 6; ++g) EXPECT_EQ(groups[g].size(), 4u) << g;
  EXPECT_EQ(Model().coordinates()[groups[1][0]].name, "thumb_cmc_flexion");
}

// The solver's residuals, gradient and Jacobian against finite differences,
// its cost against the objective, and the compressed rows against the plain.
TEST(BSplineProblem, DerivativesMatchFiniteDifferences) {
  const Synthetic s = MakeSynthetic(6, 4, true);
  const KinematicModel& model = Model();
  const UniformCubicBSpline spline = TrialSpline(s.observations.timestamps_s(), 2);
  ASSERT_EQ(spline.num_control_points(), 6);
  std::vector<bool> use(6, true);
  const ModelFit init = PerturbedInit(s, 0.01);
  const SplineControlPoints control = spline.Fit(s.observations.timestamps_s(), init.coordinates, use, 0);
  ReprojectionObjectiveOptions objective;
  objective.huber_px = 3;  // errors on both sides of the threshold
  Eigen::VectorXd x;
  const BSplineProblemEvaluation plain = EvaluateBSplineProblem(
      s.observations, s.rig, model, spline, control, init.scales, s.offsets, objective, false, &x, nullptr);
  const BSplineProblemEvaluation packed = EvaluateBSplineProblem(
      s.observations, s.rig, model, spline, control, init.scales, s.offsets, objective, true, nullptr, nullptr);
  ASSERT_EQ(plain.num_parameters, 6 * 34 + 5 + 28 * 3);

  // Cost = the objective of the spline's trajectory.
  ModelFit fit;
  fit.coordinates = spline.EvaluateAll(control, s.observations.timestamps_s());
  fit.scales = init.scales;
  fit.offsets = s.offsets;
  fit.frame_status.assign(6, PointStatus::kValid);
  const ReprojectionObjectiveValue value =
      EvaluateReprojectionObjective(s.observations, s.rig, model, fit, objective);
  EXPECT_NEAR(plain.cost, value.total, 1e-12 * value.total);
  EXPECT_NEAR(packed.cost, value.total, 1e-12 * value.total);

  // Compressed rows: same gradient and Gauss-Newton matrix.
  const Eigen::MatrixXd jtj = plain.jacobian.transpose() * plain.jacobian;
  const Eigen::MatrixXd jtj_packed = packed.jacobian.transpose() * packed.jacobian;
  EXPECT_LT((jtj - jtj_packed).cwiseAbs().maxCoeff(), 1e-10 * jtj.cwiseAbs().maxCoeff());
  EXPECT_LT((plain.gradient - packed.gradient).cwiseAbs().maxCoeff(),
            1e-10 * plain.gradient.cwiseAbs().maxCoeff());
  EXPECT_LT(packed.jacobian.rows(), plain.jacobian.rows() / 3);

  // Central differences of the plain residuals and of the cost.
  const double h = 1e-6;
  Eigen::MatrixXd fd_jacobian(plain.residuals.size(), x.size());
  Eigen::VectorXd fd_gradient(x.size());
  for (int i = 0; i < x.size(); ++i) {
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    const BSplineProblemEvaluation ep = EvaluateBSplineProblem(
        s.observations, s.rig, model, spline, control, init.scales, s.offsets, objective, false, nullptr, &xp);
    const BSplineProblemEvaluation em = EvaluateBSplineProblem(
        s.observations, s.rig, model, spline, control, init.scales, s.offsets, objective, false, nullptr, &xm);
    fd_jacobian.col(i) = (ep.residuals - em.residuals) / (2 * h);
    fd_gradient[i] = (ep.cost - em.cost) / (2 * h);
  }
  // Central differences: ~1e-8 relative error at h = 1e-6 (curvature of the
  // kinematics and projection), far below any real Jacobian mistake.
  EXPECT_LT((fd_jacobian - plain.jacobian).cwiseAbs().maxCoeff(),
            1e-6 * plain.jacobian.cwiseAbs().maxCoeff());
  EXPECT_LT((fd_gradient - plain.gradient).cwiseAbs().maxCoeff(),
            1e-6 * plain.gradient.cwiseAbs().maxCoeff());
  EXPECT_NE(fd_gradient[0], plain.gradient[0]);
}

TEST(FitBSplineTrajectory, NoiseFreeRecovery) {
  const Synthetic s = MakeSynthetic(30, 0, false);
  const ModelFit init = PerturbedInit(s, 0.01);
  // Without noise the cost goes to 0 and keeps dropping by large factors per
  // iteration: more than the default 30 iterations to meet the tolerance.
  BSplineTrajectoryOptions options;
  options.max_iterations = 100;
  const ModelFit fit = Fit(s, init, options);
  const auto [mean_m, max_m] = MarkerError(fit, s);
  EXPECT_LT(max_m, 1e-3) << fit.summary.message;
  EXPECT_LT(MarkerError(init, s).first, 0.1);  // the init was not already right
  EXPECT_GT(MarkerError(init, s).first, 10 * mean_m);
  for (int g = 0; g < 5; ++g) EXPECT_NEAR(fit.scales[g], s.scales[g], 0.01) << g;
  for (PointStatus st : fit.frame_status) EXPECT_EQ(st, PointStatus::kValid);
  EXPECT_TRUE(fit.summary.converged) << fit.summary.message;
  EXPECT_LT(fit.summary.final_cost, 1e-3 * fit.summary.initial_cost);
}

TEST(FitBSplineTrajectory, FinalCostEqualsObjective) {
  const Synthetic s = MakeSynthetic(20, 3, true);
  const ModelFit init = PerturbedInit(s, 0.02);
  const ModelFit fit = Fit(s, init);
  const ReprojectionObjectiveValue value = EvaluateReprojectionObjective(
      s.observations, s.rig, Model(), fit, ReprojectionObjectiveOptions());
  EXPECT_NEAR(fit.summary.final_cost, value.total, 1e-9 * value.total);
  EXPECT_GT(fit.summary.iterations, 0);
  EXPECT_LT(fit.summary.final_cost, fit.summary.initial_cost);
}

TEST(FitBSplineTrajectory, NoisyDetectionsImproveOnTheInitialisation) {
  const Synthetic s = MakeSynthetic(60, 3, true, 17);
  const ModelFit init = PerturbedInit(s, 0.03, 4);
  const ModelFit fit = Fit(s, init);
  const double init_error = MarkerError(init, s).first;
  const double fit_error = MarkerError(fit, s).first;
  EXPECT_LT(fit_error, 0.5 * init_error);
  // 3 px on ~1500 px focal length at 1.7 m, 8 views, a smooth trajectory:
  // a few millimetres at most.
  EXPECT_LT(fit_error, 5e-3) << fit.summary.message;
}

TEST(FitBSplineTrajectory, BitIdenticalTwice) {
  const Synthetic s = MakeSynthetic(20, 3, true);
  const ModelFit init = PerturbedInit(s, 0.02);
  const ModelFit a = Fit(s, init);
  const ModelFit b = Fit(s, init);
  ASSERT_EQ(a.coordinates.size(), b.coordinates.size());
  EXPECT_EQ(std::memcmp(a.coordinates.data(), b.coordinates.data(), a.coordinates.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(a.scales.data(), b.scales.data(), a.scales.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(a.offsets.data(), b.offsets.data(), a.offsets.size() * sizeof(double)), 0);
  EXPECT_EQ(a.summary.final_cost, b.summary.final_cost);
}

TEST(FitBSplineTrajectory, JointLimitsHold) {
  Synthetic s = MakeSynthetic(20, 3, false);
  ModelFit init = PerturbedInit(s, 0.02);
  const ModelFit fit = Fit(s, init);
  for (int i = 0; i < Model().num_coordinates(); ++i) {
    const Coordinate& c = Model().coordinates()[i];
    if (!c.limited) continue;
    EXPECT_GE(fit.coordinates.col(i).minCoeff(), c.lower) << c.name;
    EXPECT_LE(fit.coordinates.col(i).maxCoeff(), c.upper) << c.name;
  }
}

TEST(FitBSplineTrajectory, FramesWithoutDetectionsAreInterpolated) {
  Synthetic s = MakeSynthetic(24, 1, false);
  for (int t = 10; t < 13; ++t)
    for (int c = 0; c < 8; ++c)
      for (int j = 0; j < 28; ++j) s.observations.SetMissing(t, c, j);
  // From this deliberately poor start (a drift of 0.04 rad on every
  // coordinate, wrong scales) the solve needs more than the default 20
  // iterations, which are sized for the two-stage initialisation.
  BSplineTrajectoryOptions options;
  options.max_iterations = 100;
  const ModelFit fit = Fit(s, PerturbedInit(s, 0.01), options);
  for (int t = 0; t < 24; ++t) {
    EXPECT_EQ(fit.frame_status[t], t >= 10 && t < 13 ? PointStatus::kInterpolated : PointStatus::kValid) << t;
    EXPECT_TRUE(fit.coordinates.row(t).allFinite()) << t;
  }
  // The gap is bridged by the spline: a few millimetres from the truth.
  EXPECT_LT(MarkerError(fit, s).second, 0.01);
}

TEST(FitBSplineTrajectory, CameraWithoutDetections) {
  Synthetic s = MakeSynthetic(20, 0, false);
  for (int t = 0; t < 20; ++t)
    for (int j = 0; j < 28; ++j) s.observations.SetMissing(t, 3, j);
  BSplineTrajectoryOptions options;
  options.max_iterations = 100;  // a poor start, as above
  const ModelFit fit = Fit(s, PerturbedInit(s, 0.01), options);
  EXPECT_LT(MarkerError(fit, s).second, 1e-3);
  for (PointStatus st : fit.frame_status) EXPECT_EQ(st, PointStatus::kValid);
}

TEST(FitBSplineTrajectory, InitialFailedFramesAreSkipped) {
  Synthetic s = MakeSynthetic(20, 0, false);
  ModelFit init = PerturbedInit(s, 0.01);
  for (int t = 0; t < 5; ++t) {
    init.frame_status[t] = PointStatus::kFailed;
    init.coordinates.row(t).setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  const ModelFit fit = Fit(s, init);
  EXPECT_TRUE(fit.coordinates.allFinite());
  EXPECT_LT(MarkerError(fit, s).second, 1e-3) << fit.summary.message;
}

// Windows (window_frames): a 60-frame trial in windows of 30 frames is one
// spline whose windows continue each other, fitted about as well as in one
// problem, bit-identical twice, with the subject fitted on a sample spread
// over the trial (one range in the middle of each window).
TEST(FitBSplineTrajectory, WindowsFitOneCurve) {
  const Synthetic s = MakeSynthetic(60, 1, true);
  const ModelFit init = PerturbedInit(s, 0.01);
  BSplineTrajectoryOptions whole_options;
  whole_options.max_iterations = 100;
  const ModelFit whole = Fit(s, init, whole_options);
  BSplineTrajectoryOptions options = whole_options;
  options.window_frames = 30;
  options.window_overlap_frames = 10;
  const ModelFit windows = Fit(s, init, options);
  EXPECT_THAT(windows.summary.message,
              HasSubstr("the subject fitted on a sample of 3 ranges spread over the trial, then 3 "
                        "windows (sample and windows: 0 not converged)"));
  EXPECT_TRUE(windows.summary.converged) << windows.summary.message;
  for (int t = 0; t < 60; ++t) EXPECT_EQ(windows.frame_status[t], PointStatus::kValid) << t;
  // 1 px noise: about a millimetre, in windows as in one problem.
  EXPECT_LT(MarkerError(windows, s).first, 2e-3) << windows.summary.message;
  EXPECT_LT(MarkerError(windows, s).first, 1.5 * MarkerError(whole, s).first);
  // The curve is continuous over the window joins: no jump between frames
  // larger than the motion's own (the truth's largest frame-to-frame change).
  const double truth_step = (s.coordinates.bottomRows(59) - s.coordinates.topRows(59)).cwiseAbs().maxCoeff();
  const double fit_step =
      (windows.coordinates.bottomRows(59) - windows.coordinates.topRows(59)).cwiseAbs().maxCoeff();
  EXPECT_LT(fit_step, 1.5 * truth_step + 0.01);
  // The costs are the whole trial's objective.
  EXPECT_NEAR(windows.summary.final_cost,
              EvaluateReprojectionObjective(s.observations, s.rig, Model(), windows, {}).total,
              1e-12 * windows.summary.final_cost);
  const ModelFit again = Fit(s, init, options);
  EXPECT_EQ(std::memcmp(windows.coordinates.data(), again.coordinates.data(),
                        windows.coordinates.size() * sizeof(double)),
            0);
  // A trial no longer than a window is one problem.
  options.window_frames = 60;
  EXPECT_THAT(Fit(s, init, options).summary.message, Not(HasSubstr("windows")));
  // The bound applies to a window: over it as one problem, within it in windows.
  options = whole_options;
  options.max_memory_gb = 0.8 * 60 * 28 * kBSplineBytesPerBlock / 1e9;
  EXPECT_THAT(ErrorOf([&] { Fit(s, init, options); }), HasSubstr("window_frames"));
  options.window_frames = 20;
  options.window_overlap_frames = 10;
  EXPECT_NO_THROW(Fit(s, init, options));
  // Windows too short for their overlap.
  options.window_frames = 12;
  EXPECT_THAT(ErrorOf([&] { options.Check(); }), HasSubstr("window_overlap_frames"));
}


// A progress sink hears the Levenberg-Marquardt iterations of every solve
// (in windows, named by window) and changes nothing.
TEST(FitBSplineTrajectory, ProgressSinkHearsTheIterationsAndChangesNothing) {
  struct RecordingSink : ProgressSink {
    std::vector<std::tuple<std::string, int, int, double>> calls;
    void Report(std::string_view stage, int iteration, int max_iterations, double cost) override {
      calls.emplace_back(std::string(stage), iteration, max_iterations, cost);
    }
  };
  const Synthetic s = MakeSynthetic(40, 1, false);
  const ModelFit init = PerturbedInit(s, 0.01);
  for (double window : {0.0, 20.0}) {
    BSplineTrajectoryOptions options;
    options.max_iterations = 100;
    options.window_frames = window;
    options.window_overlap_frames = 10;
    const ModelFit plain = Fit(s, init, options);
    RecordingSink sink;
    const ModelFit told =
        FitBSplineTrajectory(s.observations, s.rig, Model(), init, {}, options, &sink);
    EXPECT_EQ(std::memcmp(plain.coordinates.data(), told.coordinates.data(),
                          plain.coordinates.size() * sizeof(double)),
              0);
    EXPECT_EQ(plain.summary.final_cost, told.summary.final_cost);
    ASSERT_FALSE(sink.calls.empty());
    // Iteration 0 of each solve, then increasing within it; as many
    // iterations after 0 as the fit counts.
    // With windows: the subject sample's solves first, then the windows'.
    int iterations = 0;
    for (size_t k = 0; k < sink.calls.size(); ++k) {
      const auto& [stage, iteration, max_iterations, cost] = sink.calls[k];
      if (window == 0) {
        EXPECT_EQ(stage, "bspline: LM") << k;
      } else if (k == 0 || std::get<0>(sink.calls[k - 1]) == "bspline: LM, subject sample") {
        EXPECT_THAT(stage, AnyOf(Eq("bspline: LM, subject sample"),
                                 HasSubstr("bspline: LM, window 1 of ")))
            << k;
      } else {
        EXPECT_THAT(stage, HasSubstr("bspline: LM, window ")) << k;
      }
      if (window > 0 && k == 0) {
        EXPECT_EQ(stage, "bspline: LM, subject sample");
      }
      if (k > 0 && iteration != 0) {
        EXPECT_EQ(iteration, std::get<1>(sink.calls[k - 1]) + 1) << k;
      }
      iterations += iteration > 0;
      EXPECT_LE(iteration, max_iterations);
      EXPECT_TRUE(std::isfinite(cost) && cost >= 0) << k;
    }
    EXPECT_EQ(iterations, told.summary.iterations) << told.summary.message;
  }
}

TEST(FitBSplineTrajectory, BadInput) {
  const Synthetic s = MakeSynthetic(6, 0, false);
  const ModelFit init = PerturbedInit(s, 0.01);
  // Fewer than two cameras.
  const Observations2D one = s.observations.SelectCameras({0});
  const Rig one_rig(std::vector<Camera>{s.rig[0]});
  EXPECT_THAT(ErrorOf([&] { Fit({one_rig, one, s.coordinates, s.scales, s.offsets, s.markers}, init); }),
              HasSubstr("at least 2 cameras"));
  // A rig that does not match the observations.
  EXPECT_THAT(ErrorOf([&] {
                FitBSplineTrajectory(s.observations, testing::RingRig(Eigen::Vector3d::Zero(), 4),
                                     Model(), init, {}, {});
              }),
              HasSubstr("the rig has 4"));
  // Too short for the spline.
  Synthetic short_trial = MakeSynthetic(3, 0, false);
  EXPECT_THAT(ErrorOf([&] { Fit(short_trial, PerturbedInit(short_trial, 0.01)); }),
              HasSubstr("needs at least 4"));
  // Confidences outside [0, 1].
  Synthetic bad = s;
  bad.observations.at(2, 1, 5).confidence = 1.5;
  EXPECT_THAT(ErrorOf([&] { Fit(bad, init); }), HasSubstr("1.5"));
  // No detection at all.
  Synthetic empty = s;
  for (int t = 0; t < 6; ++t)
    for (int c = 0; c < 8; ++c)
      for (int j = 0; j < 28; ++j) empty.observations.SetMissing(t, c, j);
  EXPECT_THAT(ErrorOf([&] { Fit(empty, init); }), HasSubstr("no usable detection"));
  // An init of the wrong size, or without a usable frame.
  ModelFit wrong = init;
  wrong.scales = Eigen::VectorXd::Ones(2);
  EXPECT_THAT(ErrorOf([&] { Fit(s, wrong); }), HasSubstr("2 scales"));
  ModelFit failed = init;
  failed.frame_status.assign(6, PointStatus::kFailed);
  EXPECT_THAT(ErrorOf([&] { Fit(s, failed); }), HasSubstr("no usable frame"));
  // Options.
  BSplineTrajectoryOptions options;
  options.min_scale = 3;
  EXPECT_THAT(ErrorOf([&] { Fit(s, init, options); }), HasSubstr("min_scale < max_scale"));
  options = {};
  options.knot_spacing_frames = 0;
  EXPECT_THAT(ErrorOf([&] { Fit(s, init, options); }), HasSubstr("knot_spacing_frames"));
}

// The plugin's input for a synthetic scene (the shipped model).
MethodInput InputFor(const Synthetic& s) {
  MethodInput input;
  input.observations = &s.observations;
  input.rig = &s.rig;
  input.model = &Model();
  return input;
}

// An intermediate cache for one input that counts what it computes.
class CountingCache : public IntermediateCache {
 public:
  explicit CountingCache(const MethodInput& input) : input_(input) {}
  bool Covers(const Observations2D* o, const Rig* r, const KinematicModel* m) const override {
    return o == input_.observations && r == input_.rig && m == input_.model;
  }
  std::shared_ptr<const void> GetOrCompute(
      const std::string& key, const std::function<std::shared_ptr<const void>()>& compute) override {
    auto it = values_.find(key);
    if (it != values_.end()) return it->second;
    ++computed;
    return values_[key] = compute();
  }
  int computed = 0;

 private:
  MethodInput input_;
  std::map<std::string, std::shared_ptr<const void>> values_;
};

void ExpectSameReconstruction(const Reconstruction& a, const Reconstruction& b) {
  ASSERT_EQ(a.keypoints_in_world.data().size(), b.keypoints_in_world.data().size());
  for (size_t i = 0; i < a.keypoints_in_world.data().size(); ++i) {
    if (!(std::isnan(a.keypoints_in_world.data()[i]) && std::isnan(b.keypoints_in_world.data()[i]))) {
      ASSERT_EQ(a.keypoints_in_world.data()[i], b.keypoints_in_world.data()[i]) << i;
    }
  }
  ASSERT_EQ(a.joint_angles.size(), b.joint_angles.size());
  for (size_t i = 0; i < a.joint_angles.size(); ++i) {
    if (!(std::isnan(a.joint_angles[i]) && std::isnan(b.joint_angles[i]))) {
      ASSERT_EQ(a.joint_angles[i], b.joint_angles[i]) << i;
    }
  }
  EXPECT_EQ(a.scales, b.scales);
  EXPECT_EQ(a.point_status, b.point_status);
}

// end_to_end's initialisation is the two_stage method's fit at the options
// it uses (min_confidence, the other two-stage defaults): with a cache, the
// two methods compute it once, and both results are bit-identical to those
// without one. A camera held out (other observations) is not served from
// the cache.
TEST(EndToEndMethod, SharesItsTwoStageInitialisationWithTheTwoStageMethod) {
  const Synthetic s = MakeSynthetic(20, 1, false);
  const MethodInput plain = InputFor(s);
  const Reconstruction e2e_alone = EndToEndMethod(EndToEndOptions()).Reconstruct(plain);
  const Reconstruction two_stage_alone = TwoStageMethod(TwoStageOptions()).Reconstruct(plain);
  MethodInput cached = plain;
  CountingCache cache(plain);
  cached.intermediates = &cache;
  const Reconstruction e2e = EndToEndMethod(EndToEndOptions()).Reconstruct(cached);
  EXPECT_EQ(cache.computed, 1);
  const Reconstruction two_stage = TwoStageMethod(TwoStageOptions()).Reconstruct(cached);
  EXPECT_EQ(cache.computed, 1) << "the two_stage method refitted what end_to_end had fitted";
  ExpectSameReconstruction(e2e, e2e_alone);
  ExpectSameReconstruction(two_stage, two_stage_alone);
  // Other two-stage options: another fit.
  TwoStageOptions other;
  other.median_window = 3;
  TwoStageMethod(other).Reconstruct(cached);
  EXPECT_EQ(cache.computed, 2);
  // Other observations through the same input: not served.
  const Observations2D fewer = s.observations.SelectCameras({0, 1, 2, 3, 4, 5, 6});
  const Rig rig7(std::vector<Camera>(s.rig.cameras().begin(), s.rig.cameras().begin() + 7));
  MethodInput held_out = cached;
  held_out.observations = &fewer;
  held_out.rig = &rig7;
  TwoStageMethod(TwoStageOptions()).Reconstruct(held_out);
  EXPECT_EQ(cache.computed, 2);
}


// The memory bound: the estimate counts the (frame, keypoint) blocks with a
// usable detection, and a problem over max_memory_gb is refused, by the fit
// and by the plugin before its two-stage initialisation, naming the option.
TEST(EndToEndMethod, RefusesAProblemOverItsMemoryBound) {
  Synthetic s = MakeSynthetic(10, 0, false);
  const ReprojectionObjectiveOptions objective;
  EXPECT_DOUBLE_EQ(EstimateBSplineProblemBytes(s.observations, Model(), objective),
                   10 * 28 * kBSplineBytesPerBlock);
  for (int c = 0; c < 8; ++c) s.observations.SetMissing(4, c, 7);
  EXPECT_DOUBLE_EQ(EstimateBSplineProblemBytes(s.observations, Model(), objective),
                   (10 * 28 - 1) * kBSplineBytesPerBlock);
  BSplineTrajectoryOptions options;
  options.max_memory_gb = 1e-3;  // 1 MB: less than 279 blocks x 7.3 kB
  EXPECT_THAT(ErrorOf([&] { Fit(s, PerturbedInit(s, 0.01), options); }),
              AllOf(HasSubstr("10 frames"), HasSubstr("max_memory_gb = 0.001")));
  EndToEndOptions e2e;
  e2e.bspline.max_memory_gb = 1e-3;
  const MethodInput input = InputFor(s);
  EXPECT_THAT(ErrorOf([&] { EndToEndMethod(e2e).Reconstruct(input); }), HasSubstr("max_memory_gb"));
  options.max_memory_gb = 0;
  EXPECT_THAT(ErrorOf([&] { options.Check(); }), HasSubstr("max_memory_gb"));
}

TEST(EndToEndMethod, ReconstructsFromTheTwoStageFit) {
  const Synthetic s = MakeSynthetic(30, 1, false);
  MethodInput input = InputFor(s);
  const EndToEndMethod method{EndToEndOptions()};
  EXPECT_TRUE(method.NeedsModel());
  const Reconstruction r = method.Reconstruct(input);
  ASSERT_EQ(r.keypoints_in_world.num_frames(), 30);
  double sum = 0;
  for (int t = 0; t < 30; ++t)
    for (int j = 0; j < 28; ++j) {
      EXPECT_EQ(r.status(t, j), PointStatus::kValid);
      sum += (r.keypoints_in_world.at(t, j) - s.markers.row(t * 28 + j).transpose()).norm();
    }
  // 1 px noise: about a millimetre.
  EXPECT_LT(sum / (30 * 28), 3e-3) << r.summary.message;
  EXPECT_EQ(r.joint_names.size(), 34u);
  EXPECT_THAT(r.summary.message, HasSubstr("two_stage"));
  // The Huber threshold scaled to the initial fit's errors (1 px noise:
  // median ~1.2 px, x 3) and said in the summary.
  EXPECT_THAT(r.summary.message, HasSubstr("x median initial error"));
  EndToEndOptions fixed;
  fixed.huber_median_factor = 0;
  EXPECT_THAT(EndToEndMethod(fixed).Reconstruct(input).summary.message, HasSubstr("huber 1 px;"));
  MethodInput missing = input;
  missing.model = nullptr;
  EXPECT_THAT(ErrorOf([&] { method.Reconstruct(missing); }), HasSubstr("kinematic model"));
}

// The gate (gate_median_factor, default 3): confident gross errors the
// two-stage initialisation contradicts leave the fit, the summary says how
// many, and the fit is closer to the truth than with the gate off.
TEST(EndToEndMethod, GateLeavesOutTheDetectionsTheInitialisationContradicts) {
  Synthetic s = MakeSynthetic(30, 1, false);
  // 60 confident detections of one camera moved by 40 px (swaps, gross errors).
  int moved = 0;
  for (int t = 0; t < 30; t += 3)
    for (int j = 10; j < 16; ++j) {
      Detection2D& d = s.observations.at(t, 2, j);
      d.u += 40;
      d.confidence = 0.9;
      ++moved;
    }
  const MethodInput input = InputFor(s);
  auto error = [&](const Reconstruction& r) {
    double sum = 0;
    for (int t = 0; t < 30; ++t)
      for (int j = 0; j < 28; ++j)
        sum += (r.keypoints_in_world.at(t, j) - s.markers.row(t * 28 + j).transpose()).norm();
    return sum / (30 * 28);
  };
  const Reconstruction gated = EndToEndMethod(EndToEndOptions()).Reconstruct(input);
  EXPECT_THAT(gated.summary.message, HasSubstr("x median initial error)): "));
  EXPECT_THAT(gated.summary.message, HasSubstr(" detections left out"));
  // At least the moved ones (and few others: 1 px noise sits well inside 3 x median).
  const std::string msg = gated.summary.message;
  const size_t at = msg.find(" detections left out");
  const size_t colon = msg.rfind(": ", at);
  const int dropped = std::stoi(msg.substr(colon + 2));
  EXPECT_GE(dropped, moved) << msg;
  EXPECT_LT(dropped, moved + 200) << msg;
  EndToEndOptions off;
  off.gate_median_factor = 0;
  const Reconstruction plain = EndToEndMethod(off).Reconstruct(input);
  EXPECT_THAT(plain.summary.message, Not(HasSubstr("gate")));
  EXPECT_LT(error(gated), error(plain)) << gated.summary.message << "\n" << plain.summary.message;
}

// The plugin with trajectory: mlp (paper F): the same initialisation and
// Huber threshold as bspline, a reconstruction with every frame valid, the
// cost lowered from the initial trajectory's, and the same seed giving the
// same numbers.
TEST(EndToEndMethod, MlpTrajectoryThroughThePlugin) {
  const Synthetic s = MakeSynthetic(30, 1, false);
  MethodInput input = InputFor(s);
  input.seed = 11;
  EndToEndOptions options;
  options.trajectory = "mlp";
  options.mlp.hidden_widths = {64, 64};
  options.mlp.iterations = 300;
  const EndToEndMethod method{options};
  const Reconstruction r = method.Reconstruct(input);
  ASSERT_EQ(r.keypoints_in_world.num_frames(), 30);
  double sum = 0;
  for (int t = 0; t < 30; ++t)
    for (int j = 0; j < 28; ++j) {
      ASSERT_EQ(r.status(t, j), PointStatus::kValid) << t << " " << j;
      sum += (r.keypoints_in_world.at(t, j) - s.markers.row(t * 28 + j).transpose()).norm();
    }
  // 1 px noise, a small network and few iterations: measured 0.59 mm.
  EXPECT_LT(sum / (30 * 28), 1.5e-3) << r.summary.message;
  EXPECT_THAT(r.summary.message, HasSubstr("x median initial error"));
  EXPECT_LT(r.summary.final_cost, r.summary.initial_cost) << r.summary.message;
  const Reconstruction again = method.Reconstruct(input);
  for (int t = 0; t < 30; ++t)
    for (int j = 0; j < 28; ++j) EXPECT_EQ(again.keypoints_in_world.at(t, j), r.keypoints_in_world.at(t, j));
}

// Hand-only keypoints: both trajectories keep the coordinates and scale
// groups the two-stage gauge marks unobserved exactly at neutral / 1 in every
// frame, store their determinacy, and fit the hand.
TEST(EndToEndMethod, HandOnlyKeypointsHoldTheArmAtNeutral) {
  Synthetic s = MakeSynthetic(30, 0.5, false);
  const KeypointSet& k = s.observations.keypoints();
  for (const char* name : {"sternum", "clavicle", "shoulder", "elbow_lateral", "elbow_medial",
                           "wrist_radial", "wrist_ulnar"})
    for (int t = 0; t < 30; ++t)
      for (int c = 0; c < 8; ++c) s.observations.SetMissing(t, c, k.IndexOf(name));
  const MethodInput input = InputFor(s);
  const KinematicModel& model = Model();
  const Eigen::VectorXd neutral = model.NeutralCoordinates();
  for (const std::string trajectory : {"bspline", "mlp"}) {
    SCOPED_TRACE(trajectory);
    EndToEndOptions options;
    options.trajectory = trajectory;
    options.mlp.hidden_widths = {64, 64};
    options.mlp.iterations = 300;
    const Reconstruction r = EndToEndMethod(options).Reconstruct(input);
    ASSERT_EQ(r.joint_determinacy.size(), static_cast<size_t>(model.num_coordinates()));
    int held = 0;
    for (int c = 0; c < model.num_coordinates(); ++c) {
      if (r.joint_determinacy[c] != Determinacy::kUnobserved) continue;
      ++held;
      for (int t = 0; t < 30; ++t)
        EXPECT_EQ(r.joint_angles[static_cast<size_t>(t) * model.num_coordinates() + c], neutral[c])
            << model.coordinates()[c].name;
    }
    EXPECT_EQ(held, 6);  // shoulder (3), elbow, pronation, wrist deviation
    for (size_t g = 0; g < 3; ++g) {
      EXPECT_EQ(r.scale_determinacy[g], Determinacy::kUnobserved);
      EXPECT_EQ(r.scales[g], 1.0);
    }
    EXPECT_EQ(r.frame_converged.size(), 30u);
    EXPECT_EQ(r.summary.solves, 1);
    double sum = 0;
    int n = 0;
    for (int t = 0; t < 30; ++t)
      for (int j = 0; j < 28; ++j)
        if (r.status(t, j) == PointStatus::kValid && k.Name(j).find("_tip") != std::string::npos) {
          sum += (r.keypoints_in_world.at(t, j) - s.markers.row(t * 28 + j).transpose()).norm();
          ++n;
        }
    ASSERT_GT(n, 0);
    EXPECT_LT(sum / n, 5e-3) << r.summary.message;
  }
}

TEST(EndToEndOptions, ObjectiveForScalesTheHuberThresholdToTheInit) {
  const Synthetic s = MakeSynthetic(20, 3, true);
  const ModelFit init = PerturbedInit(s, 0.02);
  EndToEndOptions options;
  const ReprojectionObjectiveOptions adaptive = options.ObjectiveFor(s.observations, s.rig, Model(), init);
  EXPECT_EQ(adaptive.huber_px,
            AdaptiveHuberPx(ReprojectionErrorsPx(s.observations, s.rig, Model(), init, options.Objective()),
                            options.huber_median_factor, options.huber_px));
  EXPECT_GT(adaptive.huber_px, options.huber_px);  // 3 px noise: well above the 1 px floor
  EXPECT_EQ(adaptive.offset_weight, options.offset_weight);
  options.huber_median_factor = 0;
  EXPECT_EQ(options.ObjectiveFor(s.observations, s.rig, Model(), init).huber_px, options.huber_px);
}

// The plugin's options from a config node, as the registry reads them.
EndToEndOptions FromConfig(const ConfigNode& node) {
  EndToEndOptions o;
  ReadPluginOptions(node, &o);
  return o;
}

TEST(EndToEndOptions, FieldsAndRules) {
  EndToEndOptions options;
  EXPECT_EQ(options.bspline.knot_spacing_frames, BSplineTrajectoryOptions().knot_spacing_frames);
  options.trajectory = "spline";
  EXPECT_THAT(ErrorOf([&] { options.Check(); }), HasSubstr("trajectory"));
  options = {};
  options.min_confidence = 1.5;
  EXPECT_THAT(ErrorOf([&] { options.Check(); }), HasSubstr("min_confidence"));
  options.min_confidence = 1;  // keeps only detections of confidence 1 (>= rule)
  options.Check();
  options = {};
  options.huber_px = 2.5;
  options.offset_weight = 10;
  EXPECT_EQ(options.Objective().huber_px, 2.5);
  EXPECT_EQ(options.Objective().offset_weight, 10);
  // The MLP options: the preset, then explicit fields.
  options = {};
  EXPECT_EQ(options.mlp.iterations, MlpTrajectoryOptions().iterations);
  options.mlp_preset = "paper";
  options.ApplyMlpPreset();
  EXPECT_EQ(options.mlp.hidden_widths, MlpTrajectoryOptions::PaperPreset().hidden_widths);
  EXPECT_EQ(options.mlp.iterations, MlpTrajectoryOptions::PaperPreset().iterations);
  options.mlp.iterations = 7;
  EXPECT_EQ(options.mlp.iterations, 7);
  EXPECT_EQ(options.mlp.hidden_widths, MlpTrajectoryOptions::PaperPreset().hidden_widths);
  options.mlp.hidden_widths = {0};
  EXPECT_THAT(ErrorOf([&] { options.Check(); }),
              HasSubstr("EndToEndOptions::mlp_hidden_widths = 0. Violated constraint"));
  // The B-spline rule across two fields, and a field rule, named as the
  // YAML key.
  options = {};
  options.bspline.min_scale = 3;
  EXPECT_THAT(ErrorOf([&] { options.Check(); }), HasSubstr("min_scale < max_scale"));
  options = {};
  options.bspline.max_iterations = 0;
  EXPECT_THAT(ErrorOf([&] { options.Check(); }),
              HasSubstr("EndToEndOptions::max_iterations = 0. Violated constraint"));
}

// The preset applies first and every explicit key wins, also one equal to
// the default (which the old default-comparison rule overrode), and the
// effective options are what runs.
TEST(EndToEndOptions, FromConfigExplicitKeysBeatThePreset) {
  const MlpTrajectoryOptions defaults, paper = MlpTrajectoryOptions::PaperPreset();
  ASSERT_NE(defaults.iterations, paper.iterations);
  ConfigNode node = ConfigNode::Map();
  node.Set("mlp_preset", ConfigNode::Scalar("paper"));
  node.Set("mlp_iterations", ConfigNode::Scalar(std::to_string(defaults.iterations)));
  const EndToEndOptions o = FromConfig(node);
  EXPECT_EQ(o.mlp.iterations, defaults.iterations);
  EXPECT_EQ(o.mlp.hidden_widths, paper.hidden_widths);
  EXPECT_EQ(o.mlp.learning_rate_initial, paper.learning_rate_initial);
  // The effective options (what task ids hash) are what runs.
  const ConfigNode dumped = EndToEndOptions::Fields().Dump(o);
  ASSERT_NE(dumped.Find("mlp_iterations"), nullptr);
  EXPECT_EQ(dumped.Find("mlp_iterations")->scalar(), std::to_string(defaults.iterations));
  node.Set("mlp_preset", ConfigNode::Scalar("huge"));
  EXPECT_THAT(ErrorOf([&] { FromConfig(node); }),
              AllOf(HasSubstr("mlp_preset"), HasSubstr("huge"), HasSubstr("paper")));
}

// Every B-spline option a YAML key can set reaches the fit.
TEST(EndToEndOptions, EveryBSplineOptionIsReachable) {
  ConfigNode node = ConfigNode::Map();
  node.Set("parameter_tolerance", ConfigNode::Scalar("1e-5"));
  node.Set("gradient_tolerance", ConfigNode::Scalar("1e-7"));
  node.Set("compress_residuals", ConfigNode::Scalar("false"));
  node.Set("init_smoothing", ConfigNode::Scalar("0.001"));
  const BSplineTrajectoryOptions b = FromConfig(node).bspline;
  EXPECT_EQ(b.parameter_tolerance, 1e-5);
  EXPECT_EQ(b.gradient_tolerance, 1e-7);
  EXPECT_FALSE(b.compress_residuals);
  EXPECT_EQ(b.init_smoothing, 0.001);
  // And every BSplineTrajectoryOptions field has an EndToEndOptions key
  // (its own name), every MlpTrajectoryOptions field one with mlp_, each
  // with the sub-struct's default.
  const std::vector<FieldInfo> e2e = EndToEndOptions::Fields().Describe();
  auto find = [&](const std::string& name) -> const FieldInfo* {
    for (const FieldInfo& e : e2e)
      if (e.name == name) return &e;
    return nullptr;
  };
  for (const FieldInfo& f : BSplineTrajectoryOptions::Fields().Describe()) {
    const FieldInfo* e = find(f.name);
    ASSERT_NE(e, nullptr) << f.name;
    EXPECT_EQ(e->default_value, f.default_value) << f.name;
    EXPECT_EQ(e->doc, "bspline: " + f.doc) << f.name;
  }
  for (const FieldInfo& f : MlpTrajectoryOptions::Fields().Describe()) {
    const FieldInfo* e = find("mlp_" + f.name);
    ASSERT_NE(e, nullptr) << f.name;
    EXPECT_EQ(e->default_value, f.default_value) << f.name;
    // The same rule, named by the YAML key: "iterations >= 1" -> "mlp_iterations >= 1".
    std::string rule = f.rule;
    for (size_t at = rule.find(f.name); at != std::string::npos; at = rule.find(f.name, at + 4 + f.name.size()))
      rule.replace(at, f.name.size(), "mlp_" + f.name);
    EXPECT_EQ(e->rule, rule) << f.name;
  }
  EXPECT_EQ(e2e.size(), 6 + BSplineTrajectoryOptions::Fields().Describe().size() + 1 +
                            MlpTrajectoryOptions::Fields().Describe().size());
}

}  // namespace
}  // namespace hb
