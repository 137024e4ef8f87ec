// The shipped model (models/arm_hand_right.xml + .map.yaml, loaded through the
// YAML loader) and the `handbench model` commands.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <random>
#include <sstream>

#include "core/error.h"
#include "core/keypoint_set.h"
#include "core/kinematics.h"
#include "core/options.h"
#include "experiments/model_commands.h"
#include "experiments/yaml_config.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

const std::string& ModelPath() {
  static const std::string path = testing::SourcePath("models/arm_hand_right.xml");
  return path;
}

const KinematicModel& Shipped() {
  static const KinematicModel* model = new KinematicModel(LoadKinematicModel(ModelPath()));
  return *model;
}

Eigen::VectorXd RandomPose(const KinematicModel& model, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(0, 1);
  Eigen::VectorXd q(model.num_coordinates());
  for (int i = 0; i < model.num_coordinates(); ++i) {
    const Coordinate& c = model.coordinates()[i];
    if (c.limited) {
      q[i] = c.lower + (c.upper - c.lower) * u(*rng);
    } else {
      q[i] = c.unit == CoordinateUnit::kMetre ? 2 * u(*rng) - 1 : 3.4 * u(*rng) - 1.7;
    }
  }
  return q;
}

Eigen::Vector3d Marker(const MarkerPoints& x, const std::string& name) {
  return x.row(Shipped().MarkerIndex(name)).transpose();
}

constexpr double kStature = 1.75;
constexpr double kHandLength = 0.108 * kStature;

TEST(ShippedModel, DegreesOfFreedomSitesAndGroups) {
  const KinematicModel& model = Shipped();
  const mjModel* m = model.mj_model();
  EXPECT_EQ(model.num_coordinates(), 6 + 28);  // root + 7 arm + 21 hand
  EXPECT_EQ(model.CoordinateNames()[0], "root_tx");
  EXPECT_EQ(model.CoordinateNames()[5], "root_rz");
  EXPECT_EQ(m->nsite, 28);
  EXPECT_EQ(model.KeypointNames(), KeypointSet::ArmHand28().names());
  ASSERT_EQ(model.couplings().size(), 2u);
  EXPECT_EQ(model.joints()[model.couplings()[0].dependent].name, "ring_cmc_flexion");
  EXPECT_EQ(model.joints()[model.couplings()[1].dependent].name, "little_cmc_flexion");
  std::vector<std::string> groups;
  for (const ScaleGroup& g : model.scale_groups()) groups.push_back(g.name);
  EXPECT_THAT(groups, ::testing::ElementsAre("humerus", "ulna", "radius", "hand", "fingers"));
  int geoms_per_body[64] = {};
  for (int g = 0; g < m->ngeom; ++g) {
    ++geoms_per_body[m->geom_bodyid[g]];
    EXPECT_TRUE(m->geom_type[g] == mjGEOM_CAPSULE || m->geom_type[g] == mjGEOM_ELLIPSOID);
  }
  for (int b = 1; b < m->nbody; ++b) EXPECT_GE(geoms_per_body[b], 1) << model.bodies()[b].name;
  // Sparsity lists: a fingertip depends on root, arm and its own digit only.
  EXPECT_EQ(model.markers()[model.MarkerIndex("index_tip")].coordinates.size(), 6u + 7 + 4);
  EXPECT_EQ(model.markers()[model.MarkerIndex("ring_tip")].coordinates.size(), 6u + 7 + 4);
  EXPECT_EQ(model.markers()[model.MarkerIndex("thumb_tip")].coordinates.size(), 6u + 7 + 5);
  EXPECT_EQ(model.markers()[model.MarkerIndex("sternum")].coordinates.size(), 6u);
  EXPECT_EQ(model.markers()[model.MarkerIndex("elbow_lateral")].coordinates.size(), 6u + 3);
}

// The loader's kinds for the shipped model: the free root gives 3 positions
// and 3 rotation-vector components, every other coordinate is a hinge angle.
TEST(ShippedModel, CoordinateKindsRootFreeRestHinge) {
  const KinematicModel& model = Shipped();
  ASSERT_EQ(model.num_coordinates(), 34);
  for (int q = 0; q < model.num_coordinates(); ++q) {
    const Coordinate& c = model.coordinates()[q];
    const CoordinateKind expected = q < 3   ? CoordinateKind::kFreePosition
                                    : q < 6 ? CoordinateKind::kFreeRotation
                                            : CoordinateKind::kHinge;
    EXPECT_EQ(CoordinateKindName(c.kind), std::string(CoordinateKindName(expected))) << c.name;
    EXPECT_EQ(c.unit, CoordinateKindUnit(c.kind)) << c.name;
  }
  EXPECT_EQ(model.coordinates()[model.CoordinateIndex("elbow_flexion")].kind,
            CoordinateKind::kHinge);
}

