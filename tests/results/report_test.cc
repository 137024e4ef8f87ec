#include "results/report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.h"
#include "results/hdf5_store.h"
#include "results/statistics.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

TaskRecord Record(const std::string& trial, const std::string& subject, const std::string& detector,
                  const std::string& method, double mpjpe_mm, double gc10, bool ok = true) {
  TaskRecord r;
  r.id = trial + "_" + detector + "_" + method;
  r.trial_id = trial;
  r.subject = subject;
  r.task = "A";
  r.detector = detector;
  r.method = method;
  r.status = ok ? "ok" : "failed";
  if (ok) {
    r.metrics = {{"gc_10px", gc10}, {"pixel_mpjpe_mm", mpjpe_mm}};
    r.gc_curve_thresholds_px = {0, 5, 10};
    r.gc_curve = {0, gc10 / 2, gc10};
  } else {
    r.error = "solver diverged\nsecond line";
  }
  return r;
}

// Writes records into a real ResultFile and reads them back, as the report does.
std::vector<TaskRecord> ThroughFile(const std::vector<TaskRecord>& records, const testing::TempDir& dir) {
  const std::string path = dir.File("results.h5");
  {
    ResultFile f = ResultFile::Create(path);
    for (const TaskRecord& r : records) f.WriteTaskRecord(r);
  }
  return ReadTaskRecords(ResultFile::Open(path));
}

// Two detectors, four trials, a baseline and one other method with seeded values.
std::vector<TaskRecord> Nominal() {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.3);
  std::vector<TaskRecord> out;
  for (const char* det : {"det_b", "det_a"}) {
    for (int t = 0; t < 4; ++t) {
      const std::string trial = "s0" + std::to_string(t / 2 + 1) + "_A_" + std::to_string(t % 2 + 1);
      const std::string subject = "s0" + std::to_string(t / 2 + 1);
      out.push_back(Record(trial, subject, det, "base", 5 + noise(rng), 0.6 + 0.05 * noise(rng)));
      out.push_back(Record(trial, subject, det, "other", 4 + noise(rng), 0.9 + 0.05 * noise(rng)));
    }
  }
  return out;
}

double Value(const std::vector<TaskRecord>& rs, const std::string& det, const std::string& method,
             const std::string& trial, const std::string& metric) {
  for (const TaskRecord& r : rs) {
    if (r.detector == det && r.method == method && r.trial_id == trial) {
      for (const auto& [n, v] : r.metrics) {
        if (n == metric) return v;
      }
    }
  }
  return NAN;
}

Table2Options Options() {
  Table2Options o;
  o.baseline = "base";
  o.tests = {"paired_t", "wilcoxon", "bootstrap"};
  o.detector_order = {"det_a", "det_b"};
  return o;
}

TEST(Table2, ValuesEqualTheStatisticsFunctions) {
  testing::TempDir dir;
  const std::vector<TaskRecord> records = ThroughFile(Nominal(), dir);
  const Table2 table = BuildTable2(records, Options(), "results.h5");
  ASSERT_EQ(table.rows.size(), 3u);
  EXPECT_EQ(table.rows[0].label, "det_a");  // detector_order, not file order
  EXPECT_EQ(table.rows[1].label, "det_b");
  EXPECT_TRUE(table.rows[2].is_average);
  EXPECT_FALSE(table.has_ground_truth);
  ASSERT_EQ(table.metrics.size(), 2u);
  for (int row = 0; row < 2; ++row) {
    const std::string det = table.rows[row].label;
    const PairCell& pc = table.rows[row].pairs.at(0);
    EXPECT_EQ(pc.n_trials, 4);
    for (size_t m = 0; m < table.metrics.size(); ++m) {
      const MetricCell& c = pc.metrics[m];
      std::vector<double> a, b;
      for (const char* trial : {"s01_A_1", "s01_A_2", "s02_A_1", "s02_A_2"}) {
        a.push_back(Value(records, det, "other", trial, c.metric));
        b.push_back(Value(records, det, "base", trial, c.metric));
      }
      EXPECT_EQ(c.pairs.labels.size(), 4u);
      const PairedTTestResult t = PairedTTest(a, b);
      ASSERT_TRUE(c.t_test && c.t_test->p_value);
      EXPECT_EQ(*c.t_test->p_value, *t.p_value);
      EXPECT_EQ(*c.t_test->mean_difference, *t.mean_difference);
      const WilcoxonResult w = WilcoxonSignedRank(a, b);
      ASSERT_TRUE(c.wilcoxon && c.wilcoxon->p_value);
      EXPECT_EQ(*c.wilcoxon->p_value, *w.p_value);
      const BootstrapResult bs = BootstrapMeanDifference(a, b);
      ASSERT_TRUE(c.bootstrap && c.bootstrap->ci);
      EXPECT_EQ(c.bootstrap->ci->lower, bs.ci->lower);
      // Means and sd over the pairs; delta = other - baseline. Tolerance: the
      // delta is a difference of means, the t-test's a mean of differences.
      double mean_b = 0;
      for (double v : b) mean_b += v / b.size();
      EXPECT_NEAR(*c.baseline.mean, mean_b, 1e-12);
      EXPECT_NEAR(*c.delta, *t.mean_difference, 1e-12);
      if (table.metrics[m].kind == "fraction") {
        EXPECT_NEAR(*c.delta_percent, 100 * *c.delta / mean_b, 1e-9);
      }
      double ss = 0;
      for (double v : b) ss += (v - mean_b) * (v - mean_b);
      EXPECT_NEAR(*c.baseline.sd, std::sqrt(ss / 3), 1e-12);
    }
  }
  // Average row: the mean of the rows, tests on the per-trial mean over rows.
  const MetricCell& avg = table.rows[2].pairs[0].metrics[0];
  EXPECT_NEAR(*avg.baseline.mean,
              (*table.rows[0].pairs[0].metrics[0].baseline.mean + *table.rows[1].pairs[0].metrics[0].baseline.mean) / 2,
              1e-12);
  std::vector<double> a, b;
  for (const char* trial : {"s01_A_1", "s01_A_2", "s02_A_1", "s02_A_2"}) {
    a.push_back((Value(records, "det_a", "other", trial, "pixel_mpjpe_mm") +
                 Value(records, "det_b", "other", trial, "pixel_mpjpe_mm")) / 2);
    b.push_back((Value(records, "det_a", "base", trial, "pixel_mpjpe_mm") +
                 Value(records, "det_b", "base", trial, "pixel_mpjpe_mm")) / 2);
  }
  EXPECT_EQ(*avg.t_test->p_value, *PairedTTest(a, b).p_value);
}

