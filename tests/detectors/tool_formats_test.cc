// The precomputed detector on SLEAP analysis HDF5 and DeepLabCut CSV/HDF5
// files: the recordings fixture's detections (tests/data/recordings, the MMPose
// files with a bystander in c1) written again by
// tests/detectors/make_tool_files.py with h5py and pandas as those tools write
// them (run here with Debian's /usr/bin/python3; the tests skip, saying so,
// without python3-h5py, python3-pandas and python3-tables).

#include "detectors/tool_formats.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/rig_io.h"
#include "detectors/precomputed.h"
#include "tests/detectors/recordings_fixture.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::AllOf;
using ::testing::AnyOf;
using ::testing::HasSubstr;
using testing::ErrorOf;

using testing::FixtureDir;
using testing::Fixture5;
using testing::FixtureRig;

class ToolFiles : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string out;
    if (testing::RunCommand("/usr/bin/python3 -c 'import h5py, numpy, pandas, tables'", &out) !=
        0) {
      skip_ = "needs Debian's python3-h5py, python3-pandas and python3-tables: " + out;
      return;
    }
    dir_ = new testing::TempDir();
    const std::string cmd = "/usr/bin/python3 " +
                            testing::SourcePath("tests/detectors/make_tool_files.py") + " " +
                            FixtureDir() + " " + dir_->path();
    if (testing::RunCommand(cmd, &out) != 0) failed_ = "make_tool_files.py failed: " + out;
  }
  void SetUp() override {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
    ASSERT_TRUE(failed_.empty()) << failed_;
  }
  static std::string File(const std::string& name) { return dir_->File(name); }

  static PrecomputedDetections Detect(const std::string& format, const std::string& path,
                                      const std::string& person = "cross_view") {
    PrecomputedOptions o;
    o.format = format;
    o.path = path;
    o.person = person;
    DetectorInput in;
    in.rig = &FixtureRig();
    in.keypoints = &Fixture5();
    in.source_path = dir_->path();
    in.fps_hz = 30;
    return PrecomputedDetector(o).DetectWithDetails(in);
  }

  static inline testing::TempDir* dir_ = nullptr;
  static inline std::string skip_, failed_;
};

// The same detections as the fixture's CSV (the subject), to the last bit the
// JSON carried: the files were written from the MMPose JSON's numbers.
void ExpectTheSubject(const Observations2D& obs) {
  PrecomputedOptions csv;
  csv.format = "csv";
  csv.path = "detections.csv";
  csv.file_keypoints = {"neck", "head", "rwrist", "lwrist", "hip", "nose"};
  DetectorInput in;
  in.rig = &FixtureRig();
  in.keypoints = &Fixture5();
  in.source_path = FixtureDir();
  in.fps_hz = 30;
  const Observations2D want = PrecomputedDetector(csv).Detect(in);
  ASSERT_EQ(obs.num_frames(), 4);
  ASSERT_EQ(obs.num_cameras(), 3);
  int compared = 0;
  for (int t = 0; t < 4; ++t)
    for (int c = 0; c < 3; ++c)
      for (int j = 0; j < 5; ++j) {
        SCOPED_TRACE(::testing::Message() << "t " << t << " c " << c << " j " << j);
        const Detection2D& a = obs.at(t, c, j);
        const Detection2D& b = want.at(t, c, j);
        ASSERT_EQ(a.IsMissing(), b.IsMissing());
        if (a.IsMissing()) continue;
        EXPECT_NEAR(a.u, b.u, 1e-9);
        EXPECT_NEAR(a.v, b.v, 1e-9);
        EXPECT_DOUBLE_EQ(a.confidence, b.confidence);
        ++compared;
      }
  EXPECT_EQ(compared, 4 * 3 * 5 - 1);  // c2 frame 1 lwrist is missing
}

TEST_F(ToolFiles, SleapAnalysisAsSleapWritesIt) {
  const PrecomputedDetections d = Detect("sleap_h5", "sleap/{camera}.analysis.h5");
  ExpectTheSubject(d.observations);
  EXPECT_EQ(d.cameras[0].frames_read, 4);
}

TEST_F(ToolFiles, SleapAnalysisWithoutTheMatlabTransposition) {
  ExpectTheSubject(Detect("sleap_h5", "sleap_untransposed/{camera}.analysis.h5").observations);
}

