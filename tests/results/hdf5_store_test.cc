#include "results/hdf5_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "core/error.h"
#include "core/trial_hash.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using testing::ErrorOf;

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
  r.summary.iterations = 12;
  r.summary.initial_cost = 10.5;
  r.summary.final_cost = 0.25;
  r.summary.seconds = 1.5;
  r.summary.converged = true;
  r.summary.message = "CONVERGENCE";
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

// Replaces attribute `name` of the object at `object_path` by a string array,
// with the HDF5 C API (to make files the writer would refuse to write).
void OverwriteStringAttribute(const std::string& file, const std::string& object_path,
                              const std::string& name, const std::vector<std::string>& values) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t obj = H5Oopen(f, object_path.c_str(), H5P_DEFAULT);
  ASSERT_GE(obj, 0);
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  const hsize_t n = values.size();
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t attr = H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  std::vector<const char*> ptrs;
  for (const std::string& v : values) ptrs.push_back(v.c_str());
  EXPECT_GE(H5Awrite(attr, type, ptrs.data()), 0);
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
  H5Oclose(obj);
  H5Fclose(f);
}

// Coordinate kinds are stored next to the joint names (attribute
// joint_kinds) for ground truth and reconstructions; files without them
// (written before kinds existed, or with unknown kinds) read as empty.
// Convergence counts, per-frame flags and the observability of coordinates
// and scale groups round-trip; a reconstruction without them (and files from
// before they were stored) reads with empty vectors and 0 / 0 solves.
TEST(ResultFile, RoundTripsConvergenceAndDeterminacy) {
  testing::TempDir dir;
  const std::string path = dir.File("c.h5");
  const Trial trial = MakeTrial(3);
  Reconstruction rec = MakeReconstruction();
  rec.joint_names = {"root_tx", "elbow_flexion"};
  rec.joint_angles.assign(5 * 2, 0.5);
  rec.scale_group_names = {"humerus", "hand"};
  rec.scales = {1.0, 1.05};
  rec.summary.solves = 6;
  rec.summary.solves_not_converged = 2;
  rec.frame_converged = {1, 0, 1, 1, 0};
  rec.joint_determinacy = {Determinacy::kDetermined, Determinacy::kUnobserved};
  rec.joint_std = {0.001, NAN};
  rec.scale_determinacy = {Determinacy::kUnobserved, Determinacy::kWeak};
  rec.scale_std = {NAN, 0.02};
  {
    ResultFile f = ResultFile::Create(path);
    f.WriteMeta({"x: 1\n", 7, "v", {}, "results"});
    f.WriteRig(trial.rig);
    f.WriteTrial(trial);
    f.WriteReconstruction(trial.id, "d", "with", rec);
    f.WriteReconstruction(trial.id, "d", "without", MakeReconstruction());
    Reconstruction bad = rec;
    bad.frame_converged = {1};
    EXPECT_THROW(f.WriteReconstruction(trial.id, "d", "bad", bad), Error);
  }
  const ResultFile f = ResultFile::Open(path);
  const Reconstruction r = f.ReadReconstruction(trial.id, "d", "with");
  EXPECT_EQ(r.summary.solves, 6);
  EXPECT_EQ(r.summary.solves_not_converged, 2);
  EXPECT_EQ(r.frame_converged, rec.frame_converged);
  EXPECT_EQ(r.joint_determinacy, rec.joint_determinacy);
  EXPECT_EQ(r.scale_determinacy, rec.scale_determinacy);
  ASSERT_EQ(r.joint_std.size(), 2u);
  EXPECT_EQ(r.joint_std[0], 0.001);
  EXPECT_TRUE(std::isnan(r.joint_std[1]));
  EXPECT_EQ(r.scale_std[1], 0.02);
  const Reconstruction w = f.ReadReconstruction(trial.id, "d", "without");
  EXPECT_EQ(w.summary.solves, 0);
  EXPECT_TRUE(w.frame_converged.empty());
  EXPECT_TRUE(w.joint_determinacy.empty());
  EXPECT_TRUE(w.joint_std.empty());
}