TEST(Table2, WritersHaveThePaperLayoutAndAreDeterministic) {
  const Table2 table = BuildTable2(Nominal(), Options(), "results.h5");
  const std::string md = Table2Markdown(table);
  EXPECT_THAT(md, HasSubstr("| Detector | MPJPE (mm) base | MPJPE (mm) other | Δ MPJPE (mm) | MPJPE p (paired t) |"));
  EXPECT_THAT(md, HasSubstr("GC q(10, 0.5) other | Δ GC q(10, 0.5) (%)"));
  EXPECT_THAT(md, HasSubstr("| **Average** |"));
  EXPECT_THAT(md, HasSubstr(" ± "));
  const PairCell& pc = table.rows[0].pairs[0];
  EXPECT_THAT(md, HasSubstr("| det_a | " + FormatFixed(*pc.metrics[0].baseline.mean, 3) + " ± " +
                            FormatFixed(*pc.metrics[0].baseline.sd, 3) + " |"));
  EXPECT_THAT(md, HasSubstr(FormatPValue(*pc.metrics[0].t_test->p_value)));
  const std::string tex = Table2Latex(table);
  for (const char* s : {"\\toprule", "\\midrule", "\\bottomrule", "\\cmidrule(lr){2-9}", "$\\pm$",
                        "$\\Delta$", "det\\_a", "\\begin{tabular}{l", "$\\downarrow$ MPJPE (mm)"}) {
    EXPECT_THAT(tex, HasSubstr(s));
  }
  const std::string csv = Table2Csv(table);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);  // header + 3 rows
  EXPECT_THAT(csv, HasSubstr("detector,sweep,baseline,other,n_trials,failed_baseline,failed_other,"
                             "not_converged_baseline,not_converged_other,"
                             "pixel_mpjpe_mm_baseline_n,pixel_mpjpe_mm_baseline_mean"));
  EXPECT_THAT(csv, HasSubstr("gc_10px_p_wilcoxon,gc_10px_p_wilcoxon_holm,gc_10px_bootstrap_ci_lower"));
  EXPECT_THAT(md, HasSubstr("| MPJPE p (paired t) | MPJPE p Holm (paired t) | MPJPE p (Wilcoxon) |"));
  EXPECT_THAT(csv, HasSubstr("\ndet_a,,base,other,4,0,0,0,0,4,"));
  // Same input -> byte-identical text.
  const Table2 again = BuildTable2(Nominal(), Options(), "results.h5");
  EXPECT_EQ(Table2Markdown(again), md);
  EXPECT_EQ(Table2Latex(again), tex);
  EXPECT_EQ(Table2Csv(again), csv);
}

