#pragma once

// Paired statistics for method comparisons (docs/architecture.md s.9, paper section III):
// paired t-test, Wilcoxon signed-rank test, bootstrap confidence interval of
// the mean difference, Cohen's d_z, Holm and Bonferroni corrections, and the
// pairing of two labelled samples on their common trial ids.
//
// Conventions shared by every function here:
// - Two samples a and b are paired element by element; the differences are
//   d_i = a_i - b_i, in the units of the inputs (e.g. mpjpe_mm). "greater"
//   alternatives mean a > b.
// - Bad input throws hb::Error: a and b of different lengths, or a value that
//   is NaN or infinite (the message names the sample and the index). A failed
//   trial must be reported as failed by the caller, never passed in as NaN.
// - An expected numerical outcome (too few pairs, zero variance, all
//   differences zero) is a status in the result record with a plain message;
//   statistics that are undefined in that case are empty optionals, never NaN.
// - Every result records n, the options that shaped it and, for the
//   bootstrap, the number of resamples and the seed.
// docs/statistics.md gives each formula and the scipy call it reproduces.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hb {

// Alternative hypothesis about the differences d = a - b.
enum class Alternative {
  kTwoSided,  // location of d != 0
  kGreater,   // location of d > 0 (a larger than b)
  kLess,      // location of d < 0 (a smaller than b)
};
// "two-sided", "greater", "less" (the scipy spellings).
std::string AlternativeName(Alternative alternative);
// Inverse of AlternativeName; throws hb::Error listing the known names.
Alternative ParseAlternative(std::string_view name);

// Outcome of a statistic. Anything but kOk comes with a message saying why and
// leaves the undefined fields of the record empty.
enum class StatStatus {
  kOk,
  kTooFewPairs,         // n < 2: no spread, no test
  kZeroVariance,        // all differences equal (and not all zero): sd = 0
  kAllDifferencesZero,  // every d_i == 0: a and b are identical
  kDegenerate,          // e.g. BCa: all bootstrap replicates on one side
};
// "ok", "too_few_pairs", "zero_variance", "all_differences_zero", "degenerate".
std::string StatStatusName(StatStatus status);

// A closed interval [lower, upper]; an end may be -inf or +inf for one-sided
// confidence intervals.
struct Interval {
  double lower = 0;
  double upper = 0;
};

// d_i = a_i - b_i. Throws hb::Error if the lengths differ or a value is not
// finite; `what` (e.g. "PairedTTest") prefixes the message.
std::vector<double> PairedDifferences(const std::vector<double>& a,
                                      const std::vector<double>& b,
                                      std::string_view what = "PairedDifferences");

// ---------------------------------------------------------------------------
// Paired t-test (Student 1908): t = mean(d) / (sd(d) / sqrt(n)), df = n - 1.

struct PairedTTestOptions {
  Alternative alternative = Alternative::kTwoSided;  // hypothesis tested
  // Level of the confidence interval of the mean difference, in (0, 1). The
  // interval is two-sided for kTwoSided and one-sided (one infinite end) for
  // kGreater / kLess, as scipy's TtestResult.confidence_interval.
  double confidence_level = 0.95;
  // Throws "PairedTTestOptions::confidence_level = 1. Violated constraint:
  // 0 < confidence_level < 1".
  void Check() const;
};

struct PairedTTestResult {
  StatStatus status = StatStatus::kOk;
  std::string message;  // empty when kOk; otherwise why p etc. are missing
  int n = 0;            // number of pairs used
  Alternative alternative = Alternative::kTwoSided;
  double confidence_level = 0.95;
  std::optional<double> mean_difference;  // mean(a - b), input units; n >= 1
  std::optional<double> sd_difference;    // sample sd (n - 1 denominator); n >= 2
  std::optional<double> t;                // t statistic
  int df = 0;                             // degrees of freedom n - 1 (0 if n < 1)
  std::optional<double> p_value;          // from Student's t (Boost.Math)
  std::optional<Interval> ci;             // CI of the mean difference, input units
  std::optional<double> cohens_dz;        // mean / sd, dimensionless
  bool ok() const { return status == StatStatus::kOk; }
};

// Matches scipy.stats.ttest_rel(a, b, alternative=...) and its
// confidence_interval(confidence_level). Throws hb::Error on bad input (see
// the top of this file) or bad options.
PairedTTestResult PairedTTest(const std::vector<double>& a, const std::vector<double>& b,
                              const PairedTTestOptions& options = {});

// ---------------------------------------------------------------------------
// Wilcoxon signed-rank test (Wilcoxon 1945), zero differences discarded
// ("wilcox" zero method).

