// Forward kinematics of the shipped arm+hand model: markers + full Jacobian for
// one pose (ours) against MuJoCo's mj_kinematics + mj_comPos + mj_jacSite for
// all 28 sites, in the same run (docs/performance.md, "Kinematics").
//
// "Ours" is measured in both Jacobian forms of KinematicModel::Evaluate, each
// through the checked public call a method makes (input checks, body poses,
// markers, d markers / d coordinates, d markers / d scales, d marker / d offset):
// - BM_OursMarkersAndJacobian: the dense [84 x 34] d markers / d coordinates
//   (JacobianForm::kDense, i.e. Evaluate(..., with_jacobian = true, ...));
// - BM_OursMarkersAndCompactJacobian: the per-marker 3 x K_m blocks
//   (JacobianForm::kCompact), the same non-zero values without the dense matrix.
#include <benchmark/benchmark.h>
#include <glog/logging.h>
#include <mujoco/mujoco.h>

#include <random>

#include "experiments/bench/bench_fixture.h"

namespace hb {
namespace {

const KinematicModel& Model() { return bench::ShippedModel(); }

// A fixed pose inside the limits (seeded), away from the neutral pose.
Eigen::VectorXd Pose() {
  const KinematicModel& model = Model();
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.2, 0.8);
  Eigen::VectorXd q = model.NeutralCoordinates();
  for (int i = 0; i < model.num_coordinates(); ++i) {
    const Coordinate& c = model.coordinates()[i];
    if (c.limited) q[i] = c.lower + (c.upper - c.lower) * u(rng);
  }
  q.segment<3>(3) << 0.1, -0.2, 0.3;
  return q;
}

void BM_OursMarkersAndJacobian(benchmark::State& state) {
  const KinematicModel& model = Model();
  const Eigen::VectorXd q = Pose();
  Eigen::VectorXd s = model.UnitScales();
  s *= 1.05;
  const MarkerPoints offsets = model.ZeroOffsets();
  KinematicsResult result;
  for (auto _ : state) {
    model.Evaluate(q, s, offsets, true, &result);
    benchmark::DoNotOptimize(result.dmarkers_dcoordinates.data());
  }
}
BENCHMARK(BM_OursMarkersAndJacobian);

void BM_OursMarkersAndCompactJacobian(benchmark::State& state) {
  const KinematicModel& model = Model();
  const Eigen::VectorXd q = Pose();
  Eigen::VectorXd s = model.UnitScales();
  s *= 1.05;
  const MarkerPoints offsets = model.ZeroOffsets();
  KinematicsResult result;
  for (auto _ : state) {
    model.Evaluate(q, s, offsets, JacobianForm::kCompact, &result);
    benchmark::DoNotOptimize(result.dmarkers_dcoordinates_compact.data());
  }
}
BENCHMARK(BM_OursMarkersAndCompactJacobian);

void BM_MujocoKinematicsComPosJacSite(benchmark::State& state) {
  const KinematicModel& model = Model();
  const mjModel* m = model.mj_model();
  mjData* d = mj_makeData(m);
  const Eigen::VectorXd qpos = model.ToQpos(Pose());
  std::vector<mjtNum> jacp(3 * m->nv * m->nsite);
  for (auto _ : state) {
    std::copy(qpos.data(), qpos.data() + qpos.size(), d->qpos);
    mj_kinematics(m, d);
    mj_comPos(m, d);
    for (int s = 0; s < m->nsite; ++s) mj_jacSite(m, d, jacp.data() + 3 * m->nv * s, nullptr, s);
    benchmark::DoNotOptimize(jacp.data());
  }
  mj_deleteData(d);
}
BENCHMARK(BM_MujocoKinematicsComPosJacSite);

void BM_OursMarkersOnly(benchmark::State& state) {
  const KinematicModel& model = Model();
  const Eigen::VectorXd q = Pose();
  KinematicsResult result;
  for (auto _ : state) {
    model.Evaluate(q, {}, {}, false, &result);
    benchmark::DoNotOptimize(result.markers.data());
  }
}
BENCHMARK(BM_OursMarkersOnly);

void BM_MujocoKinematicsOnly(benchmark::State& state) {
  const KinematicModel& model = Model();
  const mjModel* m = model.mj_model();
  mjData* d = mj_makeData(m);
  const Eigen::VectorXd qpos = model.ToQpos(Pose());
  for (auto _ : state) {
    std::copy(qpos.data(), qpos.data() + qpos.size(), d->qpos);
    mj_kinematics(m, d);
    benchmark::DoNotOptimize(d->site_xpos);
  }
  mj_deleteData(d);
}
BENCHMARK(BM_MujocoKinematicsOnly);

// Jets through the templated kernel: coordinates + scales (39 derivatives).
void BM_OursJetCoordinatesAndScales(benchmark::State& state) {
  const KinematicModel& model = Model();
  const Eigen::VectorXd q = Pose();
  using Jet = ceres::Jet<double, 39>;
  std::vector<Jet> jq(model.num_coordinates()), js(model.num_scales()), jx(3 * model.num_markers());
  for (int i = 0; i < model.num_coordinates(); ++i) jq[i] = Jet(q[i], i);
  for (int i = 0; i < model.num_scales(); ++i) js[i] = Jet(1.0, model.num_coordinates() + i);
  KinematicFrames<Jet> frames;
  for (auto _ : state) {
    model.Evaluate(jq.data(), js.data(), static_cast<const Jet*>(nullptr), jx.data(), &frames);
    benchmark::DoNotOptimize(jx.data());
  }
}
BENCHMARK(BM_OursJetCoordinatesAndScales);

// A 30 s trial at 30 fps: 900 frames, markers only.
void BM_OursBatch900Frames(benchmark::State& state) {
  const KinematicModel& model = Model();
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> qs(
      900, model.num_coordinates());
  const Eigen::VectorXd q = Pose();
  for (int t = 0; t < 900; ++t) qs.row(t) = q.transpose() * (1.0 - 0.0001 * t);
  for (auto _ : state) {
    const MarkerPoints x = model.MarkersBatch(qs);
    benchmark::DoNotOptimize(x.data());
  }
  state.SetItemsProcessed(state.iterations() * 900);
}
BENCHMARK(BM_OursBatch900Frames);

}  // namespace
}  // namespace hb

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