TEST(Table2, FailedTasksAreCountedAndListedNotHidden) {
  std::vector<TaskRecord> rs = Nominal();
  for (TaskRecord& r : rs) {
    if (r.detector == "det_a" && r.method == "other" && r.trial_id == "s02_A_1") {
      r = Record(r.trial_id, r.subject, r.detector, r.method, 0, 0, false);
    }
  }
  testing::TempDir dir;
  const Table2 table = BuildTable2(ThroughFile(rs, dir), Options());
  const PairCell& pc = table.rows[0].pairs[0];
  EXPECT_EQ(pc.failed_other, std::vector<std::string>{"s02_A_1"});
  EXPECT_EQ(pc.n_trials, 3);
  EXPECT_EQ(pc.metrics[0].pairs.labels.size(), 3u);
  const std::string md = Table2Markdown(table);
  EXPECT_THAT(md, HasSubstr("| 3 | 1 (base 0, other 1) |"));
  EXPECT_THAT(md, HasSubstr("failed task s02_A_1_det_a_other (det_a, other, s02_A_1): solver diverged"));
  EXPECT_THAT(md, HasSubstr("paired on the intersection"));
  // The average row counts the failure too.
  EXPECT_EQ(table.rows[2].pairs[0].failed_other.size(), 1u);
  EXPECT_THAT(Table2Csv(table), HasSubstr("\ndet_a,,base,other,3,0,1,"));
}

// A task whose fit did not converge is ok and in the statistics, and counted
// in its own column (and in the average row), not hidden.
TEST(Table2, NotConvergedTasksAreCountedAndKept) {
  std::vector<TaskRecord> rs = Nominal();
  for (TaskRecord& r : rs)
    if (r.detector == "det_b" && r.method == "base" && r.trial_id == "s01_A_1") {
      r.solves = 31;
      r.solves_not_converged = 4;
    }
  testing::TempDir dir;
  const Table2 table = BuildTable2(ThroughFile(rs, dir), Options());
  const PairCell& pc = table.rows[1].pairs[0];
  EXPECT_EQ(pc.not_converged_baseline, std::vector<std::string>{"s01_A_1"});
  EXPECT_TRUE(pc.not_converged_other.empty());
  EXPECT_EQ(pc.n_trials, 4);
  EXPECT_EQ(pc.metrics[0].pairs.labels.size(), 4u);
  EXPECT_EQ(table.rows[2].pairs[0].not_converged_baseline.size(), 1u);
  EXPECT_THAT(Table2Markdown(table), HasSubstr("| 4 | 0 | 1 (base 1, other 0) |"));
  EXPECT_THAT(Table2Latex(table), HasSubstr("not conv."));
  EXPECT_THAT(Table2Csv(table), HasSubstr("\ndet_b,,base,other,4,0,0,1,0,"));
}

// The methods' observability notes are summarised per method: coordinates
// unobserved in every task (or how many), weak ones with the task count and
// the range of their std.
TEST(Table2, ObservabilityIsSummarisedPerMethod) {
  std::vector<TaskRecord> rs = Nominal();
  int k = 0;
  for (TaskRecord& r : rs) {
    if (r.method != "other") continue;
    r.notes.push_back(
        StrCat("observability: unobserved (held at neutral): elbow_flexion, scale humerus; ",
               "weak: thumb_ip_flexion (std ", 10 + k, ".5 deg)",
               k % 2 ? ", index_dip_flexion (std 30.0 deg)" : ""));
    ++k;
  }
  const Table2 table = BuildTable2(rs, Options());
  std::string note;
  for (const std::string& n : table.notes)
    if (n.rfind("other, observability", 0) == 0) note = n;
  EXPECT_THAT(note, HasSubstr("other, observability over 8 tasks"));
  EXPECT_THAT(note, HasSubstr("unobserved, held at neutral and left out of joint-angle metrics: "
                              "elbow_flexion, scale humerus;"));
  EXPECT_THAT(note, HasSubstr("thumb_ip_flexion (8, std 10.5-17.5 deg)"));
  EXPECT_THAT(note, HasSubstr("index_dip_flexion (4, std 30.0 deg)"));
}

TEST(Table2, DifferentTrialSetsArePairedOnTheIntersection) {
  std::vector<TaskRecord> rs;
  for (const TaskRecord& r : Nominal()) {
    if (r.detector == "det_b" && r.method == "base" && r.trial_id == "s01_A_2") continue;
    rs.push_back(r);
  }
  const Table2 table = BuildTable2(rs, Options());
  const MetricCell& c = table.rows[1].pairs[0].metrics[0];
  EXPECT_EQ(c.pairs.labels, (std::vector<std::string>{"s01_A_1", "s02_A_1", "s02_A_2"}));
  EXPECT_EQ(c.pairs.dropped_from_a, std::vector<std::string>{"s01_A_2"});
  bool said = false;
  for (const std::string& n : table.notes) {
    said = said || n.find("other vs base, MPJPE (mm) and GC q(10, 0.5) (det_b): paired on the intersection: "
                          "3 trials") != std::string::npos;
  }
  EXPECT_TRUE(said) << Table2Markdown(table);
  // The average row's tests use only trials paired in every row.
  EXPECT_EQ(table.rows[2].pairs[0].metrics[0].pairs.labels.size(), 3u);
}