TEST(ShippedModel, LimitsInRadiansAndDegrees) {
  const KinematicModel& model = Shipped();
  const Coordinate& elbow = model.coordinates()[model.CoordinateIndex("elbow_flexion")];
  EXPECT_NEAR(elbow.lower, 0, 1e-12);
  EXPECT_NEAR(elbow.upper, 150 * M_PI / 180, 1e-12);
  EXPECT_NEAR(elbow.upper_display(), 150, 1e-9);
  const Coordinate& pronation = model.coordinates()[model.CoordinateIndex("pronation")];
  EXPECT_NEAR(pronation.lower_display(), -80, 1e-9);
  EXPECT_NEAR(pronation.upper, 80 * M_PI / 180, 1e-12);
  const Coordinate& tx = model.coordinates()[0];
  EXPECT_FALSE(tx.limited);
  EXPECT_EQ(tx.unit, CoordinateUnit::kMetre);
}

TEST(ShippedModel, CouplingsMoveDependentByStatedRatio) {
  const KinematicModel& model = Shipped();
  const int ring_cmc = model.mj_model()->jnt_qposadr[model.JointIndex("ring_cmc_flexion")];
  const int little_cmc = model.mj_model()->jnt_qposadr[model.JointIndex("little_cmc_flexion")];
  Eigen::VectorXd q = model.NeutralCoordinates();
  const Eigen::VectorXd before = model.ToQpos(q);
  q[model.CoordinateIndex("ring_mcp_flexion")] += 0.6;
  q[model.CoordinateIndex("little_mcp_flexion")] += 0.4;
  const Eigen::VectorXd after = model.ToQpos(q);
  EXPECT_NEAR(after[ring_cmc] - before[ring_cmc], 0.15 * 0.6, 1e-15);
  EXPECT_NEAR(after[little_cmc] - before[little_cmc], 0.25 * 0.4, 1e-15);
  // The dependent CMC flexion moves the ring MCP marker (it is distal of the CMC).
  EXPECT_GT((Marker(model.Markers(q), "ring_mcp") - Marker(model.Markers(model.NeutralCoordinates()), "ring_mcp")).norm(), 1e-3);
}

// A copy of the mjModel scaled group by group, from the YAML map's body names.
mjModel* ScaledCopy(const KinematicModel& model, const Eigen::VectorXd& s) {
  mjModel* m = mj_copyModel(nullptr, model.mj_model());
  const ConfigNode map = LoadYamlFile(testing::SourcePath("models/arm_hand_right.map.yaml"));
  std::vector<double> body_scale(m->nbody, 1.0);
  int g = 0;
  for (const ConfigEntry& group : map.Find("scale_groups")->entries()) {
    for (const ConfigNode& body : group.value.items())
      body_scale[mj_name2id(m, mjOBJ_BODY, body.scalar().c_str())] *= s[g];
    ++g;
  }
  for (int b = 1; b < m->nbody; ++b)
    for (int k = 0; k < 3; ++k) m->body_pos[3 * b + k] *= body_scale[m->body_parentid[b]];
  for (int i = 0; i < m->nsite; ++i)
    for (int k = 0; k < 3; ++k) m->site_pos[3 * i + k] *= body_scale[m->site_bodyid[i]];
  return m;
}

TEST(ShippedModel, MatchesMjKinematicsFor1000PosesUnitAndRandomScales) {
  const KinematicModel& model = Shipped();
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> scale(0.8, 1.25);
  mjData* d_unit = mj_makeData(model.mj_model());
  for (int trial = 0; trial < 1000; ++trial) {
    const Eigen::VectorXd q = RandomPose(model, &rng);
    const Eigen::VectorXd qpos = model.ToQpos(q);
    for (bool unit : {true, false}) {
      Eigen::VectorXd s = model.UnitScales();
      if (!unit)
        for (int g = 0; g < s.size(); ++g) s[g] = scale(rng);
      mjModel* m = unit ? nullptr : ScaledCopy(model, s);
      const mjModel* ref = unit ? model.mj_model() : m;
      mjData* d = unit ? d_unit : mj_makeData(ref);
      std::copy(qpos.data(), qpos.data() + qpos.size(), d->qpos);
      mj_kinematics(ref, d);
      const MarkerPoints x = model.Markers(q, s);
      for (int k = 0; k < model.num_markers(); ++k) {
        const int site = mj_name2id(ref, mjOBJ_SITE, model.markers()[k].site.c_str());
        ASSERT_LT((x.row(k).transpose() - Eigen::Vector3d(d->site_xpos + 3 * site)).norm(), 1e-9)
            << "trial " << trial << " unit scales " << unit << " marker " << model.markers()[k].keypoint;
      }
      if (!unit) {
        mj_deleteData(d);
        mj_deleteModel(m);
      }
    }
  }
  mj_deleteData(d_unit);
}

