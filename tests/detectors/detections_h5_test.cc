// Detections files (detectors/detections_h5.h, docs/hdf5_schema.md
// "Detections files"): written and read back bit-identical, byte-identical
// for the same content, read by `precomputed` (format handbench_h5), and
// refused with the file named when they are not what they should be.

#include "detectors/detections_h5.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "detectors/precomputed.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

Rig TwoCameras() {
  return Rig({Camera("c1", 640, 480, LensModel(), {500, 500, 320, 240}, RigidTransform()),
              Camera("c2", 640, 480, LensModel(), {500, 500, 320, 240}, RigidTransform())});
}

StoredDetections Example(const std::string& trial, const std::string& det, double shift) {
  const KeypointSet set("k3", {"a", "b", "c"}, {});
  StoredDetections e;
  e.trial_id = trial;
  e.detector = det;
  e.cameras = {"c1", "c2"};
  e.config_yaml = "detector: {name: " + det + "}";
  e.notes = {"a note"};
  e.observations = Observations2D(4, 2, set, 30);
  for (int t = 0; t < 4; ++t)
    for (int c = 0; c < 2; ++c)
      for (int j = 0; j < 3; ++j)
        if ((t + c + j) % 4 != 0)
          e.observations.Set(t, c, j, 100.0 / 3 + t + shift, 200.0 / 7 + j, 0.1 + 0.2 * j);
  return e;
}

void ExpectSame(const Observations2D& a, const Observations2D& b) {
  ASSERT_EQ(a.data().size(), b.data().size());
  for (size_t i = 0; i < a.data().size(); ++i) {
    EXPECT_EQ(a.data()[i].IsMissing(), b.data()[i].IsMissing()) << i;
    if (a.data()[i].IsMissing()) continue;
    EXPECT_EQ(a.data()[i].u, b.data()[i].u) << i;
    EXPECT_EQ(a.data()[i].v, b.data()[i].v) << i;
    EXPECT_EQ(a.data()[i].confidence, b.data()[i].confidence) << i;
  }
}

TEST(DetectionsFile, RoundTripIsBitIdenticalAndBytesRepeat) {
  testing::TempDir dir;
  const std::vector<StoredDetections> entries = {Example("t1", "rtm", 0), Example("t1", "hrnet", 1),
                                                 Example("t2", "rtm", 2)};
  WriteDetectionsFile(dir.File("a.h5"), "test", entries);
  WriteDetectionsFile(dir.File("b.h5"), "test", entries);
  EXPECT_EQ(testing::ReadFile(dir.File("a.h5")), testing::ReadFile(dir.File("b.h5")));
  EXPECT_EQ(ListDetections(dir.File("a.h5")),
            (std::vector<std::pair<std::string, std::string>>{
                {"t1", "hrnet"}, {"t1", "rtm"}, {"t2", "rtm"}}));
  const StoredDetections r = ReadDetections(dir.File("a.h5"), "t1", "rtm");
  EXPECT_EQ(r.cameras, entries[0].cameras);
  EXPECT_EQ(r.config_yaml, entries[0].config_yaml);
  EXPECT_EQ(r.notes, entries[0].notes);
  EXPECT_EQ(r.observations.keypoints().names(), entries[0].observations.keypoints().names());
  EXPECT_EQ(r.observations.timestamps_s(), entries[0].observations.timestamps_s());
  ExpectSame(r.observations, entries[0].observations);
  // The only detector of a trial needs no name.
  EXPECT_EQ(ReadDetections(dir.File("a.h5"), "t2", "").detector, "rtm");
}

// The documented layout, as h5py (an independent reader) sees it.
TEST(DetectionsFile, LayoutAsDocumentedReadsWithH5py) {
  std::string out;
  if (testing::RunCommand("/usr/bin/python3 -c 'import h5py'", &out) != 0)
    GTEST_SKIP() << "needs Debian's python3-h5py";
  testing::TempDir dir;
  WriteDetectionsFile(dir.File("d.h5"), "test", {Example("t1", "rtm", 0)});
  const std::string script =
      "import h5py, math\n"
      "f = h5py.File('" + dir.File("d.h5") + "', 'r')\n"
      "assert f.attrs['format'] == 'handbench detections', f.attrs['format']\n"
      "assert f.attrs['format_version'] == 1\n"
      "g = f['trials/t1/rtm']\n"
      "assert list(g.attrs['cameras']) == ['c1', 'c2']\n"
      "assert list(g.attrs['keypoints']) == ['a', 'b', 'c']\n"
      "assert g.attrs['fps_hz'] == 30\n"
      "u = g['uvc']\n"
      "assert u.shape == (4, 2, 3, 3) and u.dtype == 'float64', (u.shape, u.dtype)\n"
      "assert u.attrs['units'].startswith('u (px)')\n"
      "assert math.isnan(u[0, 0, 0, 0]) and u[0, 0, 0, 2] == 0\n"
      "assert u[1, 0, 0, 0] == 100.0 / 3 + 1 and u[1, 0, 1, 2] == 0.1 + 0.2\n"
      "assert g['timestamps'].shape == (4,) and g['timestamps'].attrs['units'] == 's'\n"
      "print('ok')\n";
  testing::WriteFile(dir.File("check.py"), script);
  ASSERT_EQ(testing::RunCommand("/usr/bin/python3 " + dir.File("check.py"), &out), 0) << out;
}