TEST(Table2, FewerThanTwoPairsGiveNoPValueAndSaySo) {
  std::vector<TaskRecord> rs = {Record("s01_A_1", "s01", "det", "base", 5, 0.6),
                                Record("s01_A_1", "s01", "det", "other", 4, 0.9)};
  Table2Options o = Options();
  const Table2 table = BuildTable2(rs, o);
  ASSERT_EQ(table.rows.size(), 1u);  // one detector: no Average row
  const MetricCell& c = table.rows[0].pairs[0].metrics[0];
  EXPECT_FALSE(c.t_test->p_value.has_value());
  EXPECT_EQ(c.t_test->status, StatStatus::kTooFewPairs);
  const std::string md = Table2Markdown(table);
  EXPECT_THAT(md, HasSubstr("n/a (n=1)"));
  EXPECT_THAT(md, HasSubstr("n = 1 paired trial(s): no p-value (a paired test needs at least 2 pairs)"));
  EXPECT_THAT(md, HasSubstr("| 5.000 | 4.000 | -1.000 |"));  // n = 1: mean without sd
  // CSV leaves undefined values empty.
  EXPECT_THAT(Table2Csv(table), HasSubstr(",1,5,,1,4,,1,-1,-20,,,,"));
}

TEST(Table2, GroundTruthAddsTheTrueMpjpeColumns) {
  std::vector<TaskRecord> rs = Nominal();
  for (TaskRecord& r : rs) {
    if (r.status == "ok") r.metrics.emplace_back("true_mpjpe_hand_mm", r.method == "base" ? 3.0 : 2.5);
  }
  const Table2 table = BuildTable2(rs, Options());
  EXPECT_TRUE(table.has_ground_truth);
  ASSERT_EQ(table.metrics.size(), 3u);
  EXPECT_NEAR(*table.rows[0].pairs[0].metrics[2].delta, -0.5, 1e-12);
  EXPECT_THAT(Table2Markdown(table), HasSubstr("true MPJPE hand (mm) base"));
}

// The direction note counts, over the detector rows, where the other method
// is better (lower mm, higher GC) and significantly so, and whether the pixel
// MPJPE and the true error prefer the same method.
TEST(Table2, DirectionNoteCountsRowsWhereTheOtherMethodIsBetter) {
  std::vector<TaskRecord> rs = Nominal();
  for (TaskRecord& r : rs) {
    // det_a: other better on the truth (2.5 vs 3, varying); det_b: worse.
    const double jitter = 0.01 * (r.trial_id.back() - '0') + 0.02 * (r.subject.back() - '0');
    const double truth = r.detector == "det_a" ? (r.method == "base" ? 3.0 : 2.5 + jitter)
                                               : (r.method == "base" ? 3.0 : 3.5 + jitter);
    r.metrics.emplace_back("true_mpjpe_hand_mm", truth);
  }
  const Table2 table = BuildTable2(rs, Options());
  std::string direction;
  for (const std::string& n : table.notes)
    if (n.rfind("Direction,", 0) == 0) direction = n;
  EXPECT_EQ(direction,
            "Direction, other vs base over 2 detector row(s): lower MPJPE (mm) in 2 of 2 (p < 0.05 "
            "in 2); higher GC q(10, 0.5) in 2 of 2 (p < 0.05 in 2); lower true MPJPE hand (mm) in 1 "
            "of 2 (p < 0.05 in 1) (paired t, Holm); the pixel-derived MPJPE and the true 3D error prefer "
            "the same method in 1 of 2 row(s).");
  // The counted p-values are the table's own (Holm-adjusted).
  for (int row = 0; row < 2; ++row)
    for (int m = 0; m < 2; ++m) EXPECT_LT(*table.rows[row].pairs[0].metrics[m].t_test_p_holm, 0.05);
}

TEST(Table2, BadComparisonsNameTheKnownMethods) {
  Table2Options o = Options();
  o.baseline = "two_stage";
  try {
    BuildTable2(Nominal(), o, "x.h5");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("x.h5: compare baseline: Unknown method 'two_stage'"));
    EXPECT_THAT(e.what(), HasSubstr("base, other"));
  }
  o.baseline = "";
  EXPECT_THROW(BuildTable2(Nominal(), o), Error);
  o.baseline = "base";
  o.others = {"end_to_end"};
  EXPECT_THROW(BuildTable2(Nominal(), o), Error);
  o.others = {};
  o.tests = {"paired_tt"};
  try {
    BuildTable2(Nominal(), o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("paired_tt"));
    EXPECT_THAT(e.what(), HasSubstr("paired_t"));
  }
  // Only the baseline: nothing to compare.
  std::vector<TaskRecord> only_base;
  for (const TaskRecord& r : Nominal()) {
    if (r.method == "base") only_base.push_back(r);
  }
  EXPECT_THROW(BuildTable2(only_base, Options()), Error);
}