TEST(ShippedModel, JacobianMatchesJetsFiniteDifferencesAndMjJacSite) {
  const KinematicModel& model = Shipped();
  const mjModel* m = model.mj_model();
  mjData* d = mj_makeData(m);
  std::mt19937_64 rng(77);
  const int nq = model.num_coordinates(), ng = model.num_scales(), nm = model.num_markers();
  constexpr int kN = 34 + 5;
  using Jet = ceres::Jet<double, kN>;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = RandomPose(model, &rng);
    Eigen::VectorXd s(5);
    s << 1.05, 0.95, 1.1, 0.9, 1.02;
    KinematicsResult r;
    model.Evaluate(q, s, {}, true, &r);

    std::vector<Jet> jq(nq), js(ng), jx(3 * nm);
    for (int i = 0; i < nq; ++i) jq[i] = Jet(q[i], i);
    for (int i = 0; i < ng; ++i) js[i] = Jet(s[i], nq + i);
    model.Markers(jq.data(), js.data(), static_cast<const Jet*>(nullptr), jx.data());
    for (int i = 0; i < 3 * nm; ++i) {
      ASSERT_EQ(jx[i].a, r.markers.data()[i]);  // same code, same operations
      for (int c = 0; c < nq; ++c) ASSERT_NEAR(jx[i].v[c], r.dmarkers_dcoordinates(i, c), 1e-12);
      for (int g = 0; g < ng; ++g) ASSERT_NEAR(jx[i].v[nq + g], r.dmarkers_dscales(i, g), 1e-12);
    }
    // Finite differences, loose (truncation h^2 and rounding eps/h).
    for (int c = 0; c < nq; ++c) {
      Eigen::VectorXd qp = q, qm = q;
      qp[c] += 1e-6;
      qm[c] -= 1e-6;
      const MarkerPoints fd = (model.Markers(qp, s) - model.Markers(qm, s)) / 2e-6;
      for (int i = 0; i < 3 * nm; ++i) ASSERT_NEAR(fd.data()[i], r.dmarkers_dcoordinates(i, c), 1e-7);
    }
    // mj_jacSite after mj_comPos (unit scales), with the root rotation and the
    // couplings mapped onto our coordinates.
    KinematicsResult unit;
    model.Evaluate(q, {}, {}, true, &unit);
    const Eigen::VectorXd qpos = model.ToQpos(q);
    std::copy(qpos.data(), qpos.data() + qpos.size(), d->qpos);
    mj_kinematics(m, d);
    mj_comPos(m, d);
    Eigen::MatrixXd map = Eigen::MatrixXd::Zero(m->nv, nq);
    const Eigen::Vector3d rv = q.segment<3>(3);
    const Eigen::Matrix3d rot = Eigen::AngleAxisd(rv.norm(), rv.normalized()).toRotationMatrix();
    map.block<3, 3>(0, 0).setIdentity();
    map.block<3, 3>(3, 3) = rot.transpose() * LeftJacobianSO3(rv);
    for (int j = 1; j < model.num_joints(); ++j) {
      const KinematicJoint& joint = model.joints()[j];
      const int dof = m->jnt_dofadr[j];
      if (joint.coordinate >= 0) {
        map(dof, joint.coordinate) = 1;
      } else {
        const JointCoupling& k = model.couplings()[joint.coupling];
        map(dof, model.joints()[k.independent].coordinate) = k.polycoef[1];  // linear couplings
      }
    }
    for (int k = 0; k < nm; ++k) {
      Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> jacp(3, m->nv);
      mj_jacSite(m, d, jacp.data(), nullptr, mj_name2id(m, mjOBJ_SITE, model.markers()[k].site.c_str()));
      EXPECT_LT(((jacp * map) - unit.dmarkers_dcoordinates.middleRows<3>(3 * k)).cwiseAbs().maxCoeff(), 1e-10)
          << model.markers()[k].keypoint;
    }
  }
  mj_deleteData(d);
}

