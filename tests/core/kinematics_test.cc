// General loader and forward kinematics on a test MJCF that uses every joint
// kind, joint anchors and references, body and site orientations, polynomial
// joint couplings (one chained), and scale groups with a body in two groups.
#include "core/kinematics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <random>

#include "core/error.h"
#include "core/marker_map.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

constexpr char kModel[] = R"(
<mujoco model="test_chain">
  <compiler angle="radian"/>
  <worldbody>
    <body name="base" pos="0.1 0.2 0.3" quat="0.9 0.1 0.2 0.3">
      <freejoint name="root"/>
      <geom size="0.05"/>
      <site name="s_base" pos="0.01 0.02 0.03"/>
      <body name="upper" pos="0.0 0.1 0.2" euler="0.3 -0.2 0.1">
        <joint name="h1" type="hinge" axis="0 0 1" limited="true" range="-1 1"/>
        <joint name="h2" type="hinge" axis="1 1 0" pos="0.01 0.02 -0.03" limited="true"
               range="-1.5 0.5" ref="0.2"/>
        <geom size="0.03"/>
        <site name="s_upper" pos="0.05 -0.02 0.3" quat="0.7 0.7 0 0"/>
        <body name="mid" pos="0.02 0 0.3">
          <joint name="ball" type="ball" pos="0.01 0 0.02"/>
          <geom size="0.02"/>
          <site name="s_mid" pos="0 0.1 0.05"/>
          <body name="slider" pos="0 0.1 0.1">
            <joint name="sl" type="slide" axis="0.3 0.4 0.5" limited="true" range="-0.1 0.2"/>
            <geom size="0.02"/>
            <site name="s_slider" pos="0.02 0.02 0.02"/>
            <body name="dep1" pos="0.1 0 0">
              <joint name="d1" type="hinge" axis="0 1 0" pos="0 0.01 0"/>
              <geom size="0.01"/>
              <body name="dep2" pos="0.05 0 0.01">
                <joint name="d2" type="hinge" axis="1 0 0.5"/>
                <geom size="0.01"/>
                <site name="s_tip" pos="0.03 0.01 -0.02"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint name="c1" joint1="d1" joint2="h1" polycoef="0.1 0.5 -0.3 0.2 0.05"/>
    <joint name="c2" joint1="d2" joint2="d1" polycoef="0 -0.7 0.2 0 0"/>
  </equality>
</mujoco>
)";

// Independent reference of the couplings above (d1 and d2 have ref 0).
double D1(double h1) { return 0.1 + 0.5 * h1 - 0.3 * h1 * h1 + 0.2 * h1 * h1 * h1 + 0.05 * std::pow(h1, 4); }
double D2(double d1) { return -0.7 * d1 + 0.2 * d1 * d1; }
double DD1(double h1) { return 0.5 - 0.6 * h1 + 0.6 * h1 * h1 + 0.2 * std::pow(h1, 3); }
double DD2(double d1) { return -0.7 + 0.4 * d1; }

MarkerMap TestMap() {
  std::vector<ScaleGroupSpec> groups(3);
  groups[0].name = "g0";
  groups[0].bodies = {"upper", "mid"};
  groups[1].name = "g1";
  groups[1].bodies = {"mid", "slider", "dep2"};
  groups[2].name = "g2";
  groups[2].bodies = {"base", "dep1"};
  return MarkerMap::FromLists({"a", "b", "c", "d", "e"},
                              {"s_base", "s_upper", "s_mid", "s_slider", "s_tip"}, groups);
}

struct Fixture {
  testing::TempDir dir;
  std::string path = dir.File("chain.xml");
  Fixture() { testing::WriteFile(path, kModel); }
};

KinematicModel LoadTestModel() {
  Fixture f;
  return KinematicModel::Load(f.path, TestMap());
}

// Coordinates: root(6) h1 h2 ball(3) sl = 12.
Eigen::VectorXd RandomPose(const KinematicModel& model, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd q(model.num_coordinates());
  for (int i = 0; i < model.num_coordinates(); ++i) {
    const Coordinate& c = model.coordinates()[i];
    if (c.limited) {
      q[i] = c.lower + (c.upper - c.lower) * (0.5 + 0.5 * u(*rng));
    } else {
      q[i] = c.unit == CoordinateUnit::kMetre ? u(*rng) : 1.7 * u(*rng);  // |r| < pi
    }
  }
  return q;
}