// A determinacy attribute with an unknown name or the wrong count (a damaged
// or foreign file) is an error naming the file, the attribute, the value and
// the allowed names, not a silent "determined".
TEST(ResultFile, UnknownDeterminacyIsAClearError) {
  testing::TempDir dir;
  const std::string path = dir.File("u.h5");
  const Trial trial = MakeTrial(3);
  Reconstruction rec = MakeReconstruction();
  rec.joint_names = {"root_tx", "elbow_flexion"};
  rec.joint_angles.assign(5 * 2, 0.5);
  rec.joint_determinacy = {Determinacy::kDetermined, Determinacy::kWeak};
  rec.joint_std = {0.001, 0.2};
  {
    ResultFile f = ResultFile::Create(path);
    f.WriteMeta({"x: 1\n", 7, "v", {}, "results"});
    f.WriteRig(trial.rig);
    f.WriteTrial(trial);
    f.WriteReconstruction(trial.id, "d", "m", rec);
  }
  const std::string object = "/trials/" + trial.id + "/results/d/m";
  OverwriteStringAttribute(path, object, "joint_determinacy", {"determined", "fuzzy"});
  try {
    ResultFile::Open(path).ReadReconstruction(trial.id, "d", "m");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr("joint_determinacy holds 'fuzzy'; allowed: determined, weak, "
                                    "unobserved"));
  }
  OverwriteStringAttribute(path, object, "joint_determinacy", {"determined"});
  try {
    ResultFile::Open(path).ReadReconstruction(trial.id, "d", "m");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("joint_determinacy has 1 entries for 2 names"));
  }
}

TEST(ResultFile, RoundTripsJointKindsAndReadsFilesWithout) {
  testing::TempDir dir;
  const std::string path = dir.File("k.h5");
  Trial with = MakeTrial(7);
  with.ground_truth->joint_kinds = {CoordinateKind::kFreePosition, CoordinateKind::kHinge,
                                    CoordinateKind::kSlide};
  Trial without = MakeTrial(7);
  without.id = "old";
  Reconstruction rec = MakeReconstruction();
  rec.joint_names = {"root_tx", "root_rx", "ball_rz", "elbow_flexion"};
  rec.joint_kinds = {CoordinateKind::kFreePosition, CoordinateKind::kFreeRotation,
                     CoordinateKind::kBallRotation, CoordinateKind::kHinge};
  rec.joint_angles.assign(5 * 4, 0.25);
  Reconstruction old_rec = rec;
  old_rec.joint_kinds.clear();
  {
    ResultFile f = ResultFile::Create(path);
    f.WriteMeta({"x: 1\n", 7, "v", {}, "results"});
    f.WriteRig(with.rig);
    f.WriteTrial(with);
    f.WriteTrial(without);
    f.WriteReconstruction(with.id, "rtm_hand5", "two_stage", rec);
    f.WriteReconstruction(without.id, "rtm_hand5", "two_stage", old_rec);
    // One kind per name, or none.
    Trial bad = MakeTrial(7);
    bad.id = "bad";
    bad.ground_truth->joint_kinds = {CoordinateKind::kHinge};
    try {
      f.WriteTrial(bad);
      FAIL() << "1 kind for 3 names was written";
    } catch (const Error& e) {
      EXPECT_THAT(e.what(),
                  HasSubstr("trial 'bad': ground truth: 1 joint kinds for 3 joint names"));
    }
    // Rewriting a trial without kinds removes the stale attribute.
    Trial stale = with;
    stale.id = "stale";
    f.WriteTrial(stale);
    EXPECT_EQ(f.ReadTrial("stale").ground_truth->joint_kinds.size(), 3u);
    stale.ground_truth->joint_kinds.clear();
    f.WriteTrial(stale);
    EXPECT_TRUE(f.ReadTrial("stale").ground_truth->joint_kinds.empty());
  }
  {
    const ResultFile f = ResultFile::Open(path);
    EXPECT_EQ(f.ReadTrial(with.id).ground_truth->joint_kinds, with.ground_truth->joint_kinds);
    EXPECT_TRUE(f.ReadTrial("old").ground_truth->joint_kinds.empty());
    EXPECT_EQ(f.ReadReconstruction(with.id, "rtm_hand5", "two_stage").joint_kinds, rec.joint_kinds);
    EXPECT_TRUE(f.ReadReconstruction("old", "rtm_hand5", "two_stage").joint_kinds.empty());
    // A triangulation-only reconstruction has neither names nor kinds.
    EXPECT_TRUE(MakeReconstruction().joint_kinds.empty());
  }
  // A kind the reader does not know, or a count other than the names', is an
  // error naming the file, the group, the entry and the known kinds.
  OverwriteStringAttribute(path, "/trials/old/ground_truth", "joint_kinds",
                           {"hinge", "sideways", "hinge"});
  OverwriteStringAttribute(path, "/trials/old/results/rtm_hand5/two_stage", "joint_kinds",
                           {"hinge"});
  const ResultFile f = ResultFile::Open(path);
  try {
    f.ReadTrial("old");
    FAIL() << "an unknown kind was read";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("k.h5: /trials/old/ground_truth: attribute 'joint_kinds' entry 1"));
    EXPECT_THAT(e.what(), HasSubstr("'sideways'"));
    EXPECT_THAT(e.what(), HasSubstr("ball_rotation, free_position, free_rotation, hinge, slide"));
  }
  try {
    f.ReadReconstruction("old", "rtm_hand5", "two_stage");
    FAIL() << "1 kind for 4 names was read";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("attribute 'joint_kinds' has 1 entries for 4 joint names"));
  }
}