TEST(ShippedModel, SegmentLengthsFollowTheCitedAnthropometry) {
  const KinematicModel& model = Shipped();
  const MarkerPoints x = model.Markers(model.NeutralCoordinates());
  KinematicsResult r;
  model.Evaluate(model.NeutralCoordinates(), {}, {}, false, &r);
  auto body_at = [&](const std::string& name) {
    return r.frames.bodies[model.BodyIndex(name)].position;
  };
  // Winter (2009) / Drillis & Contini: fractions of stature; 0.5 mm for 4-decimal rounding.
  EXPECT_NEAR((body_at("ulna") - body_at("humerus")).norm(), 0.186 * kStature, 5e-4);
  EXPECT_NEAR((body_at("carpus") - body_at("ulna")).norm(), 0.146 * kStature, 5e-4);
  EXPECT_NEAR((Marker(x, "middle_tip") - Marker(x, "wrist")).norm(), kHandLength, 5e-4);
  // Buchholz et al. (1992): fractions of hand length, 0.3 mm for rounding.
  struct Seg { const char* from; const char* to; double fraction; };
  const Seg segments[] = {
      {"thumb_cmc", "thumb_mcp", 0.251}, {"thumb_mcp", "thumb_ip", 0.196}, {"thumb_ip", "thumb_tip", 0.158},
      {"index_mcp", "index_pip", 0.265}, {"index_pip", "index_dip", 0.143}, {"index_dip", "index_tip", 0.097},
      {"middle_mcp", "middle_pip", 0.277}, {"middle_pip", "middle_dip", 0.170}, {"middle_dip", "middle_tip", 0.108},
      {"ring_mcp", "ring_pip", 0.259}, {"ring_pip", "ring_dip", 0.165}, {"ring_dip", "ring_tip", 0.107},
      {"little_mcp", "little_pip", 0.206}, {"little_pip", "little_dip", 0.117}, {"little_dip", "little_tip", 0.093}};
  for (const Seg& s : segments)
    EXPECT_NEAR((Marker(x, s.to) - Marker(x, s.from)).norm(), s.fraction * kHandLength, 3e-4)
        << s.from << " -> " << s.to;
  EXPECT_NEAR((Marker(x, "ring_mcp") - body_at("ring_metacarpal")).norm(), 0.336 * kHandLength, 3e-4);
  EXPECT_NEAR((Marker(x, "little_mcp") - body_at("little_metacarpal")).norm(), 0.295 * kHandLength, 3e-4);
}

TEST(ShippedModel, NeutralPoseLooksLikeARightHand) {
  const KinematicModel& model = Shipped();
  const MarkerPoints x = model.Markers(model.NeutralCoordinates());
  const Eigen::Vector3d wrist = Marker(x, "wrist");
  const Eigen::Vector3d distal = (Marker(x, "middle_mcp") - wrist).normalized();
  for (const char* digit : {"index", "middle", "ring", "little"}) {
    const std::string d = digit;
    EXPECT_GT((Marker(x, d + "_tip") - Marker(x, d + "_mcp")).dot(distal), 0.05) << d;
    EXPECT_GT((Marker(x, d + "_pip") - Marker(x, d + "_mcp")).dot(distal), 0.0) << d;
  }
  // Palm normal of a right hand: (index_mcp - wrist) x (little_mcp - wrist).
  const Eigen::Vector3d palm =
      (Marker(x, "index_mcp") - wrist).cross(Marker(x, "little_mcp") - wrist).normalized();
  const Eigen::Vector3d medial = Eigen::Vector3d::UnitY();  // thorax +y = left = medial for the right arm
  EXPECT_GT(palm.dot(medial), 0.9) << "palm faces medially with the arm hanging";
  // Thumb opposed: tip in front of the palm, radial side, pointing distally.
  EXPECT_GT((Marker(x, "thumb_tip") - wrist).dot(palm), 0.03);
  const Eigen::Vector3d radial = (Marker(x, "index_mcp") - Marker(x, "little_mcp")).normalized();
  EXPECT_GT((Marker(x, "thumb_tip") - Marker(x, "middle_mcp")).dot(radial), 0.0);
  EXPECT_GT((Marker(x, "thumb_tip") - Marker(x, "thumb_cmc")).dot(distal), 0.05);
  // Arm landmarks: shoulder lateral of the sternum, hand below the shoulder.
  EXPECT_LT(Marker(x, "shoulder").y(), Marker(x, "sternum").y() - 0.15);
  EXPECT_LT(Marker(x, "wrist").z(), Marker(x, "shoulder").z() - 0.5);
  EXPECT_LT(Marker(x, "elbow_lateral").y(), Marker(x, "elbow_medial").y());
}

TEST(ShippedModel, ArmrestPostureAtNinetyDegreesElbowFlexion) {
  const KinematicModel& model = Shipped();
  const Eigen::VectorXd q = ParsePoseAssignments(model, {"elbow_flexion=90"});
  const MarkerPoints x = model.Markers(q);
  const Eigen::Vector3d elbow = 0.5 * (Marker(x, "elbow_lateral") + Marker(x, "elbow_medial"));
  const Eigen::Vector3d forearm = (Marker(x, "wrist") - elbow).normalized();
  EXPECT_GT(forearm.x(), 0.99) << "forearm horizontal, pointing anteriorly";
  EXPECT_GT(Marker(x, "thumb_tip").z(), Marker(x, "little_mcp").z() + 0.03) << "thumb up";
}