TEST(Table2, FormatsAreFixedAndHaveNoNegativeZero) {
  EXPECT_EQ(FormatFixed(-0.0001, 3), "0.000");
  EXPECT_EQ(FormatFixed(1.2345, 3), "1.234");  // binary 1.2345 is below the midpoint
  EXPECT_EQ(FormatFixed(-1.5, 1), "-1.5");
  EXPECT_EQ(FormatPValue(0.01234), "0.0123");
  EXPECT_EQ(FormatPValue(3.21e-5), "3.2e-05");
}

TEST(CurveBand, EqualsTheTTestIntervalPointwise) {
  const std::vector<double> x = {0, 1, 2};
  const std::vector<std::vector<double>> curves = {{0.1, 0.5, 0.9}, {0.2, 0.55, 0.8}, {0.0, 0.7, 0.95}};
  const CurveBand band = MeanWithConfidenceBand(x, curves, 0.95);
  EXPECT_EQ(band.n, 3);
  for (size_t k = 0; k < x.size(); ++k) {
    std::vector<double> v, zeros(3, 0.0);
    for (const auto& c : curves) v.push_back(c[k]);
    const PairedTTestResult t = PairedTTest(v, zeros);
    // Tolerance: the same formula evaluated in a different order.
    EXPECT_NEAR(band.lower[k], t.ci->lower, 1e-12);
    EXPECT_NEAR(band.upper[k], t.ci->upper, 1e-12);
    EXPECT_NEAR(band.mean[k], *t.mean_difference, 1e-12);
  }
  const CurveBand one = MeanWithConfidenceBand(x, {curves[0]});
  EXPECT_TRUE(std::isnan(one.lower[0]));
  EXPECT_EQ(one.mean[1], 0.5);
  EXPECT_THROW(MeanWithConfidenceBand(x, {{1, 2}}), Error);
}

TEST(GcCurves, AverageTrialsPerSubjectThenAcrossSubjects) {
  std::vector<TaskRecord> rs = {Record("s01_A_1", "s01", "d", "m", 1, 0.4), Record("s01_A_2", "s01", "d", "m", 1, 0.6),
                                Record("s02_A_1", "s02", "d", "m", 1, 0.9),
                                Record("s03_A_1", "s03", "d", "m", 1, 0, false)};
  const std::vector<GcCurveSummary> s = GcCurvesAcrossSubjects(rs);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].band.n, 2);  // subjects, not trials
  EXPECT_EQ(s[0].trials, 3);
  EXPECT_EQ(s[0].failed, 1);
  EXPECT_NEAR(s[0].band.mean[2], (0.5 + 0.9) / 2, 1e-12);
}

TEST(SweepCurves, XIsTheFirstAxisValue) {
  std::vector<TaskRecord> rs;
  for (int p = 0; p < 3; ++p) {
    for (int t = 0; t < 2; ++t) {
      TaskRecord r = Record("s0" + std::to_string(t) + "_A_1", "s0" + std::to_string(t), "det@p" + std::to_string(p),
                            "m", 2.0 * (p + 1) + t, 0.5);
      r.sweep_point = p;
      r.sweep_label = "detectors.0.epe_px=" + std::to_string(2 << p);
      rs.push_back(r);
    }
  }
  const std::vector<SweepSeries> s = SweepCurves(rs, "pixel_mpjpe_mm");
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].detector, "det");
  EXPECT_EQ(s[0].axis, "detectors.0.epe_px");
  EXPECT_EQ(s[0].band.x, (std::vector<double>{2, 4, 8}));
  EXPECT_NEAR(s[0].band.mean[1], 4.5, 1e-12);
  EXPECT_EQ(s[0].n_per_point, (std::vector<int>{2, 2, 2}));
  // Table rows of a sweep say their point.
  std::vector<TaskRecord> two = rs;
  for (const TaskRecord& r : rs) {
    TaskRecord o = r;
    o.method = "m2";
    o.id += "_m2";
    two.push_back(o);
  }
  Table2Options opt;
  opt.baseline = "m";
  const Table2 table = BuildTable2(two, opt);
  EXPECT_EQ(table.rows[1].sweep_label, "detectors.0.epe_px=4");
  EXPECT_THAT(Table2Markdown(table), HasSubstr("| det@p1 (detectors.0.epe_px=4) |"));
  EXPECT_THAT(Table2Csv(table), HasSubstr("\ndet@p1,detectors.0.epe_px=4,m,m2,2,0,0,"));
  for (TaskRecord& r : rs) r.sweep_label.clear();
  EXPECT_TRUE(SweepCurves(rs, "pixel_mpjpe_mm").empty());
}