// /meta keeps the experiment as written (`config`) and, in merged results,
// the effective experiment next to it; files without the latter read as "".
// The trial data hash (docs/hdf5_schema.md "Trial data hash"): a trial read
// back hashes as written; records and /trials carry it, and files without it
// read as "".
// An "ok" record of detector d and method m on `trial_id`.
TaskRecord OkRecord(const std::string& id, const std::string& trial_id) {
  TaskRecord r;
  r.id = id;
  r.trial_id = trial_id;
  r.detector = "d";
  r.method = "m";
  r.status = "ok";
  return r;
}

TEST(ResultFile, RoundTripsTrialDataHashesAndReadsFilesWithout) {
  testing::TempDir dir;
  const std::string path = dir.File("h.h5");
  const Trial trial = MakeTrial(2);
  const std::string hash = TrialDataHashHex(trial, 30);
  TaskRecord with = OkRecord("00000000000000a1", trial.id);
  with.trial_data_hash = hash;
  TaskRecord without = with;
  without.id = "00000000000000a2";
  without.trial_data_hash.clear();
  TaskRecord bad = with;
  bad.id = "00000000000000a3";
  bad.trial_data_hash = "NOT-A-HASH";
  {
    ResultFile f = ResultFile::Create(path);
    f.WriteMeta({"x: 1\n", 7, "v", {}, "results"});
    f.WriteRig(trial.rig);
    f.WriteTrial(trial);
    f.WriteTrialDataHash(trial.id, hash);
    f.WriteTaskRecord(with);
    f.WriteTaskRecord(without);
    f.WriteTaskRecord(bad);
    try {
      f.WriteTrialDataHash(trial.id, "abc");
      FAIL() << "no error";
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr("trial data hash 'abc' is not 16 lowercase hex digits"));
    }
  }
  const ResultFile f = ResultFile::Open(path);
  EXPECT_EQ(TrialDataHashHex(f.ReadTrial(trial.id), 30), hash);
  EXPECT_EQ(f.ReadTrialDataHash(trial.id), hash);
  EXPECT_EQ(f.ReadTaskRecord(with.id).trial_data_hash, hash);
  EXPECT_EQ(f.ReadTaskRecord(without.id).trial_data_hash, "");
  try {
    f.ReadTaskRecord(bad.id);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ": /tasks/00000000000000a3: attribute trial_data_hash = "
                                           "'NOT-A-HASH'; must be 16 lowercase hex digits"));
  }
  // A dataset written without hashes.
  const std::string old = dir.File("old.h5");
  {
    ResultFile o = ResultFile::Create(old);
    o.WriteMeta({"x: 1\n", 7, "v", {}, "dataset"});
    o.WriteRig(trial.rig);
    o.WriteTrial(trial);
  }
  EXPECT_EQ(ResultFile::Open(old).ReadTrialDataHash(trial.id), "");
}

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

