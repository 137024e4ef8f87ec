#include "results/hdf5_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "core/error.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

Rig TwoCameraRig() {
  Camera a("cam_a", 2048, 1536, LensModel::FromName("OPENCV8"),
           {1740, 1741, 1023.5, 767.5, -0.1, 0.02, 1e-4, -2e-4, 0.001, 0, 0, 0},
           RigidTransform({0.1, -0.2, 0.05}, {0.2, 0.1, 2.0}));
  Camera b("cam_b", 1280, 1024, LensModel::FromName("PINHOLE"), {1000, 1000, 639.5, 511.5},
           RigidTransform({0, 0.7, 0}, {-0.5, 0, 2.5}));
  return Rig({a, b});
}

Trial MakeTrial(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Trial t;
  t.id = "s01_A_1";
  t.subject = "s01";
  t.task = "A";
  t.rig = TwoCameraRig();
  t.keypoints = KeypointSet::ArmHand28();
  const int T = 5, C = 2, J = 28;
  Observations2D obs(T, C, t.keypoints, 30);
  for (int f = 0; f < T; ++f)
    for (int c = 0; c < C; ++c)
      for (int j = 0; j < J; ++j)
        if ((f + c + j) % 7) obs.Set(f, c, j, 1000 + 500 * u(rng), 700 + 400 * u(rng),
                                     0.5 + 0.5 * u(rng) * u(rng));
  t.observations["rtm_hand5"] = obs;
  GroundTruth gt;
  gt.keypoints_in_world = Points3D(T, J);
  for (double& x : gt.keypoints_in_world.mutable_data()) x = u(rng);
  gt.joint_names = {"q0", "q1", "q2"};
  gt.joint_angles.resize(T * 3);
  for (double& x : gt.joint_angles) x = u(rng);
  gt.scale_group_names = {"humerus", "hand"};
  gt.scales = {1.02, 0.97};
  gt.marker_offsets_m.assign(J * 3, 0.001);
  gt.occluded.assign(T * C * J, 0);
  gt.occluded[17] = 1;
  t.ground_truth = gt;
  return t;
}

Reconstruction MakeReconstruction() {
  Reconstruction r;
  r.keypoints_in_world = Points3D(5, 28);
  for (size_t i = 0; i < r.keypoints_in_world.data().size(); ++i)
    r.keypoints_in_world.mutable_data()[i] = i % 11 ? 0.001 * i : NAN;
  r.point_status.assign(5 * 28, PointStatus::kValid);
  r.point_status[3] = PointStatus::kTooFewViews;
  r.point_confidence.assign(5 * 28, 0.75);
  r.summary = {12, 10.5, 0.25, 1.5, true, "CONVERGENCE"};
  return r;
}