Eigen::Vector4d QuatWxyz(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  Eigen::Quaterniond q(Eigen::AngleAxisd(angle, angle > 0 ? Eigen::Vector3d(r / angle)
                                                          : Eigen::Vector3d::UnitX()));
  return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
}

// qpos written from the MJCF by hand (not through KinematicModel::ToQpos).
Eigen::VectorXd ReferenceQpos(const Eigen::VectorXd& q) {
  Eigen::VectorXd qpos(3 + 4 + 2 + 4 + 1 + 2);
  qpos.segment<3>(0) = q.segment<3>(0);
  qpos.segment<4>(3) = QuatWxyz(q.segment<3>(3));
  qpos[7] = q[6];
  qpos[8] = q[7];
  qpos.segment<4>(9) = QuatWxyz(q.segment<3>(8));
  qpos[13] = q[11];
  qpos[14] = D1(q[6]);
  qpos[15] = D2(qpos[14]);
  return qpos;
}

// A copy of the mjModel with body_pos, site_pos and jnt_pos scaled as the
// kinematics documents, written independently of ScaledMjModel.
mjModel* ScaledCopy(const mjModel* src, const Eigen::VectorXd& scales) {
  mjModel* m = mj_copyModel(nullptr, src);
  auto body_scale = [&](int b) {
    const std::string name = mj_id2name(m, mjOBJ_BODY, b);
    double s = 1;
    if (name == "upper" || name == "mid") s *= scales[0];
    if (name == "mid" || name == "slider" || name == "dep2") s *= scales[1];
    if (name == "base" || name == "dep1") s *= scales[2];
    return s;
  };
  for (int b = 1; b < m->nbody; ++b)
    for (int k = 0; k < 3; ++k) m->body_pos[3 * b + k] *= body_scale(m->body_parentid[b]);
  for (int i = 0; i < m->nsite; ++i)
    for (int k = 0; k < 3; ++k) m->site_pos[3 * i + k] *= body_scale(m->site_bodyid[i]);
  for (int j = 0; j < m->njnt; ++j)
    for (int k = 0; k < 3; ++k) m->jnt_pos[3 * j + k] *= body_scale(m->jnt_bodyid[j]);
  return m;
}

Eigen::Vector3d MujocoSite(const mjModel* m, mjData* d, const std::string& site) {
  const int id = mj_name2id(m, mjOBJ_SITE, site.c_str());
  return Eigen::Vector3d(d->site_xpos + 3 * id);
}

TEST(KinematicModel, DescriptionOfTestModel) {
  const KinematicModel model = LoadTestModel();
  EXPECT_EQ(model.name(), "test_chain");
  EXPECT_EQ(model.num_coordinates(), 12);
  EXPECT_THAT(model.CoordinateNames(),
              ::testing::ElementsAre("root_tx", "root_ty", "root_tz", "root_rx", "root_ry", "root_rz",
                                     "h1", "h2", "ball_rx", "ball_ry", "ball_rz", "sl"));
  EXPECT_EQ(model.num_scales(), 3);
  EXPECT_EQ(model.num_markers(), 5);
  ASSERT_EQ(model.couplings().size(), 2u);
  EXPECT_EQ(model.joints()[model.JointIndex("d1")].coordinate, -1);
  EXPECT_DOUBLE_EQ(model.coordinates()[7].neutral, 0.2);  // h2 ref
  EXPECT_DOUBLE_EQ(model.coordinates()[0].neutral, 0.1);  // root at body pos
  // Tip depends on root, h1 (through both couplings), h2, ball, sl.
  EXPECT_THAT(model.markers()[4].coordinates,
              ::testing::ElementsAre(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11));
  EXPECT_THAT(model.markers()[0].coordinates, ::testing::ElementsAre(0, 1, 2, 3, 4, 5));
  EXPECT_THAT(model.markers()[1].coordinates, ::testing::ElementsAre(0, 1, 2, 3, 4, 5, 6, 7));
}