TEST(ShippedModel, MapErrorsNameFileAndLine) {
  testing::TempDir dir;
  const std::string map = dir.File("bad.map.yaml");
  testing::WriteFile(map, "markers:\n  sternum: sternum\n  wrist: wristt\n");
  EXPECT_THAT([&] { LoadKinematicModel(ModelPath(), map); },
              ::testing::ThrowsMessage<Error>(::testing::AllOf(
                  HasSubstr("bad.map.yaml:3"), HasSubstr("'wristt'"), HasSubstr("Did you mean 'wrist'"))));
  testing::WriteFile(map, "markers:\n  wrist: wrist\nscale_groups:\n  hand: [hand, palm]\n");
  EXPECT_THAT([&] { LoadKinematicModel(ModelPath(), map); },
              ::testing::ThrowsMessage<Error>(::testing::AllOf(
                  HasSubstr("bad.map.yaml:4"), HasSubstr("Unknown body 'palm'"))));
  testing::WriteFile(map, "keypoint_set: arm_hand_28\nmarkers:\n  wrist: wrist\n");
  EXPECT_THAT([&] { LoadKinematicModel(ModelPath(), map); },
              ::testing::ThrowsMessage<Error>(HasSubstr("without a site: sternum")));
  // A model without the mapped sites: the shipped map on a one-body model.
  const std::string xml = dir.File("tiny.xml");
  testing::WriteFile(xml, "<mujoco><worldbody><body name=\"b\"><freejoint/><geom size=\"0.1\"/>"
                          "<site name=\"s\"/></body></worldbody></mujoco>");
  EXPECT_THAT([&] { LoadKinematicModel(xml, testing::SourcePath("models/arm_hand_right.map.yaml")); },
              ::testing::ThrowsMessage<Error>(::testing::AllOf(
                  HasSubstr("arm_hand_right.map.yaml:"), HasSubstr("keypoint 'sternum'"),
                  HasSubstr("Unknown site 'sternum'"))));
  EXPECT_THAT([&] { LoadKinematicModel(xml); },
              ::testing::ThrowsMessage<Error>(HasSubstr("tiny.map.yaml' does not exist")));
  testing::WriteFile(xml, "<mujoco><worldbody><body name=\"b\"><joint type=\"hing\"/></body>");
  testing::WriteFile(map, "markers:\n  wrist: s\n");
  EXPECT_THAT([&] { LoadKinematicModel(xml, map); },
              ::testing::ThrowsMessage<Error>(::testing::AllOf(HasSubstr("tiny.xml"),
                                                               HasSubstr("MuJoCo could not load"))));
}

TEST(ModelCommands, InfoListsCoordinatesGroupsMarkersAndLengths) {
  std::ostringstream out;
  ModelInfo(ModelPath(), "", out);
  const std::string text = out.str();
  EXPECT_THAT(text, HasSubstr("34 coordinates, 2 dependent joints"));
  EXPECT_THAT(text, HasSubstr("elbow_flexion"));
  EXPECT_THAT(text, ::testing::ContainsRegex(
                        "elbow_flexion +hinge +ulna +\\(0.000, -1.000, 0.000\\) +0 +150 +deg"));
  EXPECT_THAT(text, ::testing::ContainsRegex(
                        "ring_cmc_flexion .* -6.75 +15 +ring_mcp_flexion +0.0000 0.1500"));
  EXPECT_THAT(text,
              ::testing::ContainsRegex("little_cmc_flexion .* -11.25 +25 +little_mcp_flexion"));
  EXPECT_THAT(text, ::testing::Not(HasSubstr("Warnings")));
  EXPECT_THAT(text, HasSubstr("fingers"));
  EXPECT_THAT(text, ::testing::ContainsRegex("humerus -> ulna +325.5"));
  EXPECT_THAT(text, HasSubstr("thumb_tip"));
}