TEST_F(ToolFiles, SleapTracksArePersons) {
  // The bystander (track 0 in c1, confidence 0.95) wins by confidence alone.
  const Observations2D o =
      Detect("sleap_h5", "sleap/{camera}.analysis.h5", "highest_confidence").observations;
  EXPECT_DOUBLE_EQ(o.at(0, 0, Fixture5().IndexOf("head")).confidence, 0.95);
  EXPECT_DOUBLE_EQ(o.at(0, 1, Fixture5().IndexOf("head")).confidence, 0.9);
}

TEST_F(ToolFiles, DeepLabCutMultiAnimalCsvAndH5) {
  for (const std::string format : {"dlc_csv", "dlc_h5"}) {
    SCOPED_TRACE(format);
    const PrecomputedDetections d =
        Detect(format, format == "dlc_csv" ? "dlc/{camera}.csv" : "dlc/{camera}.h5");
    ExpectTheSubject(d.observations);
    EXPECT_THAT(Join(d.notes, "\n"),
                AllOf(HasSubstr("individual 'single' left out"),
                      HasSubstr("individuals subject, bystander")));
  }
}

TEST_F(ToolFiles, DeepLabCutSingleAnimalCsvAndH5) {
  ExpectTheSubject(Detect("dlc_csv", "dlc_single/{camera}.csv").observations);
  ExpectTheSubject(Detect("dlc_h5", "dlc_single/{camera}.h5").observations);
}

TEST_F(ToolFiles, TheReadersReportTheFilesContents) {
  const ToolCameraFile s = ReadSleapAnalysisFile(File("sleap/c1.analysis.h5"), true);
  EXPECT_EQ(s.keypoints,
            (std::vector<std::string>{"neck", "head", "rwrist", "lwrist", "hip", "nose"}));
  ASSERT_EQ(s.ids, (std::vector<long long>{0, 1, 2, 3}));
  EXPECT_EQ(s.persons[0].size(), 2u);  // bystander and subject
  const ToolCameraFile c = ReadDlcCsvFile(File("dlc/c2.csv"));
  const ToolCameraFile h = ReadDlcH5File(File("dlc/c2.h5"));
  EXPECT_EQ(c.keypoints, s.keypoints);  // "board_corner" of "single" is left out
  EXPECT_EQ(h.keypoints, s.keypoints);
  ASSERT_EQ(c.persons[0].size(), 1u);  // the bystander is all NaN in c2: nobody
  for (size_t j = 0; j < c.keypoints.size(); ++j) {
    EXPECT_EQ(c.persons[0][0][j].u, h.persons[0][0][j].u);  // CSV: 9 decimals, exact here
    EXPECT_EQ(c.persons[0][0][j].confidence, h.persons[0][0][j].confidence);
  }
}

// With 2 nodes, (a, 2, 2, b) fits both layouts: track_names decides (2
// tracks, so the file is untransposed: 4 frames), and without it the file is
// read as SLEAP writes it, with a note.
TEST_F(ToolFiles, SleapTwoNodeFilesAreReadByTrackNamesOrNoted) {
  const ToolCameraFile good = ReadSleapAnalysisFile(File("bad/good.h5"), true);
  const ToolCameraFile two = ReadSleapAnalysisFile(File("bad/sleap_two_nodes_untransposed.h5"), true);
  EXPECT_TRUE(two.notes.empty()) << Join(two.notes, "\n");
  ASSERT_EQ(two.ids.size(), good.ids.size());
  ASSERT_EQ(two.keypoints.size(), 2u);
  for (size_t t = 0; t < good.ids.size(); ++t) {
    ASSERT_EQ(two.persons[t].size(), good.persons[t].size()) << t;
    for (size_t k = 0; k < good.persons[t].size(); ++k)
      for (size_t j = 0; j < 2; ++j) {
        const Detection2D& a = two.persons[t][k][j];
        const Detection2D& b = good.persons[t][k][j];
        EXPECT_TRUE((std::isnan(a.u) && std::isnan(b.u)) || a.u == b.u) << t << " " << k << " " << j;
        EXPECT_EQ(a.confidence, b.confidence);
      }
  }
  const ToolCameraFile ambiguous = ReadSleapAnalysisFile(File("bad/sleap_two_nodes_ambiguous.h5"), true);
  EXPECT_EQ(ambiguous.ids.size(), 2u);  // SLEAP's layout: 4 tracks over 2 frames
  EXPECT_THAT(Join(ambiguous.notes, "\n"),
              AllOf(HasSubstr("sleap_two_nodes_ambiguous.h5"), HasSubstr("cannot be told apart"),
                    HasSubstr("no track_names"), HasSubstr("read as SLEAP writes it")));
}