// Every coordinate's kind comes from its MuJoCo joint type, not its name.
TEST(KinematicModel, CoordinateKindsFollowJointTypes) {
  const KinematicModel model = LoadTestModel();
  std::vector<std::string> kinds;
  std::vector<CoordinateUnit> units;
  for (const Coordinate& c : model.coordinates()) {
    kinds.push_back(CoordinateKindName(c.kind));
    units.push_back(c.unit);
  }
  EXPECT_THAT(kinds, ::testing::ElementsAre("free_position", "free_position", "free_position",
                                            "free_rotation", "free_rotation", "free_rotation",
                                            "hinge", "hinge", "ball_rotation", "ball_rotation",
                                            "ball_rotation", "slide"));
  const CoordinateUnit m = CoordinateUnit::kMetre, rad = CoordinateUnit::kRadian;
  EXPECT_THAT(units, ::testing::ElementsAre(m, m, m, rad, rad, rad, rad, rad, rad, rad, rad, m));
  // Names round-trip; anything else is rejected.
  for (const std::string& name : CoordinateKindNames()) {
    const std::optional<CoordinateKind> kind = CoordinateKindFromName(name);
    ASSERT_TRUE(kind.has_value()) << name;
    EXPECT_EQ(CoordinateKindName(*kind), name);
  }
  EXPECT_EQ(CoordinateKindNames().size(), 5u);
  EXPECT_FALSE(CoordinateKindFromName("free").has_value());
  EXPECT_FALSE(CoordinateKindFromName("Hinge").has_value());
}

TEST(KinematicModel, MatchesMjKinematicsUnitAndRandomScales) {
  const KinematicModel model = LoadTestModel();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> scale(0.6, 1.5);
  mjData* data_unit = mj_makeData(model.mj_model());
  double worst = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const Eigen::VectorXd q = RandomPose(model, &rng);
    const Eigen::VectorXd qpos = ReferenceQpos(q);
    ASSERT_LT((model.ToQpos(q) - qpos).norm(), 1e-12);
    Eigen::VectorXd s(3);
    for (int g = 0; g < 3; ++g) s[g] = trial % 2 == 0 ? 1.0 : scale(rng);
    const MarkerPoints x = model.Markers(q, s);
    mjModel* scaled = ScaledCopy(model.mj_model(), s);
    mjData* d = mj_makeData(scaled);
    std::copy(qpos.data(), qpos.data() + qpos.size(), d->qpos);
    mj_kinematics(scaled, d);
    for (int m = 0; m < model.num_markers(); ++m) {
      const double err = (x.row(m).transpose() - MujocoSite(scaled, d, model.markers()[m].site)).norm();
      worst = std::max(worst, err);
      ASSERT_LT(err, 1e-9) << "trial " << trial << " marker " << model.markers()[m].keypoint;
    }
    mj_deleteData(d);
    mj_deleteModel(scaled);
  }
  mj_deleteData(data_unit);
  EXPECT_LT(worst, 1e-12);  // in practice only rounding separates the two
}

TEST(KinematicModel, ScaledMjModelScalesLikeTheKinematics) {
  const KinematicModel model = LoadTestModel();
  Eigen::VectorXd s(3);
  s << 1.3, 0.7, 1.1;
  mjModel* ours = model.ScaledMjModel(s);
  mjModel* ref = ScaledCopy(model.mj_model(), s);
  for (int i = 0; i < 3 * ours->nbody; ++i) EXPECT_DOUBLE_EQ(ours->body_pos[i], ref->body_pos[i]);
  for (int i = 0; i < 3 * ours->nsite; ++i) EXPECT_DOUBLE_EQ(ours->site_pos[i], ref->site_pos[i]);
  mj_deleteModel(ours);
  mj_deleteModel(ref);
}

TEST(KinematicModel, BodyPosesMatchMujoco) {
  const KinematicModel model = LoadTestModel();
  std::mt19937_64 rng(5);
  const Eigen::VectorXd q = RandomPose(model, &rng);
  KinematicsResult r;
  model.Evaluate(q, {}, {}, false, &r);
  mjData* d = mj_makeData(model.mj_model());
  const Eigen::VectorXd qpos = model.ToQpos(q);
  std::copy(qpos.data(), qpos.data() + qpos.size(), d->qpos);
  mj_kinematics(model.mj_model(), d);
  for (int b = 0; b < model.num_bodies(); ++b) {
    EXPECT_LT((r.frames.bodies[b].position - Eigen::Vector3d(d->xpos + 3 * b)).norm(), 1e-12);
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> xmat(d->xmat + 9 * b);
    EXPECT_LT((r.frames.bodies[b].rotation - xmat).norm(), 1e-12);
  }
  mj_deleteData(d);
}