enum class WilcoxonMethod {
  kAuto,    // exact if no zeros, no ties and n <= max_exact_n; else approx
  kExact,   // exact null distribution; falls back to approx (with a note) if
            // there are zeros or ties or n > max_exact_n
  kApprox,  // normal approximation
};
// "auto", "exact", "approx".
std::string WilcoxonMethodName(WilcoxonMethod method);

struct WilcoxonOptions {
  Alternative alternative = Alternative::kTwoSided;
  WilcoxonMethod method = WilcoxonMethod::kAuto;
  // Normal approximation only: move the statistic 0.5 towards its mean
  // (scipy's correction=True).
  bool continuity_correction = false;
  // Normal approximation only: reduce the variance for tied |d| ranks, by
  // sum(t^3 - t) / 48 (scipy always does; false gives the untied variance).
  bool tie_correction = true;
  // Largest number of non-zero differences for the exact distribution, in
  // [1, 63] (counts are held in 64-bit integers). scipy's 'auto' uses 50.
  int max_exact_n = 50;
  // Throws "WilcoxonOptions::max_exact_n = 70. Violated constraint: ...".
  void Check() const;
};

struct WilcoxonResult {
  StatStatus status = StatStatus::kOk;
  std::string message;  // empty when kOk
  std::string note;     // e.g. why exact fell back to approx; small-n warning
  Alternative alternative = Alternative::kTwoSided;
  int n = 0;              // pairs given
  int n_zero = 0;         // pairs with d_i == 0, discarded
  int n_used = 0;         // n - n_zero, the pairs ranked
  bool has_ties = false;  // some non-zero |d_i| are equal (average ranks used)
  WilcoxonMethod method_used = WilcoxonMethod::kExact;  // kExact or kApprox
  bool continuity_correction = false;                   // as applied (approx only)
  bool tie_correction = true;                           // as applied (approx only)
  std::optional<double> r_plus;     // sum of ranks of positive d
  std::optional<double> r_minus;    // sum of ranks of negative d
  // scipy's statistic: min(r_plus, r_minus) for two-sided, r_plus otherwise.
  std::optional<double> statistic;
  // Approx only: (statistic - mean - correction) / sd, as scipy's zstatistic
  // (so <= 0 for two-sided; see r_plus / r_minus for the direction).
  std::optional<double> z;
  std::optional<double> p_value;
  bool ok() const { return status == StatStatus::kOk; }
};

// Matches scipy.stats.wilcoxon(a, b, zero_method='wilcox', correction=...,
// alternative=..., method='exact' | 'approx') (scipy 1.10). Throws hb::Error
// on bad input or options.
WilcoxonResult WilcoxonSignedRank(const std::vector<double>& a,
                                  const std::vector<double>& b,
                                  const WilcoxonOptions& options = {});

// The exact null distribution of the signed-rank statistic R+ for n untied,
// non-zero differences: element s is the number of the 2^n sign patterns with
// R+ = s, s = 0 .. n(n+1)/2 (dynamic programming over rank sums). n in
// [0, 63]; throws hb::Error otherwise.
std::vector<uint64_t> WilcoxonExactCounts(int n);

// ---------------------------------------------------------------------------
// Effect size.

struct EffectSizeResult {
  StatStatus status = StatStatus::kOk;
  std::string message;  // empty when kOk
  int n = 0;
  std::optional<double> cohens_dz;  // mean(d) / sd(d), sd with n - 1
  bool ok() const { return status == StatStatus::kOk; }
};

// Cohen's d_z for paired samples (Cohen 1988; Lakens 2013, eq. 5). Throws
// hb::Error on bad input.
EffectSizeResult CohensDz(const std::vector<double>& a, const std::vector<double>& b);

// ---------------------------------------------------------------------------
// Bootstrap confidence interval of the mean difference (Efron & Tibshirani
// 1993, ch. 13 and 14).

enum class BootstrapMethod {
  kPercentile,  // quantiles alpha/2 and 1 - alpha/2 of the replicates
  kBca,         // bias-corrected and accelerated (jackknife acceleration)
};
// "percentile", "bca".
std::string BootstrapMethodName(BootstrapMethod method);

struct BootstrapOptions {
  int resamples = 10000;           // number of bootstrap resamples, >= 100
  double confidence_level = 0.95;  // in (0, 1)
  BootstrapMethod method = BootstrapMethod::kPercentile;
  // Seed of the resampling stream. Same data, options and seed -> the same
  // resample indices on every platform (core/random.h Rng, docs/statistics.md).
  uint64_t seed = 1;
  void Check() const;
};