// What `handbench report` reads is validated (docs/reliability.md "Malformed
// inputs"): a schema version it does not know, a task status other than ok /
// failed, a confidence outside [0, 1] and a missing trial group are errors
// naming the file and the object.
TEST(ResultFile, ReportInputsAreValidated) {
  testing::TempDir dir;
  const Trial trial = MakeTrial(3);
  const TaskRecord r = OkRecord("00000000000000b1", trial.id);
  const auto make = [&](const std::string& name) {
    const std::string path = dir.File(name);
    ResultFile f = ResultFile::Create(path);
    f.WriteMeta({"x: 1\n", 7, "v", {}, "results"});
    f.WriteRig(trial.rig);
    f.WriteTrial(trial);
    f.WriteTaskRecord(r);
    return path;
  };
  const auto open_h5 = [](const std::string& path) {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    EXPECT_GE(f, 0);
    return f;
  };

  const std::string good = make("good.h5");
  EXPECT_NO_THROW(ResultFile::Open(good).ReadMeta());
  EXPECT_EQ(ResultFile::Open(good).ReadTaskRecord(r.id).status, "ok");

  const std::string schema = make("schema_version_2.h5");
  {
    const hid_t f = open_h5(schema);
    const hid_t g = H5Gopen2(f, "/meta", H5P_DEFAULT);
    const hid_t a = H5Aopen(g, "schema_version", H5P_DEFAULT);
    const int64_t two = 2;
    EXPECT_GE(H5Awrite(a, H5T_NATIVE_INT64, &two), 0);
    H5Aclose(a);
    H5Gclose(g);
    H5Fclose(f);
  }
  EXPECT_THAT(ErrorOf([&] { ResultFile::Open(schema).ReadMeta(); }),
              AllOf(HasSubstr("schema_version_2.h5"), HasSubstr("schema_version = 2")));

  const std::string status = make("status_maybe.h5");
  OverwriteStringAttribute(status, "/tasks/" + r.id, "status", {"maybe"});
  EXPECT_THAT(ErrorOf([&] { ResultFile::Open(status).ReadTaskRecord(r.id); }),
              AllOf(HasSubstr("status_maybe.h5"), HasSubstr("status = 'maybe'"),
                    HasSubstr("expected ok or failed")));

  const std::string confidence = make("confidence_1_5.h5");
  const std::string uvc = "/trials/" + trial.id + "/detections/rtm_hand5/uvc";
  {
    const hid_t f = open_h5(confidence);
    const hid_t d = H5Dopen2(f, uvc.c_str(), H5P_DEFAULT);
    ASSERT_GE(d, 0);
    std::vector<double> values(5 * 2 * 28 * 3);
    ASSERT_GE(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
    values[2] = 1.5;
    EXPECT_GE(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
    H5Dclose(d);
    H5Fclose(f);
  }
  EXPECT_THAT(ErrorOf([&] {
                ResultFile::Open(confidence).ReadObservations(trial.id, "rtm_hand5");
              }),
              AllOf(HasSubstr("confidence_1_5.h5"), HasSubstr("confidence = 1.5"),
                    HasSubstr("[0, 1]")));

  EXPECT_THAT(ErrorOf([&] { ResultFile::Open(good).ReadTrial("s09_A_1"); }),
              AllOf(HasSubstr("good.h5"), HasSubstr("s09_A_1")));

  // A dataset of the wrong class: detections stored as integers (HDF5 would
  // convert them to doubles without a word).
  const std::string dtype = make("uvc_as_integers.h5");
  {
    const hid_t f = open_h5(dtype);
    ASSERT_GE(H5Ldelete(f, uvc.c_str(), H5P_DEFAULT), 0);
    const hsize_t dims[4] = {5, 2, 28, 3};
    const hid_t space = H5Screate_simple(4, dims, nullptr);
    const hid_t d = H5Dcreate2(f, uvc.c_str(), H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT,
                               H5P_DEFAULT);
    ASSERT_GE(d, 0);
    std::vector<int32_t> zeros(5 * 2 * 28 * 3, 0);
    EXPECT_GE(H5Dwrite(d, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, zeros.data()), 0);
    H5Dclose(d);
    H5Sclose(space);
    H5Fclose(f);
  }
  EXPECT_THAT(ErrorOf([&] { ResultFile::Open(dtype).ReadObservations(trial.id, "rtm_hand5"); }),
              AllOf(HasSubstr("uvc_as_integers.h5"), HasSubstr("'uvc' holds integer values"),
                    HasSubstr("expected floating-point")));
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