TEST(KinematicModel, JacobianMatchesFiniteDifferencesAndJets) {
  const KinematicModel model = LoadTestModel();
  std::mt19937_64 rng(3);
  const int nq = model.num_coordinates(), ng = model.num_scales(), nm = model.num_markers();
  constexpr int kN = 12 + 3 + 15;
  using Jet = ceres::Jet<double, kN>;
  std::uniform_real_distribution<double> u(-0.01, 0.01);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomPose(model, &rng);
    Eigen::VectorXd s(3);
    s << 1.2, 0.8, 1.05;
    MarkerPoints o(nm, 3);
    for (int i = 0; i < o.size(); ++i) o.data()[i] = u(rng);
    KinematicsResult r;
    model.Evaluate(q, s, o, true, &r);

    // Jets: values equal the double path exactly; derivatives equal the analytic Jacobian.
    std::vector<Jet> jq(nq), js(ng), jo(3 * nm), jx(3 * nm);
    for (int i = 0; i < nq; ++i) jq[i] = Jet(q[i], i);
    for (int i = 0; i < ng; ++i) js[i] = Jet(s[i], nq + i);
    for (int i = 0; i < 3 * nm; ++i) jo[i] = Jet(o.data()[i], nq + ng + i);
    model.Markers(jq.data(), js.data(), jo.data(), jx.data());
    for (int i = 0; i < 3 * nm; ++i) {
      ASSERT_EQ(jx[i].a, r.markers.data()[i]) << "Jet and double values must agree exactly; element " << i << " diff " << jx[i].a - r.markers.data()[i] << " trial " << trial;
      const int m = i / 3, k = i % 3;
      for (int c = 0; c < nq; ++c)
        EXPECT_NEAR(jx[i].v[c], r.dmarkers_dcoordinates(i, c), 1e-12) << "coordinate " << c;
      for (int g = 0; g < ng; ++g) EXPECT_NEAR(jx[i].v[nq + g], r.dmarkers_dscales(i, g), 1e-12);
      for (int mm = 0; mm < nm; ++mm)
        for (int kk = 0; kk < 3; ++kk) {
          const double expected = mm == m ? r.dmarker_doffset[m](k, kk) : 0.0;
          EXPECT_NEAR(jx[i].v[nq + ng + 3 * mm + kk], expected, 1e-12);
        }
    }

    // Central finite differences (loose: truncation h^2 and rounding eps/h).
    const double h = 1e-6;
    bool any_differs = false;
    for (int c = 0; c < nq; ++c) {
      Eigen::VectorXd qp = q, qm = q;
      qp[c] += h;
      qm[c] -= h;
      const MarkerPoints fd = (model.Markers(qp, s, o) - model.Markers(qm, s, o)) / (2 * h);
      for (int i = 0; i < 3 * nm; ++i) {
        EXPECT_NEAR(fd.data()[i], r.dmarkers_dcoordinates(i, c), 1e-7);
        any_differs = any_differs || fd.data()[i] != r.dmarkers_dcoordinates(i, c);
      }
    }
    for (int g = 0; g < ng; ++g) {
      Eigen::VectorXd sp = s, sm = s;
      sp[g] += h;
      sm[g] -= h;
      const MarkerPoints fd = (model.Markers(q, sp, o) - model.Markers(q, sm, o)) / (2 * h);
      for (int i = 0; i < 3 * nm; ++i) EXPECT_NEAR(fd.data()[i], r.dmarkers_dscales(i, g), 1e-7);
    }
    EXPECT_TRUE(any_differs) << "finite differences cannot be bit-identical to the analytic path";
    // Sparsity: columns outside a marker's dependency list are zero.
    for (int m = 0; m < nm; ++m)
      for (int c = 0; c < nq; ++c) {
        const auto& deps = model.markers()[m].coordinates;
        if (std::find(deps.begin(), deps.end(), c) == deps.end()) {
          EXPECT_EQ(r.dmarkers_dcoordinates.middleRows<3>(3 * m).col(c).norm(), 0.0);
        }
      }
  }
}