TEST(ModelCommands, PosePrintsMarkersAndRejectsBadNames) {
  std::ostringstream out;
  ModelPose(ModelPath(), "", {"elbow_flexion=90", "root_tz=0"}, {"humerus=1.1"}, out);
  EXPECT_THAT(out.str(), HasSubstr("middle_tip"));
  const std::string text = out.str();
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 2 + 28);
  const KinematicModel& model = Shipped();
  EXPECT_THAT([&] { ParsePoseAssignments(model, {"elbow_flexon=90"}); },
              ::testing::ThrowsMessage<Error>(::testing::AllOf(
                  HasSubstr("Unknown coordinate 'elbow_flexon'"), HasSubstr("Did you mean 'elbow_flexion'"),
                  HasSubstr("Known: "), HasSubstr("wrist_deviation"))));
  EXPECT_THAT([&] { ParsePoseAssignments(model, {"ring_cmc_flexion=5"}); },
              ::testing::ThrowsMessage<Error>(HasSubstr("follows 'ring_mcp_flexion'")));
  EXPECT_THAT([&] { ParsePoseAssignments(model, {"elbow_flexion=200"}); },
              ::testing::ThrowsMessage<Error>(
                  HasSubstr("200 deg is outside the range of 'elbow_flexion': 0 .. 150 deg")));
  EXPECT_THAT([&] { ParsePoseAssignments(model, {"elbow_flexion=nan"}); },
              ::testing::ThrowsMessage<Error>(HasSubstr("'nan' is not a decimal number")));
  EXPECT_THAT([&] { ParsePoseAssignments(model, {"elbow_flexion"}); },
              ::testing::ThrowsMessage<Error>(HasSubstr("expected NAME=VALUE")));
  EXPECT_THAT([&] { ParseScaleAssignments(model, {"hands=1.1"}); },
              ::testing::ThrowsMessage<Error>(HasSubstr("Did you mean 'hand'")));
  const Eigen::VectorXd q = ParsePoseAssignments(model, {"elbow_flexion=90"});
  EXPECT_NEAR(q[model.CoordinateIndex("elbow_flexion")], M_PI / 2, 1e-15);
}

TEST(ModelCommands, CommandLine) {
  const std::string exe = testing::HandbenchExe();
  if (!std::filesystem::exists(exe)) GTEST_SKIP() << "handbench not built";
  std::string output;
  EXPECT_EQ(testing::RunCommand(exe + " model info " + ModelPath(), &output), 0) << output;
  EXPECT_THAT(output, HasSubstr("pronation"));
  EXPECT_EQ(testing::RunCommand(exe + " model pose " + ModelPath() + " --set elbow_flexion=90", &output), 0);
  EXPECT_THAT(output, HasSubstr("index_tip"));
  EXPECT_NE(testing::RunCommand(exe + " model pose " + ModelPath() + " --set elbow=90", &output), 0);
  EXPECT_THAT(output, HasSubstr("Known: "));
  EXPECT_THAT(output, HasSubstr("elbow_flexion"));
}

// Geoms and sites of the scaled copy sit where their scaled pos puts them in
// their body frame (MuJoCo's "same frame" shortcut would ignore the new pos).
TEST(ShippedModel, ScaledMjModelMovesGeomsAndSitesWithTheScale) {
  const KinematicModel& model = Shipped();
  Eigen::VectorXd s(model.num_scales());
  for (int g = 0; g < s.size(); ++g) s[g] = 0.8 + 0.1 * g;
  mjModel* m = model.ScaledMjModel(s);
  mjData* d = mj_makeData(m);
  mj_kinematics(m, d);
  for (int g = 0; g < m->ngeom; ++g) {
    const int b = m->geom_bodyid[g];
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->xmat + 9 * b);
    const Eigen::Vector3d expected =
        Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * b) + R * Eigen::Map<const Eigen::Vector3d>(m->geom_pos + 3 * g);
    EXPECT_LT((Eigen::Map<const Eigen::Vector3d>(d->geom_xpos + 3 * g) - expected).norm(), 1e-12) << "geom " << g;
  }
  for (int i = 0; i < m->nsite; ++i) {
    const int b = m->site_bodyid[i];
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->xmat + 9 * b);
    const Eigen::Vector3d expected =
        Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * b) + R * Eigen::Map<const Eigen::Vector3d>(m->site_pos + 3 * i);
    EXPECT_LT((Eigen::Map<const Eigen::Vector3d>(d->site_xpos + 3 * i) - expected).norm(), 1e-12) << "site " << i;
  }
  mj_deleteData(d);
  mj_deleteModel(m);
}