struct BootstrapResult {
  StatStatus status = StatStatus::kOk;
  std::string message;  // empty when kOk
  int n = 0;            // pairs
  int resamples = 0;    // as run
  uint64_t seed = 0;    // as run
  BootstrapMethod method = BootstrapMethod::kPercentile;
  double confidence_level = 0.95;
  std::optional<double> mean_difference;  // the estimate, input units
  std::optional<Interval> ci;             // input units
  std::optional<double> bias_z0;          // BCa only: bias correction z0
  std::optional<double> acceleration;     // BCa only: jackknife acceleration a
  bool ok() const { return status == StatStatus::kOk; }
};

// Resamples the n pairs with replacement (i.e. the differences), `resamples`
// times, and returns the interval of the mean difference. Throws hb::Error on
// bad input or options.
BootstrapResult BootstrapMeanDifference(const std::vector<double>& a,
                                        const std::vector<double>& b,
                                        const BootstrapOptions& options = {});

// The interval step alone, from given replicates of the mean of `differences`
// (any order): the same formulas as scipy.stats.bootstrap (percentiles with
// numpy's linear interpolation; BCa as scipy's _bca_interval). Used by
// BootstrapMeanDifference and by tests against scipy. Returns status
// kDegenerate (and no interval) when BCa is undefined; z0 and a are filled for
// BCa. Throws hb::Error if a list is empty or `confidence_level` is not in
// (0, 1).
BootstrapResult BootstrapIntervalFromReplicates(const std::vector<double>& differences,
                                                std::vector<double> replicates,
                                                double confidence_level,
                                                BootstrapMethod method);

// ---------------------------------------------------------------------------
// Multiple comparisons across a family of m p-values (e.g. every method
// against the baseline, per metric).

// Holm (1979) step-down adjusted p-values, in input order: with p sorted
// ascending, p_adj(i) = max over j <= i of min(1, (m - j + 1) p(j)); monotone
// in p, capped at 1 (statsmodels multipletests(method='holm')). Reject H_i at
// family-wise level alpha iff p_adj[i] <= alpha. Throws hb::Error naming the
// index of a NaN or a value outside [0, 1].
std::vector<double> HolmAdjust(const std::vector<double>& p_values);
// Bonferroni: min(1, m p_i). Same input rules.
std::vector<double> BonferroniAdjust(const std::vector<double>& p_values);

// ---------------------------------------------------------------------------
// Pairing two labelled samples (trial id -> value) on their common labels.

struct LabelledValue {
  std::string label;  // trial id, unique within a sample
  double value = 0;   // finite
};

struct PairedSamples {
  std::vector<std::string> labels;  // common labels, in the order of sample a
  std::vector<double> a;            // a's value for labels[i]
  std::vector<double> b;            // b's value for labels[i]
  std::vector<std::string> dropped_from_a;  // a's labels missing from b, a's order
  std::vector<std::string> dropped_from_b;  // b's labels missing from a, b's order
  std::string name_a = "a";                 // sample names used in Describe()
  std::string name_b = "b";
  // True when both samples had the same trial set (nothing dropped).
  bool complete() const { return dropped_from_a.empty() && dropped_from_b.empty(); }
  // "paired on all 20 trials" or "paired on the intersection: 18 trials;
  // dropped from two_stage (2 of 20): t03, t07; dropped from end_to_end
  // (1 of 19): t11".
  std::string Describe() const;
};

// Pairs a and b on the labels present in both. Throws hb::Error naming the
// sample and label of a duplicate label or a non-finite value.
PairedSamples PairByLabel(const std::vector<LabelledValue>& a,
                          const std::vector<LabelledValue>& b,
                          std::string_view name_a = "a", std::string_view name_b = "b");

// ---------------------------------------------------------------------------
// One paired comparison of two methods on one metric: every test above on the
// pairs PairByLabel made, with the pairing report kept beside the numbers.

struct PairedComparisonOptions {
  PairedTTestOptions t_test;
  WilcoxonOptions wilcoxon;
  BootstrapOptions bootstrap;
};

struct PairedComparison {
  PairedSamples pairs;         // which trials were used and which dropped
  std::string pairing;         // pairs.Describe()
  PairedTTestResult t_test;    // includes Cohen's d_z
  WilcoxonResult wilcoxon;
  BootstrapResult bootstrap;   // CI of mean(a - b)
};

// Runs PairedTTest, WilcoxonSignedRank and BootstrapMeanDifference on
// pairs.a - pairs.b. Throws hb::Error on bad options; statuses of the single
// tests are in their records.
PairedComparison ComparePaired(const PairedSamples& pairs,
                               const PairedComparisonOptions& options = {});

}  // namespace hb