TEST(KinematicModel, JacobianMatchesMjJacSite) {
  const KinematicModel model = LoadTestModel();
  const mjModel* m = model.mj_model();
  mjData* d = mj_makeData(m);
  std::mt19937_64 rng(8);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = RandomPose(model, &rng);
    KinematicsResult r;
    model.Evaluate(q, {}, {}, true, &r);
    const Eigen::VectorXd qpos = ReferenceQpos(q);
    std::copy(qpos.data(), qpos.data() + qpos.size(), d->qpos);
    mj_kinematics(m, d);
    mj_comPos(m, d);
    // Map MuJoCo dofs (nv = 6 + 2 + 3 + 1 + 2) to our coordinates.
    Eigen::MatrixXd map = Eigen::MatrixXd::Zero(m->nv, model.num_coordinates());
    const Eigen::Matrix3d root_rot = Eigen::AngleAxisd(q.segment<3>(3).norm(), q.segment<3>(3).normalized()).toRotationMatrix();
    map.block<3, 3>(0, 0).setIdentity();
    map.block<3, 3>(3, 3) = root_rot.transpose() * LeftJacobianSO3(q.segment<3>(3));  // local angular velocity
    map(6, 6) = 1;
    map(7, 7) = 1;
    const Eigen::Matrix3d ball_rot = Eigen::AngleAxisd(q.segment<3>(8).norm(), q.segment<3>(8).normalized()).toRotationMatrix();
    map.block<3, 3>(8, 8) = ball_rot.transpose() * LeftJacobianSO3(q.segment<3>(8));
    map(11, 11) = 1;
    const double d1 = D1(q[6]);
    map(12, 6) = DD1(q[6]);
    map(13, 6) = DD2(d1) * DD1(q[6]);
    for (int k = 0; k < model.num_markers(); ++k) {
      Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> jacp(3, m->nv);
      mj_jacSite(m, d, jacp.data(), nullptr, mj_name2id(m, mjOBJ_SITE, model.markers()[k].site.c_str()));
      const Eigen::MatrixXd expected = jacp * map;
      EXPECT_LT((expected - r.dmarkers_dcoordinates.middleRows<3>(3 * k)).cwiseAbs().maxCoeff(), 1e-10)
          << "marker " << model.markers()[k].keypoint;
    }
  }
  mj_deleteData(d);
}

TEST(KinematicModel, CouplingsFollowTheirPolynomial) {
  const KinematicModel model = LoadTestModel();
  Eigen::VectorXd q = model.NeutralCoordinates();
  for (double h1 : {-0.8, 0.0, 0.3, 0.9}) {
    q[6] = h1;
    const Eigen::VectorXd qpos = model.ToQpos(q);
    EXPECT_NEAR(qpos[14], D1(h1), 1e-15);
    EXPECT_NEAR(qpos[15], D2(D1(h1)), 1e-15);
  }
}

TEST(KinematicModel, BatchEqualsSingleFrames) {
  const KinematicModel model = LoadTestModel();
  std::mt19937_64 rng(2);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> qs(7, model.num_coordinates());
  for (int t = 0; t < 7; ++t) qs.row(t) = RandomPose(model, &rng).transpose();
  Eigen::VectorXd s(3);
  s << 1.1, 0.9, 1.0;
  const MarkerPoints batch = model.MarkersBatch(qs, s);
  std::vector<KinematicsResult> results;
  model.EvaluateBatch(qs, s, {}, true, &results);
  ASSERT_EQ(results.size(), 7u);
  for (int t = 0; t < 7; ++t) {
    KinematicsResult single;
    model.Evaluate(qs.row(t).transpose(), s, {}, true, &single);
    EXPECT_EQ(batch.middleRows(t * model.num_markers(), model.num_markers()), single.markers);
    EXPECT_EQ(results[t].dmarkers_dcoordinates, single.dmarkers_dcoordinates);
  }
}

TEST(KinematicModel, ReusedResultEqualsFreshResult) {
  const KinematicModel model = LoadTestModel();
  std::mt19937_64 rng(4);
  KinematicsResult reused;
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = RandomPose(model, &rng);
    KinematicsResult fresh;
    model.Evaluate(q, Eigen::Vector3d(1.1, 0.9, 1.2), {}, true, &fresh);
    model.Evaluate(q, Eigen::Vector3d(1.1, 0.9, 1.2), {}, true, &reused);
    EXPECT_EQ(fresh.dmarkers_dcoordinates, reused.dmarkers_dcoordinates);
    EXPECT_EQ(fresh.dmarkers_dscales, reused.dmarkers_dscales);
  }
}