// Holm over the table's family: every paired t p-value of the table (rows,
// Average, metrics) adjusted together, against statsmodels'
// multipletests(p, method='holm') on hand-made p-values (the HolmAdjust
// tests) and here against HolmAdjust of the table's own p-values.
TEST(Table2, HolmAdjustsOneFamilyPerTestOverTheWholeTable) {
  Table2Options o = Options();
  const Table2 table = BuildTable2(Nominal(), o);
  for (const std::string test : {"paired_t", "wilcoxon"}) {
    std::vector<double> p, holm;
    for (const Table2Row& row : table.rows)
      for (const PairCell& pc : row.pairs)
        for (const MetricCell& c : pc.metrics) {
          if (test == "paired_t") {
            p.push_back(*c.t_test->p_value);
            holm.push_back(*c.t_test_p_holm);
          } else {
            p.push_back(*c.wilcoxon->p_value);
            holm.push_back(*c.wilcoxon_p_holm);
          }
        }
    ASSERT_EQ(p.size(), 6u);  // 3 rows x 2 metrics
    EXPECT_EQ(holm, HolmAdjust(p)) << test;
    for (size_t i = 0; i < p.size(); ++i) EXPECT_GE(holm[i], p[i]);
  }
  bool noted = false;
  for (const std::string& n : table.notes) noted = noted || n.rfind("p Holm: ", 0) == 0;
  EXPECT_TRUE(noted);
  // Off: no adjusted values, no column, no note.
  o.correction = "none";
  const Table2 plain = BuildTable2(Nominal(), o);
  EXPECT_FALSE(plain.rows[0].pairs[0].metrics[0].t_test_p_holm);
  EXPECT_THAT(Table2Markdown(plain), ::testing::Not(HasSubstr("Holm")));
  EXPECT_THAT(Table2Csv(plain), ::testing::Not(HasSubstr("_holm")));
  o.correction = "bonferroni";
  try {
    BuildTable2(Nominal(), o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("bonferroni"));
    EXPECT_THAT(e.what(), HasSubstr("holm"));
  }
}

// A detector comparison: rows are the methods, each compared detector is
// paired with the baseline detector on the same trial and method; a known
// per-trial detector difference comes out exactly.
TEST(Table2, DetectorFactorPairsDetectorsWithinEachMethod) {
  std::vector<TaskRecord> rs;
  for (const char* method : {"two_stage", "end_to_end"}) {
    for (int t = 0; t < 5; ++t) {
      const std::string trial = "s0" + std::to_string(t + 1) + "_A_1";
      const std::string subject = "s0" + std::to_string(t + 1);
      const double base = 4 + 0.1 * t + (method[0] == 'e' ? -0.5 : 0);
      // new_det is 0.3 + 0.02 t mm better than the baseline on every trial.
      rs.push_back(Record(trial, subject, "rtm_hand5", method, base, 0.8));
      rs.push_back(Record(trial, subject, "new_det", method, base - 0.3 - 0.02 * t, 0.85 + 0.001 * t));
      rs.push_back(Record(trial, subject, "noisy", method, base + 1, 0.7));
    }
  }
  Table2Options o;
  o.factor = "detector";
  o.baseline = "rtm_hand5";
  o.tests = {"paired_t", "wilcoxon"};
  o.method_order = {"two_stage", "end_to_end"};
  o.detector_order = {"rtm_hand5", "new_det", "noisy"};
  const Table2 table = BuildTable2(rs, o, "det.h5");
  EXPECT_EQ(table.row_header, "Method");
  EXPECT_EQ(table.others, (std::vector<std::string>{"new_det", "noisy"}));
  ASSERT_EQ(table.rows.size(), 3u);
  EXPECT_EQ(table.rows[0].label, "two_stage");
  EXPECT_EQ(table.rows[1].label, "end_to_end");
  EXPECT_TRUE(table.rows[2].is_average);
  for (int row = 0; row < 2; ++row) {
    const MetricCell& c = table.rows[row].pairs[0].metrics[0];
    EXPECT_EQ(c.pairs.labels.size(), 5u);
    EXPECT_NEAR(*c.delta, -0.3 - 0.02 * 2, 1e-12);  // mean of -0.3 - 0.02 t, t = 0..4
    EXPECT_NEAR(*table.rows[row].pairs[1].metrics[0].delta, 1.0, 1e-12);
  }
  const std::string md = Table2Markdown(table);
  EXPECT_THAT(md, HasSubstr("Comparison of detectors: new_det, noisy against the baseline rtm_hand5 per method."));
  EXPECT_THAT(md, HasSubstr("| Method | new_det vs rtm_hand5: MPJPE (mm) rtm_hand5 |"));
  EXPECT_THAT(md, HasSubstr("| two_stage | "));
  EXPECT_THAT(Table2Csv(table), HasSubstr("method,sweep,baseline,other,"));
  EXPECT_THAT(Table2Latex(table), HasSubstr("\\label{tab:compare_detector}"));
  // The paired-difference figure data: the same differences per trial.
  const std::vector<PairedDifferenceGroup> g = TablePairedDifferences(table, 0);
  ASSERT_EQ(g.size(), 4u);  // 2 rows x 2 compared detectors
  EXPECT_EQ(g[0].row, "two_stage");
  EXPECT_EQ(g[0].other, "new_det");
  ASSERT_EQ(g[0].differences.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    const int t = g[0].trials[i].at(2) - '1';
    EXPECT_NEAR(g[0].differences[i], -0.3 - 0.02 * t, 1e-12);
  }
  // mean +- t_{0.975, 4} sd / sqrt(5): sd of 0.02 * (0..4) = 0.02 * sqrt(2.5).
  const double half = 2.7764451051977987 * 0.02 * std::sqrt(2.5) / std::sqrt(5.0);
  EXPECT_NEAR(*g[0].mean, -0.34, 1e-12);
  EXPECT_NEAR(*g[0].lower, -0.34 - half, 1e-9);
  EXPECT_NEAR(*g[0].upper, -0.34 + half, 1e-9);
  EXPECT_THROW(TablePairedDifferences(table, 9), Error);
  // A baseline that is a method, not a detector.
  o.baseline = "two_stage";
  try {
    BuildTable2(rs, o, "det.h5");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("Unknown detector 'two_stage'"));
    EXPECT_THAT(e.what(), HasSubstr("rtm_hand5"));
  }
}