TEST_F(ToolFiles, FilesThatAreNotTheFormatAreClearErrors) {
  EXPECT_THAT(ErrorOf([] { ReadSleapAnalysisFile(File("bad/sleap_five_nodes.h5"), true); }),
              AllOf(HasSubstr("sleap_five_nodes.h5"), HasSubstr("'tracks' has shape 2x2x5x4"),
                    HasSubstr("6 node_names")));
  EXPECT_THAT(ErrorOf([] { ReadSleapAnalysisFile(File("bad/sleap_no_occupancy.h5"), true); }),
              AllOf(HasSubstr("no dataset 'track_occupancy'"),
                    HasSubstr("not a SLEAP analysis file")));
  EXPECT_THAT(ErrorOf([] { ReadSleapAnalysisFile(File("bad/sleap_occupancy_shape.h5"), true); }),
              HasSubstr("'track_occupancy' has shape 3x2, expected 4x2"));
  EXPECT_THAT(ErrorOf([] { ReadSleapAnalysisFile(File("bad/sleap_score.h5"), false); }),
              AllOf(HasSubstr("point_scores of frame 3, node rwrist, track 1 = 1.5"),
                    HasSubstr("clip_scores")));
  const ToolCameraFile clipped = ReadSleapAnalysisFile(File("bad/sleap_score.h5"), true);
  EXPECT_THAT(Join(clipped.notes, "\n"), HasSubstr("1 point scores above 1 clipped to 1"));
  EXPECT_THAT(ErrorOf([] { ReadDlcH5File(File("bad/dlc_fixed.h5")); }),
              HasSubstr("not a pandas DataFrame in \"table\" format"));
  EXPECT_THAT(ErrorOf([] { ReadDlcH5File(File("dlc/c1.csv")); }), HasSubstr("not an HDF5 file"));
  EXPECT_THAT(ErrorOf([] { ReadSleapAnalysisFile(File("dlc/c1.h5"), true); }),
              HasSubstr("no dataset 'tracks'"));
  EXPECT_THAT(ErrorOf([] { ReadDlcCsvFile(File("nothing.csv")); }), HasSubstr("cannot open"));
}

TEST_F(ToolFiles, BadDeepLabCutCsv) {
  const auto error = [](const std::string& text) {
    const std::string path = File("bad.csv");
    testing::WriteFile(path, text);
    return ErrorOf([&] { ReadDlcCsvFile(path); });
  };
  const std::string head = "scorer,s,s,s\nbodyparts,a,a,a\ncoords,x,y,likelihood\n";
  EXPECT_THAT(error("frame,x\n0,1\n"), AllOf(HasSubstr("bad.csv:1"), HasSubstr("'scorer'")));
  EXPECT_THAT(error("scorer,s,s,s\nbodyparts,a,a,a\ncoords,x,likelihood,y\n0,1,2,0.5\n"),
              HasSubstr("expected coord 'y' of bodypart 'a'"));
  EXPECT_THAT(error(head + "0,1,2\n"), AllOf(HasSubstr("bad.csv:4"), HasSubstr("3 cells")));
  EXPECT_THAT(error(head + "0,1,2,1.5\n"), HasSubstr("likelihood of bodypart 'a' = 1.5"));
  EXPECT_THAT(error(head + "0,1,abc,0.5\n"), AllOf(HasSubstr("bad.csv:4"), HasSubstr("'abc'")));
  EXPECT_THAT(error(head + "img.png,1,2,0.5\n"), HasSubstr("frame index"));
  EXPECT_THAT(error(head + "0,1,2,0.5\n0,1,2,0.5\n"), HasSubstr("frame 0 appears twice"));
  EXPECT_THAT(error(head), HasSubstr("no frames"));
  EXPECT_THAT(error("scorer,s,s,s\nbodyparts,a,a,a\n"), HasSubstr("no DeepLabCut header"));
}