TEST(KinematicModel, CompactJacobianEqualsDenseExactly) {
  const KinematicModel model = LoadTestModel();
  const int nm = model.num_markers();
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-0.01, 0.01);
  KinematicsResult compact;  // reused across poses and forms
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomPose(model, &rng);
    const Eigen::Vector3d s(1.2, 0.8, 1.05);
    MarkerPoints o(nm, 3);
    for (int i = 0; i < o.size(); ++i) o.data()[i] = trial % 2 == 0 ? u(rng) : 0.0;
    KinematicsResult dense;
    model.Evaluate(q, s, o, JacobianForm::kDense, &dense);
    if (trial == 3) model.Evaluate(q, s, o, JacobianForm::kDense, &compact);  // a dense call between
    model.Evaluate(q, s, o, JacobianForm::kCompact, &compact);
    EXPECT_EQ(compact.markers, dense.markers);
    EXPECT_EQ(compact.dmarkers_dscales, dense.dmarkers_dscales);
    ASSERT_EQ(compact.dmarker_doffset.size(), dense.dmarker_doffset.size());
    for (int m = 0; m < nm; ++m) EXPECT_EQ(compact.dmarker_doffset[m], dense.dmarker_doffset[m]);
    ASSERT_EQ(compact.compact_offsets.size(), static_cast<size_t>(nm + 1));
    EXPECT_EQ(compact.compact_offsets[0], 0);
    EXPECT_EQ(compact.compact_offsets[nm], compact.dmarkers_dcoordinates_compact.size());
    for (int m = 0; m < nm; ++m) {
      const std::vector<int>& deps = model.markers()[m].coordinates;
      const auto block = compact.CompactJacobian(m);
      ASSERT_EQ(block.cols(), static_cast<Eigen::Index>(deps.size()));
      for (size_t i = 0; i < deps.size(); ++i)
        EXPECT_EQ(block.col(i), dense.dmarkers_dcoordinates.middleRows<3>(3 * m).col(deps[i]))
            << "marker " << m << " coordinate " << deps[i];
    }
    // The bool overload is the dense form.
    KinematicsResult by_bool;
    model.Evaluate(q, s, o, true, &by_bool);
    EXPECT_EQ(by_bool.dmarkers_dcoordinates, dense.dmarkers_dcoordinates);
  }
}

TEST(KinematicModel, ZeroOffsetsEqualNoOffsetsAndJets) {
  // Zero offsets take the kernel's no-offset path: the values must not change,
  // and Jets with zero-valued offsets (whose derivatives are not zero) must
  // still agree exactly with the double path.
  const KinematicModel model = LoadTestModel();
  const int nq = model.num_coordinates(), ng = model.num_scales(), nm = model.num_markers();
  using Jet = ceres::Jet<double, 15>;
  std::mt19937_64 rng(22);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = RandomPose(model, &rng);
    const Eigen::Vector3d s(0.9, 1.1, 1.3);
    KinematicsResult none, zero;
    model.Evaluate(q, s, {}, true, &none);
    model.Evaluate(q, s, model.ZeroOffsets(), true, &zero);
    EXPECT_EQ(none.markers, zero.markers);
    EXPECT_EQ(none.dmarkers_dcoordinates, zero.dmarkers_dcoordinates);
    std::vector<Jet> jq(nq), js(ng), jo(3 * nm), jx(3 * nm);
    for (int i = 0; i < nq; ++i) jq[i] = Jet(q[i]);
    for (int i = 0; i < ng; ++i) js[i] = Jet(s[i]);
    for (int i = 0; i < 3 * nm; ++i) jo[i] = Jet(0.0, i % 15);
    model.Markers(jq.data(), js.data(), jo.data(), jx.data());
    for (int i = 0; i < 3 * nm; ++i) {
      ASSERT_EQ(jx[i].a, zero.markers.data()[i]) << "element " << i;
      for (int k = 0; k < 3; ++k) EXPECT_EQ(jx[i].v[(3 * (i / 3) + k) % 15], zero.dmarker_doffset[i / 3](i % 3, k));
    }
  }
}