TEST(ResultFile, RoundTripsATrialAndAReconstruction) {
  testing::TempDir dir;
  const std::string path = dir.File("data.h5");
  const Trial trial = MakeTrial(1);
  {
    ResultFile f = ResultFile::Create(path);
    f.WriteMeta({"seed: 7\n", 7, "0.1.0 (abc)", {{"mujoco", "2.2.2"}}, "dataset"});
    f.WriteRig(trial.rig);
    f.WriteTrial(trial);
    f.WriteReconstruction(trial.id, "rtm_hand5", "dlt", MakeReconstruction());
  }
  const ResultFile f = ResultFile::Open(path);
  const RunMetadata m = f.ReadMeta();
  EXPECT_EQ(m.config_yaml, "seed: 7\n");
  EXPECT_EQ(m.seed, 7u);
  EXPECT_EQ(m.dependency_versions.at(0).second, "2.2.2");
  EXPECT_EQ(f.TrialIds(), std::vector<std::string>{"s01_A_1"});
  const Trial back = f.ReadTrial("s01_A_1");
  EXPECT_EQ(back.subject, "s01");
  EXPECT_EQ(back.task, "A");
  ASSERT_EQ(back.rig.size(), 2u);
  EXPECT_EQ(back.rig[0].intrinsics(), trial.rig[0].intrinsics());
  EXPECT_EQ(back.rig[0].lens().Name(), "LENSMODEL_OPENCV8");
  EXPECT_EQ(back.rig[1].cam_from_world().ToRt(), trial.rig[1].cam_from_world().ToRt());
  EXPECT_EQ(back.keypoints, trial.keypoints);
  const Observations2D& o = back.observations.at("rtm_hand5");
  const Observations2D& o0 = trial.observations.at("rtm_hand5");
  for (size_t i = 0; i < o.data().size(); ++i) {
    const Detection2D &a = o.data()[i], &b = o0.data()[i];
    EXPECT_TRUE((a.u == b.u || (std::isnan(a.u) && std::isnan(b.u))) && a.confidence == b.confidence);
  }
  EXPECT_EQ(o.timestamps_s(), o0.timestamps_s());
  ASSERT_TRUE(back.ground_truth.has_value());
  EXPECT_EQ(back.ground_truth->keypoints_in_world.data(),
            trial.ground_truth->keypoints_in_world.data());
  EXPECT_EQ(back.ground_truth->joint_angles, trial.ground_truth->joint_angles);
  EXPECT_EQ(back.ground_truth->occluded, trial.ground_truth->occluded);
  EXPECT_EQ(back.ground_truth->scales, trial.ground_truth->scales);
  const Reconstruction r = f.ReadReconstruction(trial.id, "rtm_hand5", "dlt");
  const Reconstruction r0 = MakeReconstruction();
  EXPECT_EQ(r.point_status, r0.point_status);
  EXPECT_EQ(r.summary.iterations, 12);
  EXPECT_EQ(r.summary.message, "CONVERGENCE");
  EXPECT_TRUE(std::isnan(r.keypoints_in_world.data()[0]));
  EXPECT_EQ(r.keypoints_in_world.data()[5], r0.keypoints_in_world.data()[5]);
  EXPECT_EQ(f.Methods(trial.id, "rtm_hand5"), std::vector<std::string>{"dlt"});
}

TEST(ResultFile, SameContentGivesByteIdenticalFiles) {
  testing::TempDir dir;
  for (const char* name : {"a.h5", "b.h5"}) {
    ResultFile f = ResultFile::Create(dir.File(name));
    const Trial t = MakeTrial(3);
    f.WriteMeta({"x: 1\n", 3, "v", {}, "dataset"});
    f.WriteRig(t.rig);
    f.WriteTrial(t);
  }
  EXPECT_EQ(testing::ReadFile(dir.File("a.h5")), testing::ReadFile(dir.File("b.h5")));
}

// Recordings carry a video path per camera; files written without them
// (synthetic trials, files from before video paths existed) still read.
TEST(ResultFile, RoundTripsVideoPathsAndReadsFilesWithout) {
  testing::TempDir dir;
  const std::string path = dir.File("v.h5");
  Trial with = MakeTrial(5);
  with.id = "rec1";
  with.ground_truth.reset();
  with.video_paths = {"/data/rec1/videos/cam_a.mp4", ""};
  Trial bad = with;
  bad.id = "rec2";
  bad.video_paths = {"/data/rec2/only_one.mp4"};
  {
    ResultFile f = ResultFile::Create(path);
    f.WriteMeta({"x: 1\n", 5, "v", {}, "dataset"});
    f.WriteRig(with.rig);
    f.WriteTrial(MakeTrial(5));
    f.WriteTrial(with);
    try {
      f.WriteTrial(bad);
      FAIL() << "a video path count other than the camera count was written";
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr("trial 'rec2': 1 video paths for a rig of 2 cameras"));
    }
  }
  const ResultFile f = ResultFile::Open(path);
  EXPECT_TRUE(f.ReadTrial("s01_A_1").video_paths.empty());
  EXPECT_EQ(f.ReadTrial("rec1").video_paths, with.video_paths);
}