TEST_F(ToolFiles, OptionsAndCamerasThatDoNotFit) {
  PrecomputedOptions o;
  o.format = "sleap_h5";
  o.path = "sleap/c1.analysis.h5";
  EXPECT_THAT(ErrorOf([&] { o.Check(); }), HasSubstr("the path needs {camera}"));
  // A camera whose file is missing names it and what is there.
  EXPECT_THAT(ErrorOf([] { Detect("dlc_csv", "dlc/{camera}_x.csv"); }),
              AllOf(HasSubstr("camera 'c1'"), HasSubstr("c1_x.csv"), HasSubstr("holds: ")));
  // Renaming the file's keypoints takes as many names as it has.
  o.path = "sleap/{camera}.analysis.h5";
  o.file_keypoints = {"neck", "head"};
  DetectorInput in;
  in.rig = &FixtureRig();
  in.keypoints = &Fixture5();
  in.source_path = dir_->path();
  in.fps_hz = 30;
  o.allow_missing_keypoints = true;
  EXPECT_THAT(ErrorOf([&] { PrecomputedDetector(o).Detect(in); }),
              AllOf(HasSubstr("has 6 keypoints"), HasSubstr("file_keypoints has 2")));
}

TEST(Protocol0Pickle, ReadsPandasColumnNamesAsPyTablesStoresThem) {
  // values_block_0_kind of a 2-bodypart single-animal DeepLabCut file, as
  // PyTables 3.7 wrote it here.
  const std::string p =
      "(lp0\n(VDLC_resnet50_x\np1\nVwrist\np2\nVx\np3\ntp4\na(g1\ng2\nVy\np5\ntp6\na(g1\ng2\n"
      "Vlikelihood\np7\ntp8\na(g1\nVthumb_tip\np9\ng3\ntp10\na.";
  const auto cols = ParseProtocol0StringTuples(p, "test");
  ASSERT_EQ(cols.size(), 4u);
  EXPECT_EQ(cols[0], (std::vector<std::string>{"DLC_resnet50_x", "wrist", "x"}));
  EXPECT_EQ(cols[2], (std::vector<std::string>{"DLC_resnet50_x", "wrist", "likelihood"}));
  EXPECT_EQ(cols[3], (std::vector<std::string>{"DLC_resnet50_x", "thumb_tip", "x"}));
  // raw-unicode-escape: a Latin-1 byte and \u escapes become UTF-8.
  const auto u = ParseProtocol0StringTuples("(lp0\n(Vd\xe9\\u20ac\np1\ntp2\na.", "test");
  EXPECT_EQ(u[0][0], "d\xc3\xa9\xe2\x82\xac");
  EXPECT_THAT(ErrorOf([] { ParseProtocol0StringTuples("(lp0\n(I1\ntp1\na.", "here"); }),
              AllOf(HasSubstr("here"), HasSubstr("opcode 'I'"), HasSubstr("CSV")));
  EXPECT_THAT(ErrorOf([] { ParseProtocol0StringTuples("(lp0\n(Vx\n", "here"); }),
              HasSubstr("pickle without STOP"));
  EXPECT_THAT(ErrorOf([] { ParseProtocol0StringTuples("g7\n.", "here"); }),
              HasSubstr("unknown memo 7"));
  // A list that appends copies of itself doubles with every 8 bytes: bounded.
  std::string bomb = "(lp0\n";
  for (int k = 0; k < 40; ++k) bomb += "g0\nap0\n";
  EXPECT_THAT(ErrorOf([&] { ParseProtocol0StringTuples(bomb + ".", "here"); }),
              AnyOf(HasSubstr("nests deeper"), HasSubstr("copies more than")));
  std::string copies = "(lp0\n(Vx\ntp1\na";
  for (int k = 0; k < 22; ++k) copies += "(g0\ng0\ntp0\n";
  EXPECT_THAT(ErrorOf([&] { ParseProtocol0StringTuples(copies + ".", "here"); }),
              AnyOf(HasSubstr("nests deeper"), HasSubstr("copies more than")));
}

}  // namespace
}  // namespace hb