// Hinges along every signed unit axis (the kernel's shortcut for them) and a
// general axis, against mj_kinematics and mj_jacSite, with Jets equal to doubles.
constexpr char kUnitAxesModel[] = R"(
<mujoco model="unit_axes">
  <compiler angle="radian"/>
  <worldbody>
    <body name="b0" pos="0 0 1" euler="0.2 0.1 -0.3">
      <joint name="px" type="hinge" axis="1 0 0"/>
      <joint name="ny" type="hinge" axis="0 -1 0" ref="0.3"/>
      <geom size="0.05"/>
      <site name="s0" pos="0.1 0 0"/>
      <body name="b1" pos="0 0.2 0">
        <joint name="nx" type="hinge" axis="-1 0 0"/>
        <joint name="py" type="hinge" axis="0 1 0"/>
        <joint name="pz" type="hinge" axis="0 0 1"/>
        <geom size="0.05"/>
        <site name="s1" pos="0 0 0"/>
        <body name="b2" pos="0.1 0.1 -0.2">
          <joint name="nz" type="hinge" axis="0 0 -1"/>
          <joint name="g" type="hinge" axis="0.3 -0.2 0.9"/>
          <geom size="0.05"/>
          <site name="s2" pos="0.03 -0.02 0.01"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
)";

TEST(KinematicModel, UnitAxisHingesMatchMujoco) {
  testing::TempDir dir;
  const std::string path = dir.File("unit_axes.xml");
  testing::WriteFile(path, kUnitAxesModel);
  const KinematicModel model = KinematicModel::Load(path, MarkerMap::FromLists({"a", "b", "c"}, {"s0", "s1", "s2"}));
  ASSERT_EQ(model.num_coordinates(), 7);
  const mjModel* m = model.mj_model();
  mjData* d = mj_makeData(m);
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::VectorXd q(7);
    for (int i = 0; i < 7; ++i) q[i] = u(rng);
    KinematicsResult r;
    model.Evaluate(q, {}, {}, true, &r);
    std::copy(q.data(), q.data() + 7, d->qpos);  // nq = nv = 7, qpos = coordinates
    mj_kinematics(m, d);
    mj_comPos(m, d);
    for (int k = 0; k < 3; ++k) {
      EXPECT_LT((r.markers.row(k).transpose() - MujocoSite(m, d, model.markers()[k].site)).norm(), 1e-12);
      Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> jacp(3, m->nv);
      mj_jacSite(m, d, jacp.data(), nullptr, k);
      EXPECT_LT((jacp - r.dmarkers_dcoordinates.middleRows<3>(3 * k)).cwiseAbs().maxCoeff(), 1e-12);
    }
    using Jet = ceres::Jet<double, 7>;
    std::vector<Jet> jq(7), jx(9);
    for (int i = 0; i < 7; ++i) jq[i] = Jet(q[i], i);
    const Jet one(1.0);
    model.Markers(jq.data(), &one, static_cast<const Jet*>(nullptr), jx.data());
    for (int i = 0; i < 9; ++i) {
      ASSERT_EQ(jx[i].a, r.markers.data()[i]);
      for (int c = 0; c < 7; ++c) EXPECT_NEAR(jx[i].v[c], r.dmarkers_dcoordinates(i, c), 1e-12);
    }
  }
  mj_deleteData(d);
}

TEST(KinematicModel, BadInputsGiveClearErrors) {
  const KinematicModel model = LoadTestModel();
  Eigen::VectorXd q = model.NeutralCoordinates();
  try {
    model.Markers(q.head(10));
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("expected 12 coordinates"));
    EXPECT_THAT(e.what(), HasSubstr("got 10"));
  }
  q[7] = std::nan("");
  try {
    model.Markers(q);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("coordinate 7 (h2) is nan"));
  }
  q[7] = 0;
  EXPECT_THROW(model.Markers(q, Eigen::VectorXd::Ones(2)), Error);
  try {
    model.Markers(q, Eigen::Vector3d(1, -1, 1));
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("scale of group 'g1' is -1"));
  }
  MarkerPoints o = model.ZeroOffsets();
  o(2, 1) = INFINITY;
  try {
    model.Markers(q, {}, o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("offset of marker 'c'"));
  }
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> qs(3, 12);
  for (int t = 0; t < 3; ++t) qs.row(t) = model.NeutralCoordinates().transpose();
  qs(2, 0) = std::nan("");
  try {
    model.MarkersBatch(qs);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("frame 2: coordinate 0 (root_tx)"));
  }
  EXPECT_THAT([&] { model.CoordinateIndex("h3"); },
              ::testing::ThrowsMessage<Error>(::testing::AllOf(HasSubstr("Did you mean 'h1'"), HasSubstr("root_tx"))));
}