// Every dependent joint's range holds what its coupling gives over the range
// of the joint it follows (ring: 0.15 x [-45, 90] = [-6.75, 13.5] deg).
TEST(ShippedModel, CoupledRangesCoverTheirCouplings) {
  const KinematicModel& model = Shipped();
  EXPECT_THAT(CouplingRangeProblems(model), ::testing::IsEmpty());
  ASSERT_EQ(model.couplings().size(), 2u);
  for (const JointCoupling& k : model.couplings()) {
    const KinematicJoint& dep = model.joints()[k.dependent];
    const KinematicJoint& ind = model.joints()[k.independent];
    SCOPED_TRACE(dep.name);
    const double a1 = k.polycoef[1];
    EXPECT_LE(dep.lower, a1 * ind.lower + 1e-12);
    EXPECT_GE(dep.upper, a1 * ind.upper - 1e-12);
  }
  // The ranges before they covered the couplings: both found, with values.
  testing::TempDir dir;
  std::string xml = testing::ReadFile(ModelPath());
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"range=\"-6.75 15\"", "range=\"0 15\""},
        {"range=\"-11.25 25\"", "range=\"0 25\""}}) {
    ASSERT_NE(xml.find(from), std::string::npos) << from;
    xml.replace(xml.find(from), from.size(), to);
  }
  testing::WriteFile(dir.File("old.xml"), xml);
  const KinematicModel old = LoadKinematicModel(
      dir.File("old.xml"), testing::SourcePath("models/arm_hand_right.map.yaml"));
  const std::vector<std::string> problems = CouplingRangeProblems(old);
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_THAT(problems[0],
              ::testing::AllOf(HasSubstr("joint 'ring_cmc_flexion' has range [0, 15] deg"),
                               HasSubstr("'ring_cmc_coupling' moves it through [-6.75, 13.5] deg"),
                               HasSubstr("over the range [-45, 90] deg of 'ring_mcp_flexion'")));
  EXPECT_THAT(problems[1], HasSubstr("through [-11.25, 22.5] deg"));
  std::ostringstream out;
  ModelInfo(dir.File("old.xml"), testing::SourcePath("models/arm_hand_right.map.yaml"), out);
  EXPECT_THAT(out.str(), HasSubstr("\nWarnings\n  model '"));
}

// A non-linear coupling's image includes its interior extreme, and an upper
// limit that is too low is found too.
TEST(ModelCommands, CouplingImageOfAPolynomial) {
  testing::TempDir dir;
  const auto write = [&](const std::string& dep_range) {
    testing::WriteFile(
        dir.File("p.xml"),
        "<mujoco><compiler angle=\"degree\"/><worldbody><body name=\"a\">"
        "<joint name=\"drive\" range=\"-30 60\" limited=\"true\"/><geom size=\"0.1\"/>"
        "<body name=\"b\"><joint name=\"dep\" range=\"" +
            dep_range +
            "\" limited=\"true\"/><geom size=\"0.1\"/><site name=\"s\"/></body></body>"
            "</worldbody><equality><joint name=\"k\" joint1=\"dep\" joint2=\"drive\" "
            "polycoef=\"0 0 -1 0 0\"/></equality></mujoco>");
    testing::WriteFile(dir.File("p.map.yaml"), "markers:\n  wrist: s\n");
    return CouplingRangeProblems(LoadKinematicModel(dir.File("p.xml")));
  };
  // dep = -d^2 (d in rad): 0 at d = 0 (interior), -(60 deg)^2 = -1.0966 rad at the end.
  const double low_deg = -std::pow(M_PI / 3, 2) * 180 / M_PI;
  EXPECT_THAT(write(StrCat(low_deg - 1e-6, " 1")), ::testing::IsEmpty());
  const std::vector<std::string> p = write("-70 -1");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_THAT(p[0], ::testing::AllOf(
                        HasSubstr("has range [-70, -1] deg"),
                        HasSubstr(StrCat("moves it through [", LimitText(low_deg), ", 0] deg"))));
}