// A detector present for one method only: its cells in the other row have
// nothing to pair and say so; failed tasks are counted per detector.
TEST(Table2, DetectorFactorWithMissingAndFailedTasks) {
  std::vector<TaskRecord> rs;
  for (int t = 0; t < 3; ++t) {
    const std::string trial = "s0" + std::to_string(t + 1) + "_A_1";
    const std::string subject = "s0" + std::to_string(t + 1);
    for (const char* method : {"m1", "m2"}) rs.push_back(Record(trial, subject, "base", method, 4 + t, 0.8));
    rs.push_back(Record(trial, subject, "new", "m1", 3 + t, 0.9, t != 1));  // fails on trial 2
  }
  Table2Options o;
  o.factor = "detector";
  o.baseline = "base";
  const Table2 table = BuildTable2(rs, o);
  ASSERT_EQ(table.rows.size(), 3u);
  const PairCell& m1 = table.rows[0].pairs[0];
  EXPECT_EQ(m1.n_trials, 2);
  EXPECT_EQ(m1.failed_other, (std::vector<std::string>{"s02_A_1"}));
  const PairCell& m2 = table.rows[1].pairs[0];
  EXPECT_EQ(m2.n_trials, 0);
  EXPECT_FALSE(m2.metrics[0].delta);
  EXPECT_THAT(Table2Markdown(table), HasSubstr("n/a (n=0)"));
}

// A swept option as the factor: its values are the levels, rows are
// detector / method (and the other axes), pairs on the same trial.
TEST(Table2, SweepAxisFactorComparesTheAxisValues) {
  std::vector<TaskRecord> rs;
  int point = 0;
  for (const char* noise : {"2", "4"}) {
    for (const char* anatomy : {"false", "true"}) {
      const std::string label = std::string("detectors.0.epe_px=") + noise + ",data.anatomy_variation=" + anatomy;
      for (int t = 0; t < 3; ++t) {
        const std::string trial = "s0" + std::to_string(t + 1) + "_A_1";
        TaskRecord r = Record(trial, "s0" + std::to_string(t + 1), "det@p" + std::to_string(point), "m",
                              std::atof(noise) + (anatomy[0] == 't' ? 0.5 + 0.01 * t : 0), 0.8);
        r.sweep_point = point;
        r.sweep_label = label;
        r.id += label;
        rs.push_back(r);
      }
      ++point;
    }
  }
  Table2Options o;
  o.factor = "data.anatomy_variation";
  o.baseline = "false";
  const Table2 table = BuildTable2(rs, o);
  EXPECT_EQ(table.others, (std::vector<std::string>{"true"}));
  EXPECT_EQ(table.level_noun, "value of data.anatomy_variation");
  ASSERT_EQ(table.rows.size(), 3u);
  EXPECT_EQ(table.rows[0].label, "det / m");
  EXPECT_EQ(table.rows[0].sweep_label, "detectors.0.epe_px=2");
  EXPECT_EQ(table.rows[1].sweep_label, "detectors.0.epe_px=4");
  for (int row = 0; row < 2; ++row) EXPECT_NEAR(*table.rows[row].pairs[0].metrics[0].delta, 0.51, 1e-12);
  EXPECT_THAT(Table2Markdown(table), HasSubstr("| det / m (detectors.0.epe_px=2) |"));
  o.factor = "data.rig";
  try {
    BuildTable2(rs, o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("compare factor 'data.rig'"));
    EXPECT_THAT(e.what(), HasSubstr("method, detector, data.anatomy_variation, detectors.0.epe_px"));
  }
  // The method factor on the same records pairs nothing across points but
  // runs; the detector factor with a single detector has nothing to compare.
  o.factor = "detector";
  o.baseline = "det";
  EXPECT_THROW(BuildTable2(rs, o), Error);
}