// /meta keeps the experiment as written (`config`) and, in merged results,
// the effective experiment next to it; files without the latter read as "".
TEST(ResultFile, EffectiveConfigIsOptionalInMeta) {
  testing::TempDir dir;
  const std::string path = dir.File("m.h5");
  {
    ResultFile f = ResultFile::Create(path);
    f.WriteMeta({"name: x\n", 1, "v", {}, "results"});
    EXPECT_EQ(f.ReadEffectiveConfig(), "");
    f.WriteEffectiveConfig("name: x\nseed: 1\n");
    EXPECT_EQ(f.ReadEffectiveConfig(), "name: x\nseed: 1\n");
    EXPECT_EQ(f.ReadMeta().config_yaml, "name: x\n");
    // A new /meta makes the old effective config stale: it is removed.
    f.WriteMeta({"name: y\n", 1, "v", {}, "results"});
    EXPECT_EQ(f.ReadEffectiveConfig(), "");
    f.WriteEffectiveConfig("name: y\nseed: 1\n");
  }
  EXPECT_EQ(ResultFile::Open(path).ReadEffectiveConfig(), "name: y\nseed: 1\n");
}

TEST(ResultFile, IsReadableWithH5pyAlone) {
  std::string out;
  if (testing::RunCommand("/usr/bin/python3 -c 'import h5py'", &out) != 0)
    GTEST_SKIP() << "h5py not installed: " << out;
  testing::TempDir dir;
  const std::string path = dir.File("d.h5");
  {
    ResultFile f = ResultFile::Create(path);
    const Trial t = MakeTrial(4);
    f.WriteMeta({"x: 1\n", 4, "v", {}, "dataset"});
    f.WriteRig(t.rig);
    f.WriteTrial(t);
  }
  const std::string script =
      "import h5py; f = h5py.File('" + path + "', 'r'); "
      "d = f['trials/s01_A_1/detections/rtm_hand5/uvc']; "
      "g = f['trials/s01_A_1/ground_truth/keypoints_in_world']; "
      "print(d.shape, g.shape, g.attrs['units'], f['meta'].attrs['seed'], "
      "list(f['rig'].attrs['camera_names']))";
  ASSERT_EQ(testing::RunCommand("/usr/bin/python3 -c \"" + script + "\"", &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("(5, 2, 28, 3) (5, 28, 3) m 4 ['cam_a', 'cam_b']"));
}

TEST(ResultFile, BadFilesGiveClearErrors) {
  testing::TempDir dir;
  try {
    ResultFile::Open(dir.File("missing.h5"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("missing.h5: cannot open"));
  }
  testing::WriteFile(dir.File("text.h5"), "not hdf5 at all");
  EXPECT_THROW(ResultFile::Open(dir.File("text.h5")), Error);
  // A truncated file: write a real one, then cut it.
  {
    ResultFile f = ResultFile::Create(dir.File("full.h5"));
    const Trial t = MakeTrial(5);
    f.WriteRig(t.rig);
    f.WriteTrial(t);
  }
  const std::string bytes = testing::ReadFile(dir.File("full.h5"));
  testing::WriteFile(dir.File("cut.h5"), bytes.substr(0, bytes.size() / 2));
  try {
    ResultFile f = ResultFile::Open(dir.File("cut.h5"));
    f.ReadTrial("s01_A_1");
    FAIL() << "a truncated file was read as complete";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cut.h5"));
  }
  try {
    ResultFile::Create(dir.File("no/such/dir/x.h5"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot create HDF5 file"));
  }
  const ResultFile ok = ResultFile::Open(dir.File("full.h5"));
  EXPECT_THROW(ok.ReadTrial("nope"), Error);
  EXPECT_THROW(ok.ReadReconstruction("s01_A_1", "rtm_hand5", "dlt"), Error);
  EXPECT_THROW(ok.ReadMeta(), Error);
}

TEST(ResultFile, RejectsNamesThatAreNotGroupNames) {
  testing::TempDir dir;
  ResultFile f = ResultFile::Create(dir.File("n.h5"));
  Trial t = MakeTrial(6);
  t.id = "a/b";
  EXPECT_THROW(f.WriteTrial(t), Error);
}

}  // namespace
}  // namespace hb