TEST(ModelCommands, LimitsPrintedSoRangeErrorsNeverContradict) {
  EXPECT_EQ(LimitText(150.00000000000003), "150");
  EXPECT_EQ(LimitText(44.699999999999996), "44.7");
  EXPECT_EQ(LimitText(44.69), "44.69");
  EXPECT_EQ(LimitText(0.05), "0.05");
  EXPECT_EQ(LimitText(-0.05), "-0.05");
  EXPECT_EQ(LimitText(-1e-17), "0");
  EXPECT_EQ(LimitText(-6.75), "-6.75");
  // A value outside a limit by more than the accepted 1e-9 prints beyond it.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-200, 200);
  for (int i = 0; i < 10000; ++i) {
    const double limit = u(rng);
    const double value = limit + 1.0000001e-9 * (1 + std::abs(u(rng)) * 1e-3);
    EXPECT_LT(std::strtod(LimitText(limit).c_str(), nullptr),
              std::strtod(FormatDouble(value).c_str(), nullptr))
        << FormatDouble(limit) << " " << FormatDouble(value);
  }
  // A model whose limits are not short decimals in degrees (radians in the
  // file) and a +-0.05 m slide.
  testing::TempDir dir;
  testing::WriteFile(dir.File("r.xml"),
                     "<mujoco><compiler angle=\"radian\"/><worldbody><body name=\"a\">"
                     "<joint name=\"cmc_abduction\" range=\"-0.5 0.78\" limited=\"true\"/>"
                     "<joint name=\"slide\" type=\"slide\" range=\"-0.05 0.05\" limited=\"true\"/>"
                     "<geom size=\"0.1\"/><site name=\"s\"/></body></worldbody></mujoco>");
  testing::WriteFile(dir.File("r.map.yaml"), "markers:\n  wrist: s\n");
  const KinematicModel model = LoadKinematicModel(dir.File("r.xml"));
  const double upper = 0.78 * 180 / M_PI;  // 44.690708...
  EXPECT_THAT([&] { ParsePoseAssignments(model, {"cmc_abduction=44.7"}); },
              ::testing::ThrowsMessage<Error>(HasSubstr(
                  StrCat("44.7 deg is outside the range of 'cmc_abduction': ",
                         LimitText(-0.5 * 180 / M_PI), " .. ", LimitText(upper), " deg"))));
  EXPECT_EQ(LimitText(upper), "44.69070802");
  EXPECT_EQ(LimitText(-0.5 * 180 / M_PI), "-28.647889757");
  EXPECT_NO_THROW(ParsePoseAssignments(model, {StrCat("cmc_abduction=", LimitText(upper))}));
  EXPECT_THAT([&] { ParsePoseAssignments(model, {"slide=0.06"}); },
              ::testing::ThrowsMessage<Error>(
                  HasSubstr("0.06 m is outside the range of 'slide': -0.05 .. 0.05 m")));
  std::ostringstream out;
  ModelInfo(dir.File("r.xml"), "", out);
  EXPECT_THAT(out.str(), ::testing::ContainsRegex("slide +slide .* -0.05 +0.05 +m"));
}

TEST(ModelCommands, ValuesMustBeDecimalAndGivenOnce) {
  const KinematicModel& model = Shipped();
  for (const std::string bad :
       {"0x10", "0X1p4", "inf", "-infinity", "nan", " 5", "5 ", "1e", ".", "+", "1,5", "5deg"}) {
    SCOPED_TRACE(bad);
    EXPECT_THAT(
        [&] { ParsePoseAssignments(model, {"elbow_flexion=" + bad}); },
        ::testing::ThrowsMessage<Error>(::testing::AllOf(
            HasSubstr("--set 'elbow_flexion=" + bad + "'"), HasSubstr("is not a decimal number"))));
  }
  EXPECT_THAT([&] { ParseScaleAssignments(model, {"hand=0x1"}); },
              ::testing::ThrowsMessage<Error>(HasSubstr("is not a decimal number")));
  EXPECT_THAT([&] { ParsePoseAssignments(model, {"elbow_flexion=1e999"}); },
              ::testing::ThrowsMessage<Error>(HasSubstr("is not a finite number")));
  const int elbow = model.CoordinateIndex("elbow_flexion");
  for (const auto& [text, deg] : std::vector<std::pair<std::string, double>>{
           {"16", 16}, {"+16", 16}, {"1.6e1", 16}, {"16.", 16}, {".5", 0.5}, {"5E-1", 0.5}}) {
    SCOPED_TRACE(text);
    EXPECT_NEAR(ParsePoseAssignments(model, {"elbow_flexion=" + text})[elbow], deg * M_PI / 180,
                1e-15);
  }
  EXPECT_THAT(
      [&] {
        ParsePoseAssignments(model, {"elbow_flexion=10", "wrist_flexion=5", "elbow_flexion=20"});
      },
      ::testing::ThrowsMessage<Error>(HasSubstr(
          "--set 'elbow_flexion=20': 'elbow_flexion' is already set by --set 'elbow_flexion=10'")));
  EXPECT_THAT(
      [&] {
        ParseScaleAssignments(model, {"hand=1.1", "hand=1.2"});
      },
      ::testing::ThrowsMessage<Error>(HasSubstr("'hand' is already set by --scale 'hand=1.1'")));
}

TEST(ModelCommands, MissingModelFileIsNamed) {
  std::ostringstream out;
  EXPECT_THAT([&] { ModelInfo("missing.xml", "", out); },
              ::testing::ThrowsMessage<Error>(HasSubstr("model 'missing.xml': no such file")));
  EXPECT_THAT([&] { ModelInfo("missing.xml", "", out); },
              ::testing::ThrowsMessage<Error>(::testing::Not(HasSubstr("marker map"))));
  testing::TempDir dir;
  EXPECT_THAT([&] { LoadKinematicModel(dir.path()); },
              ::testing::ThrowsMessage<Error>(HasSubstr("is not a file")));
}

}  // namespace
}  // namespace hb