// Two tasks that fall in the same cell for one trial are an error, not a
// silent overwrite.
TEST(Table2, TwoTasksInOneCellAreAnError) {
  std::vector<TaskRecord> rs = Nominal();
  TaskRecord dup = rs.front();
  dup.id = "other_id";
  rs.push_back(dup);
  try {
    BuildTable2(rs, Options());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("other_id"));
    EXPECT_THAT(e.what(), HasSubstr("one task per trial"));
  }
}

// Metric columns by name: units and directions from the name; names whose
// direction cannot be told are refused.
TEST(Table2, MetricColumnsByName) {
  EXPECT_EQ(MetricColumn("pixel_mpjpe_mm").header, "MPJPE (mm)");
  EXPECT_EQ(MetricColumn("gc_5px").kind, "fraction");
  EXPECT_EQ(MetricColumn("heldout_gc_10px").header, "held-out GC q(10, 0.5)");
  EXPECT_EQ(MetricColumn("det_pck_5px").kind, "fraction");
  EXPECT_EQ(MetricColumn("det_agree_detected_share").kind, "fraction");
  EXPECT_THROW(MetricColumn("det_conf_spearman"), Error);  // which sign is better is not in the name
  EXPECT_EQ(MetricColumn("det_epe_px").kind, "px");
  EXPECT_EQ(MetricColumn("det_epe_px").header, "det_epe (px)");
  EXPECT_EQ(MetricColumn("joint_angle_rmse_deg").kind, "deg");
  EXPECT_EQ(MetricColumn("jitter_rms_hand_m_s2").kind, "m/s^2");
  EXPECT_THROW(MetricColumn("wobble"), Error);
  std::vector<TaskRecord> rs = Nominal();
  for (TaskRecord& r : rs) r.metrics.emplace_back("det_epe_px", r.method == "base" ? 2.0 : 2.0);
  Table2Options o = Options();
  o.metrics = {"det_epe_px", "gc_10px"};
  const Table2 table = BuildTable2(rs, o);
  ASSERT_EQ(table.metrics.size(), 2u);
  EXPECT_EQ(table.metrics[0].name, "det_epe_px");
  // Identical values (a 2D metric under a method comparison): no test.
  EXPECT_EQ(table.rows[0].pairs[0].metrics[0].t_test->status, StatStatus::kAllDifferencesZero);
  EXPECT_THAT(Table2Markdown(table), HasSubstr("Δ det_epe (px)"));
  o.metrics = {"det_pck_5px"};
  try {
    BuildTable2(rs, o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("compare metric 'det_pck_5px': no task has it"));
  }
}

TEST(GcThresholdText, ThresholdOfTheRunnersGcNames) {
  EXPECT_EQ(GcThresholdText("gc_10px"), "10");
  EXPECT_EQ(GcThresholdText("gc_2.5px"), "2.5");
  EXPECT_EQ(GcThresholdText("heldout_gc_10px"), "");
  EXPECT_EQ(GcThresholdText("gc_px"), "");
  EXPECT_EQ(GcThresholdText("pixel_mpjpe_mm"), "");
}

TEST(ChooseGcMetric, TenPixelsWhenPresentElseTheLargestThreshold) {
  TaskRecord a, b;
  a.metrics = {{"gc_1px", 0.1}, {"gc_2.5px", 0.2}, {"heldout_gc_20px", 0.3}};
  b.metrics = {{"gc_5px", 0.4}};
  EXPECT_EQ(ChooseGcMetric({a}), "gc_2.5px");
  EXPECT_EQ(ChooseGcMetric({a, b}), "gc_5px");
  b.metrics.push_back({"gc_10px", 0.5});
  EXPECT_EQ(ChooseGcMetric({a, b}), "gc_10px");
  EXPECT_EQ(ChooseGcMetric({}), "gc_10px");
  TaskRecord none;
  none.metrics = {{"pixel_mpjpe_mm", 1}};
  EXPECT_EQ(ChooseGcMetric({none}), "gc_10px");
}

}  // namespace
}  // namespace hb