TEST(KinematicModel, MalformedMjcfPassesOnMujocoMessage) {
  testing::TempDir dir;
  const std::string path = dir.File("broken.xml");
  testing::WriteFile(path, "<mujoco><worldbody><body><joint type=\"hinge\" axis=\"0 0\"/></body>");
  try {
    KinematicModel::Load(path, TestMap());
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("broken.xml"));
    EXPECT_THAT(e.what(), HasSubstr("MuJoCo could not load it"));
  }
  EXPECT_THAT([&] { KinematicModel::Load(dir.File("absent.xml"), TestMap()); },
              ::testing::ThrowsMessage<Error>(HasSubstr("absent.xml' cannot be read")));
}

TEST(KinematicModel, MapNamingMissingSiteOrBodyFails) {
  Fixture f;
  const MarkerMap bad_site = MarkerMap::FromLists({"a"}, {"s_tipp"});
  EXPECT_THAT([&] { KinematicModel::Load(f.path, bad_site); },
              ::testing::ThrowsMessage<Error>(::testing::AllOf(
                  HasSubstr("keypoint 'a'"), HasSubstr("Unknown site"), HasSubstr("'s_tipp'"),
                  HasSubstr("Did you mean 's_tip'"))));
  std::vector<ScaleGroupSpec> groups(1);
  groups[0].name = "g";
  groups[0].bodies = {"uper"};
  const MarkerMap bad_body = MarkerMap::FromLists({"a"}, {"s_tip"}, groups);
  EXPECT_THAT([&] { KinematicModel::Load(f.path, bad_body); },
              ::testing::ThrowsMessage<Error>(::testing::AllOf(
                  HasSubstr("scale group 'g'"), HasSubstr("Unknown body"), HasSubstr("'uper'"))));
}

TEST(MarkerMap, FromConfigReportsFileAndLine) {
  ConfigNode root = ConfigNode::Map(SourceMark{"map.yaml", 1, 1});
  ConfigNode markers = ConfigNode::Map(SourceMark{"map.yaml", 2, 1});
  markers.Set("wrist", ConfigNode::Scalar("wrist_site", SourceMark{"map.yaml", 3, 10}),
              SourceMark{"map.yaml", 3, 3});
  root.Set("markers", markers, SourceMark{"map.yaml", 2, 1});
  const MarkerMap map = MarkerMap::FromConfig(root);
  ASSERT_EQ(map.markers().size(), 1u);
  EXPECT_EQ(map.markers()[0].mark.line, 3);
  Fixture f;
  EXPECT_THAT([&] { KinematicModel::Load(f.path, map); },
              ::testing::ThrowsMessage<Error>(HasSubstr("map.yaml:3: keypoint 'wrist'")));

  ConfigNode typo = root;
  typo.Set("scale_group", ConfigNode::Map(), SourceMark{"map.yaml", 7, 1});
  EXPECT_THAT([&] { MarkerMap::FromConfig(typo); },
              ::testing::ThrowsMessage<Error>(::testing::AllOf(
                  HasSubstr("map.yaml:7"), HasSubstr("Did you mean 'scale_groups'"))));

  ConfigNode with_set = root;
  with_set.Set("keypoint_set", ConfigNode::Scalar("arm_hand_28"), SourceMark{"map.yaml", 1, 1});
  EXPECT_THAT([&] { MarkerMap::FromConfig(with_set); },
              ::testing::ThrowsMessage<Error>(HasSubstr("without a site: sternum, clavicle")));
}

TEST(LeftJacobianSO3, MatchesFiniteDifferencesOfRotation) {
  for (const Eigen::Vector3d& r : {Eigen::Vector3d(0.3, -1.2, 0.7), Eigen::Vector3d(1e-6, 0, 2e-6)}) {
    const Eigen::Vector3d y(0.2, -0.5, 0.9);
    auto rot = [](const Eigen::Vector3d& v) {
      const double a = v.norm();
      return a > 0 ? Eigen::AngleAxisd(a, v / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
    };
    const Eigen::Matrix3d analytic = -(Eigen::Matrix3d() << 0, -(rot(r) * y).z(), (rot(r) * y).y(),
                                       (rot(r) * y).z(), 0, -(rot(r) * y).x(), -(rot(r) * y).y(),
                                       (rot(r) * y).x(), 0).finished() * LeftJacobianSO3(r);
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d rp = r, rm = r;
      rp[k] += 1e-6;
      rm[k] -= 1e-6;
      const Eigen::Vector3d fd = (rot(rp) * y - rot(rm) * y) / 2e-6;
      EXPECT_LT((fd - analytic.col(k)).norm(), 1e-8);
    }
  }
}

}  // namespace
}  // namespace hb