TEST(DetectionsFile, PrecomputedReadsItBackByNameBitIdentical) {
  testing::TempDir dir;
  const StoredDetections e = Example("t1", "rtm", 0);
  WriteDetectionsFile(dir.File("d.h5"), "test", {e});
  PrecomputedOptions o;
  o.format = "handbench_h5";
  o.path = dir.File("d.h5");
  const Rig rig = TwoCameras();
  const KeypointSet& set = e.observations.keypoints();
  DetectorInput in;
  in.rig = &rig;
  in.keypoints = &set;
  in.trial_id = "t1";
  in.fps_hz = 30;
  ExpectSame(PrecomputedDetector(o).Detect(in), e.observations);
  // Cameras by name: a rig in the other order gets the same views.
  const Rig swapped({rig[1], rig[0]});
  in.rig = &swapped;
  const Observations2D s = PrecomputedDetector(o).Detect(in);
  for (int t = 0; t < 4; ++t)
    for (int j = 0; j < 3; ++j) {
      EXPECT_EQ(s.at(t, 0, j).IsMissing(), e.observations.at(t, 1, j).IsMissing());
      if (!s.at(t, 0, j).IsMissing()) {
        EXPECT_EQ(s.at(t, 0, j).u, e.observations.at(t, 1, j).u);
      }
    }
  // Keypoints by name: a set in another order, with one the file lacks.
  const KeypointSet other("k", {"c", "a", "z"}, {});
  in.rig = &rig;
  in.keypoints = &other;
  o.allow_missing_keypoints = true;
  const Observations2D k = PrecomputedDetector(o).Detect(in);
  EXPECT_EQ(k.at(1, 0, 0).u, e.observations.at(1, 0, 2).u);
  EXPECT_EQ(k.at(1, 0, 1).u, e.observations.at(1, 0, 0).u);
  EXPECT_TRUE(k.at(1, 0, 2).IsMissing());
}

TEST(DetectionsFile, BadFilesAndEntriesAreNamed) {
  testing::TempDir dir;
  WriteDetectionsFile(dir.File("d.h5"), "test", {Example("t1", "rtm", 0), Example("t1", "hr", 0)});
  EXPECT_THAT(testing::ErrorOf([&] { ReadDetections(dir.File("d.h5"), "t9", ""); }),
              AllOf(HasSubstr(dir.File("d.h5")), HasSubstr("no detections of trial 't9'"),
                    HasSubstr("trials: t1")));
  EXPECT_THAT(testing::ErrorOf([&] { ReadDetections(dir.File("d.h5"), "t1", ""); }),
              AllOf(HasSubstr("2 detectors (hr, rtm)"), HasSubstr("h5_detector")));
  EXPECT_THAT(testing::ErrorOf([&] { ReadDetections(dir.File("d.h5"), "t1", "x"); }),
              HasSubstr("no detector 'x' (detectors: hr, rtm)"));
  testing::WriteFile(dir.File("text.h5"), "not hdf5\n");
  EXPECT_THAT(testing::ErrorOf([&] { ListDetections(dir.File("text.h5")); }),
              AllOf(HasSubstr(dir.File("text.h5")), HasSubstr("not an HDF5 file")));
  EXPECT_THAT(testing::ErrorOf([&] { ListDetections(dir.File("absent.h5")); }),
              HasSubstr("no such detections file"));
  EXPECT_THAT(testing::ErrorOf([&] {
                WriteDetectionsFile(dir.File("dup.h5"), "test",
                                    {Example("t1", "rtm", 0), Example("t1", "rtm", 1)});
              }),
              HasSubstr("written twice"));
  // precomputed: a rig camera the file lacks, and a frame count that differs.
  PrecomputedOptions o;
  o.format = "handbench_h5";
  o.path = dir.File("d.h5");
  o.h5_detector = "rtm";
  const Rig rig({Camera("c3", 640, 480, LensModel(), {500, 500, 320, 240}, RigidTransform())});
  const KeypointSet set("k3", {"a", "b", "c"}, {});
  DetectorInput in;
  in.rig = &rig;
  in.keypoints = &set;
  in.trial_id = "t1";
  EXPECT_THAT(testing::ErrorOf([&] { PrecomputedDetector(o).Detect(in); }),
              AllOf(HasSubstr(dir.File("d.h5") + ": /trials/t1/rtm"), HasSubstr("no camera 'c3'"),
                    HasSubstr("stored cameras: c1, c2")));
  const Rig two = TwoCameras();
  in.rig = &two;
  in.num_frames = 5;
  EXPECT_THAT(testing::ErrorOf([&] { PrecomputedDetector(o).Detect(in); }),
              HasSubstr("4 frames stored, but the trial has 5"));
  o.path = "{camera}.h5";
  EXPECT_THAT(testing::ErrorOf([&] { o.Check(); }), HasSubstr("no {camera}"));
}

}  // namespace
}  // namespace hb
