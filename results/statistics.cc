#include "results/statistics.h"

#include "core/random.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>

#include "core/error.h"

namespace hb {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Summary of the differences shared by the t-test, d_z and the bootstrap.
struct Moments {
  int n = 0;
  double mean = 0;
  double sd = 0;  // n - 1 denominator; 0 when n < 2
  bool all_zero = true;
};

Moments ComputeMoments(const std::vector<double>& d) {
  Moments m;
  m.n = static_cast<int>(d.size());
  if (d.empty()) return m;
  m.mean = std::accumulate(d.begin(), d.end(), 0.0) / m.n;
  // Two-pass variance: stable when the mean is large against the spread.
  double ss = 0;
  for (double x : d) {
    ss += (x - m.mean) * (x - m.mean);
    if (x != 0) m.all_zero = false;
  }
  if (m.n >= 2) m.sd = std::sqrt(ss / (m.n - 1));
  return m;
}

// Status and message for a sample of differences too small or too flat for a
// statistic that divides by the sd. Returns kOk when the statistic is defined.
StatStatus SpreadStatus(const Moments& m, std::string_view what, std::string* message) {
  if (m.n < 2) {
    *message = StrCat(what, ": n = ", m.n, ": a paired statistic needs at least 2 pairs");
    return StatStatus::kTooFewPairs;
  }
  if (m.all_zero) {
    *message = StrCat(what, ": all ", m.n,
                      " differences are zero (the two samples are identical): sd = 0, "
                      "the statistic is undefined");
    return StatStatus::kAllDifferencesZero;
  }
  if (m.sd == 0) {
    *message = StrCat(what, ": all ", m.n, " differences equal ", m.mean,
                      ": sd = 0, the statistic is undefined");
    return StatStatus::kZeroVariance;
  }
  return StatStatus::kOk;
}

void CheckLevel(double level, std::string_view field) {
  if (!(level > 0 && level < 1))
    HB_THROW(field, " = ", level, ". Violated constraint: 0 < confidence_level < 1");
}

double NormalCdf(double z) { return boost::math::cdf(boost::math::normal(), z); }
double NormalSf(double z) {
  return boost::math::cdf(boost::math::complement(boost::math::normal(), z));
}
double NormalQuantile(double p) { return boost::math::quantile(boost::math::normal(), p); }

// numpy.percentile(sorted, 100 q) with the default 'linear' method: virtual
// index h = q (B - 1), linear interpolation between the neighbours.
double LinearQuantile(const std::vector<double>& sorted, double q) {
  const double h = q * static_cast<double>(sorted.size() - 1);
  const double lo = std::floor(h);
  const size_t i = static_cast<size_t>(lo);
  if (i + 1 >= sorted.size()) return sorted.back();
  const double t = h - lo;
  const double a = sorted[i], b = sorted[i + 1];
  // numpy's _lerp: interpolate from the nearer end, exact at t = 0 and 1.
  return t < 0.5 ? a + (b - a) * t : b - (b - a) * (1 - t);
}

// Average ranks (1-based) of |d|, as scipy.stats.rankdata(method='average');
// also returns the sizes of the groups of ties.
std::vector<double> AverageRanks(const std::vector<double>& abs_d,
                                 std::vector<int>* tie_sizes) {
  const size_t n = abs_d.size();
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t i, size_t j) { return abs_d[i] < abs_d[j]; });
  std::vector<double> ranks(n);
  for (size_t start = 0; start < n;) {
    size_t end = start + 1;
    while (end < n && abs_d[order[end]] == abs_d[order[start]]) ++end;
    // Positions start..end-1 hold ranks start+1..end; their mean:
    const double rank = 0.5 * static_cast<double>(start + 1 + end);
    for (size_t k = start; k < end; ++k) ranks[order[k]] = rank;
    if (end - start > 1) tie_sizes->push_back(static_cast<int>(end - start));
    start = end;
  }
  return ranks;
}

}  // namespace

std::string AlternativeName(Alternative alternative) {
  switch (alternative) {
    case Alternative::kTwoSided: return "two-sided";
    case Alternative::kGreater: return "greater";
    case Alternative::kLess: return "less";
  }
  return "unknown";
}

Alternative ParseAlternative(std::string_view name) {
  for (Alternative a : {Alternative::kTwoSided, Alternative::kGreater, Alternative::kLess})
    if (AlternativeName(a) == name) return a;
  HB_THROW(UnknownNameMessage("alternative", name, {"two-sided", "greater", "less"}));
}

std::string StatStatusName(StatStatus status) {
  switch (status) {
    case StatStatus::kOk: return "ok";
    case StatStatus::kTooFewPairs: return "too_few_pairs";
    case StatStatus::kZeroVariance: return "zero_variance";
    case StatStatus::kAllDifferencesZero: return "all_differences_zero";
    case StatStatus::kDegenerate: return "degenerate";
  }
  return "unknown";
}

std::string WilcoxonMethodName(WilcoxonMethod method) {
  switch (method) {
    case WilcoxonMethod::kAuto: return "auto";
    case WilcoxonMethod::kExact: return "exact";
    case WilcoxonMethod::kApprox: return "approx";
  }
  return "unknown";
}

std::string BootstrapMethodName(BootstrapMethod method) {
  switch (method) {
    case BootstrapMethod::kPercentile: return "percentile";
    case BootstrapMethod::kBca: return "bca";
  }
  return "unknown";
}

std::vector<double> PairedDifferences(const std::vector<double>& a,
                                      const std::vector<double>& b, std::string_view what) {
  if (a.size() != b.size())
    HB_THROW(what, ": a has ", a.size(), " values but b has ", b.size(),
             "; a paired statistic needs one b per a (PairByLabel pairs on trial ids)");
  std::vector<double> d(a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(a[i]))
      HB_THROW(what, ": a[", i, "] = ", a[i],
               " is not finite; statistics need finite values (report a failed trial as "
               "failed, not as NaN)");
    if (!std::isfinite(b[i]))
      HB_THROW(what, ": b[", i, "] = ", b[i],
               " is not finite; statistics need finite values (report a failed trial as "
               "failed, not as NaN)");
    d[i] = a[i] - b[i];
    if (!std::isfinite(d[i]))
      HB_THROW(what, ": a[", i, "] - b[", i, "] = ", a[i], " - ", b[i],
               " overflows; rescale the inputs");
  }
  return d;
}

// ---------------------------------------------------------------------------

void PairedTTestOptions::Check() const {
  CheckLevel(confidence_level, "PairedTTestOptions::confidence_level");
}

PairedTTestResult PairedTTest(const std::vector<double>& a, const std::vector<double>& b,
                              const PairedTTestOptions& options) {
  options.Check();
  const std::vector<double> d = PairedDifferences(a, b, "PairedTTest");
  const Moments m = ComputeMoments(d);
  PairedTTestResult r;
  r.n = m.n;
  r.alternative = options.alternative;
  r.confidence_level = options.confidence_level;
  r.df = std::max(0, m.n - 1);
  if (m.n >= 1) r.mean_difference = m.mean;
  if (m.n >= 2) r.sd_difference = m.sd;
  r.status = SpreadStatus(m, "PairedTTest", &r.message);
  if (!r.ok()) return r;

  const double se = m.sd / std::sqrt(static_cast<double>(m.n));
  const double t = m.mean / se;
  const boost::math::students_t dist(r.df);
  r.t = t;
  r.cohens_dz = m.mean / m.sd;
  const double alpha = 1 - options.confidence_level;
  switch (options.alternative) {
    case Alternative::kTwoSided: {
      r.p_value = 2 * boost::math::cdf(boost::math::complement(dist, std::fabs(t)));
      const double q = boost::math::quantile(boost::math::complement(dist, alpha / 2));
      r.ci = Interval{m.mean - q * se, m.mean + q * se};
      break;
    }
    case Alternative::kGreater: {
      r.p_value = boost::math::cdf(boost::math::complement(dist, t));
      const double q = boost::math::quantile(boost::math::complement(dist, alpha));
      r.ci = Interval{m.mean - q * se, kInf};
      break;
    }
    case Alternative::kLess: {
      r.p_value = boost::math::cdf(dist, t);
      const double q = boost::math::quantile(boost::math::complement(dist, alpha));
      r.ci = Interval{-kInf, m.mean + q * se};
      break;
    }
  }
  r.p_value = std::min(1.0, *r.p_value);
  return r;
}

// ---------------------------------------------------------------------------

void WilcoxonOptions::Check() const {
  if (max_exact_n < 1 || max_exact_n > 63)
    HB_THROW("WilcoxonOptions::max_exact_n = ", max_exact_n,
             ". Violated constraint: 1 <= max_exact_n <= 63");
}

std::vector<uint64_t> WilcoxonExactCounts(int n) {
  if (n < 0 || n > 63)
    HB_THROW("WilcoxonExactCounts: n = ", n,
             ". Violated constraint: 0 <= n <= 63 (counts up to 2^n in 64 bits)");
  const int max_sum = n * (n + 1) / 2;
  std::vector<uint64_t> counts(max_sum + 1, 0);
  counts[0] = 1;
  // Add ranks 1..n one at a time: rank k either joins R+ or not.
  for (int k = 1; k <= n; ++k) {
    const int top = k * (k + 1) / 2;
    for (int s = top; s >= k; --s) counts[s] += counts[s - k];
  }
  return counts;
}

namespace {

// Stages of WilcoxonSignedRank.

// Chooses the method: true for the exact p-value, which needs untied,
// non-zero differences (r's n_zero, has_ties and n_used are set). With
// method exact and these missing, says why in r->note.
bool ExactWilcoxon(const WilcoxonOptions& options, WilcoxonResult* r) {
  const bool exact_possible = r->n_zero == 0 && !r->has_ties && r->n_used <= options.max_exact_n;
  bool exact = false;
  if (options.method == WilcoxonMethod::kAuto) {
    exact = exact_possible;
  } else if (options.method == WilcoxonMethod::kExact) {
    exact = exact_possible;
    if (!exact) {
      std::vector<std::string> why;
      if (r->n_zero > 0) why.push_back(StrCat(r->n_zero, " zero differences"));
      if (r->has_ties) why.push_back("tied |differences|");
      if (r->n_used > options.max_exact_n)
        why.push_back(StrCat("n_used = ", r->n_used, " > max_exact_n = ", options.max_exact_n));
      r->note = StrCat("exact p-value not available (", Join(why, ", "),
                       "): used the normal approximation");
    }
  }
  return exact;
}

// The exact p-value of R+ = r_plus for n_used untied, non-zero differences.
double WilcoxonExactP(int n_used, double r_plus, Alternative alternative) {
  const std::vector<uint64_t> counts = WilcoxonExactCounts(n_used);
  const int max_sum = static_cast<int>(counts.size()) - 1;
  const int rp = static_cast<int>(std::lround(r_plus));
  // Integer tail sums are exact; one rounding when scaled by 2^-n.
  uint64_t le = 0, ge = 0;
  for (int s = 0; s <= rp; ++s) le += counts[s];
  for (int s = rp; s <= max_sum; ++s) ge += counts[s];
  const double p_le = std::ldexp(static_cast<double>(le), -n_used);
  const double p_ge = std::ldexp(static_cast<double>(ge), -n_used);
  double p = 0;
  switch (alternative) {
    case Alternative::kTwoSided:
      p = 2 * rp == max_sum ? 1.0 : 2 * std::min(p_le, p_ge);
      break;
    case Alternative::kGreater: p = p_ge; break;
    case Alternative::kLess: p = p_le; break;
  }
  return std::min(1.0, p);
}

// The normal approximation of the statistic `stat` (with the tie and
// continuity corrections the options ask for): method, z, p-value and a note
// when n_used is small.
void WilcoxonNormalApproximation(double stat, const std::vector<int>& tie_sizes,
                                 const WilcoxonOptions& options, WilcoxonResult* r) {
  r->method_used = WilcoxonMethod::kApprox;
  r->continuity_correction = options.continuity_correction;
  r->tie_correction = options.tie_correction;
  const double nu = r->n_used;
  const double mean = nu * (nu + 1) / 4;
  double var24 = nu * (nu + 1) * (2 * nu + 1);
  if (options.tie_correction)
    for (int t : tie_sizes) var24 -= 0.5 * t * (static_cast<double>(t) * t - 1);
  const double sd = std::sqrt(var24 / 24);
  double shift = 0;
  if (options.continuity_correction) {
    switch (options.alternative) {
      case Alternative::kTwoSided:
        shift = stat > mean ? 0.5 : (stat < mean ? -0.5 : 0.0);
        break;
      case Alternative::kGreater: shift = 0.5; break;
      case Alternative::kLess: shift = -0.5; break;
    }
  }
  const double z = (stat - mean - shift) / sd;
  r->z = z;
  switch (options.alternative) {
    case Alternative::kTwoSided: r->p_value = std::min(1.0, 2 * NormalSf(std::fabs(z))); break;
    case Alternative::kGreater: r->p_value = NormalSf(z); break;
    case Alternative::kLess: r->p_value = NormalCdf(z); break;
  }
  if (r->n_used < 10) {
    if (!r->note.empty()) r->note += "; ";
    r->note += StrCat("normal approximation with only ", r->n_used,
                      " non-zero differences is inaccurate");
  }
}

}  // namespace

WilcoxonResult WilcoxonSignedRank(const std::vector<double>& a,
                                  const std::vector<double>& b,
                                  const WilcoxonOptions& options) {
  options.Check();
  const std::vector<double> d_all = PairedDifferences(a, b, "WilcoxonSignedRank");
  WilcoxonResult r;
  r.alternative = options.alternative;
  r.n = static_cast<int>(d_all.size());
  if (r.n < 2) {
    r.status = StatStatus::kTooFewPairs;
    r.message = StrCat("WilcoxonSignedRank: n = ", r.n,
                       ": a paired test needs at least 2 pairs");
    return r;
  }
  // "wilcox" zero method: zero differences carry no sign and are discarded.
  std::vector<double> d;
  for (double x : d_all)
    if (x != 0) d.push_back(x);
  r.n_zero = r.n - static_cast<int>(d.size());
  r.n_used = static_cast<int>(d.size());
  if (d.empty()) {
    r.status = StatStatus::kAllDifferencesZero;
    r.message = StrCat("WilcoxonSignedRank: all ", r.n,
                       " differences are zero (the two samples are identical): no ranks, "
                       "no test");
    return r;
  }

  std::vector<double> abs_d(d.size());
  for (size_t i = 0; i < d.size(); ++i) abs_d[i] = std::fabs(d[i]);
  std::vector<int> tie_sizes;
  const std::vector<double> ranks = AverageRanks(abs_d, &tie_sizes);
  r.has_ties = !tie_sizes.empty();
  double r_plus = 0, r_minus = 0;
  for (size_t i = 0; i < d.size(); ++i) (d[i] > 0 ? r_plus : r_minus) += ranks[i];
  r.r_plus = r_plus;
  r.r_minus = r_minus;
  const double stat =
      options.alternative == Alternative::kTwoSided ? std::min(r_plus, r_minus) : r_plus;
  r.statistic = stat;

  if (ExactWilcoxon(options, &r)) {
    r.method_used = WilcoxonMethod::kExact;
    r.continuity_correction = false;
    r.tie_correction = false;
    r.p_value = WilcoxonExactP(r.n_used, r_plus, options.alternative);
    return r;
  }
  WilcoxonNormalApproximation(stat, tie_sizes, options, &r);
  return r;
}

// ---------------------------------------------------------------------------

EffectSizeResult CohensDz(const std::vector<double>& a, const std::vector<double>& b) {
  const Moments m = ComputeMoments(PairedDifferences(a, b, "CohensDz"));
  EffectSizeResult r;
  r.n = m.n;
  r.status = SpreadStatus(m, "CohensDz", &r.message);
  if (r.ok()) r.cohens_dz = m.mean / m.sd;
  return r;
}

// ---------------------------------------------------------------------------

void BootstrapOptions::Check() const {
  if (resamples < 100)
    HB_THROW("BootstrapOptions::resamples = ", resamples,
             ". Violated constraint: resamples >= 100");
  CheckLevel(confidence_level, "BootstrapOptions::confidence_level");
}

BootstrapResult BootstrapIntervalFromReplicates(const std::vector<double>& differences,
                                                std::vector<double> replicates,
                                                double confidence_level,
                                                BootstrapMethod method) {
  CheckLevel(confidence_level, "BootstrapIntervalFromReplicates: confidence_level");
  if (differences.empty() || replicates.empty())
    HB_THROW("BootstrapIntervalFromReplicates: got ", differences.size(),
             " differences and ", replicates.size(), " replicates; both must be non-empty");
  BootstrapResult r;
  r.n = static_cast<int>(differences.size());
  r.resamples = static_cast<int>(replicates.size());
  r.method = method;
  r.confidence_level = confidence_level;
  const Moments m = ComputeMoments(differences);
  r.mean_difference = m.mean;
  std::sort(replicates.begin(), replicates.end());
  const double alpha = (1 - confidence_level) / 2;
  double q_lo = alpha, q_hi = 1 - alpha;
  if (method == BootstrapMethod::kBca) {
    // Bias correction: where the estimate sits among the replicates, counting
    // ties as half (scipy's _percentile_of_score).
    const double below = static_cast<double>(
        std::lower_bound(replicates.begin(), replicates.end(), m.mean) - replicates.begin());
    const double at_or_below = static_cast<double>(
        std::upper_bound(replicates.begin(), replicates.end(), m.mean) - replicates.begin());
    const double frac = (below + at_or_below) / (2.0 * replicates.size());
    // Acceleration from the jackknife means theta_i = (sum - d_i) / (n - 1).
    const double n = r.n;
    double num = 0, den = 0;
    if (r.n >= 2) {
      const double sum = std::accumulate(differences.begin(), differences.end(), 0.0);
      std::vector<double> theta(differences.size());
      for (size_t i = 0; i < differences.size(); ++i)
        theta[i] = (sum - differences[i]) / (n - 1);
      const double theta_dot = std::accumulate(theta.begin(), theta.end(), 0.0) / n;
      for (double th : theta) {
        const double u = (n - 1) * (theta_dot - th);
        num += u * u * u;
        den += u * u;
      }
      num /= n * n * n;
      den /= n * n;
    }
    if (frac <= 0 || frac >= 1 || !(den > 0)) {
      r.status = StatStatus::kDegenerate;
      r.message = StrCat("BCa interval undefined: ",
                         !(den > 0) ? "the jackknife means do not vary"
                                    : "all bootstrap replicates lie on one side of the estimate",
                         " (n = ", r.n, ")");
      return r;
    }
    const double z0 = NormalQuantile(frac);
    const double a = num / (6 * std::pow(den, 1.5));
    const double z_alpha = NormalQuantile(alpha);
    const double num1 = z0 + z_alpha;
    const double num2 = z0 - z_alpha;
    q_lo = NormalCdf(z0 + num1 / (1 - a * num1));
    q_hi = NormalCdf(z0 + num2 / (1 - a * num2));
    r.bias_z0 = z0;
    r.acceleration = a;
  }
  r.ci = Interval{LinearQuantile(replicates, q_lo), LinearQuantile(replicates, q_hi)};
  return r;
}

BootstrapResult BootstrapMeanDifference(const std::vector<double>& a,
                                        const std::vector<double>& b,
                                        const BootstrapOptions& options) {
  options.Check();
  const std::vector<double> d = PairedDifferences(a, b, "BootstrapMeanDifference");
  const Moments m = ComputeMoments(d);
  BootstrapResult r;
  r.n = m.n;
  r.resamples = options.resamples;
  r.seed = options.seed;
  r.method = options.method;
  r.confidence_level = options.confidence_level;
  if (m.n >= 1) r.mean_difference = m.mean;
  r.status = SpreadStatus(m, "BootstrapMeanDifference", &r.message);
  if (!r.ok()) return r;

  // Resample pair indices; each replicate sums its draws in draw order, so
  // the result depends only on the seed and the data.
  Rng rng(options.seed);
  const uint64_t n = d.size();
  std::vector<double> replicates(options.resamples);
  for (double& rep : replicates) {
    double sum = 0;
    for (uint64_t i = 0; i < n; ++i) sum += d[rng.UniformInt(n)];
    rep = sum / static_cast<double>(n);
  }
  BootstrapResult interval = BootstrapIntervalFromReplicates(
      d, std::move(replicates), options.confidence_level, options.method);
  interval.seed = options.seed;
  if (!interval.ok()) interval.message = "BootstrapMeanDifference: " + interval.message;
  return interval;
}

// ---------------------------------------------------------------------------

namespace {

void CheckPValues(const std::vector<double>& p, std::string_view what) {
  for (size_t i = 0; i < p.size(); ++i)
    if (!(p[i] >= 0 && p[i] <= 1))
      HB_THROW(what, ": p_values[", i, "] = ", p[i],
               " is not a p-value in [0, 1] (a comparison without a p-value must be "
               "reported separately, not put in the family)");
}

}  // namespace

std::vector<double> HolmAdjust(const std::vector<double>& p_values) {
  CheckPValues(p_values, "HolmAdjust");
  const size_t m = p_values.size();
  std::vector<size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t i, size_t j) { return p_values[i] < p_values[j]; });
  std::vector<double> adjusted(m);
  double running_max = 0;
  for (size_t k = 0; k < m; ++k) {
    const double scaled = std::min(1.0, static_cast<double>(m - k) * p_values[order[k]]);
    running_max = std::max(running_max, scaled);
    adjusted[order[k]] = running_max;
  }
  return adjusted;
}

std::vector<double> BonferroniAdjust(const std::vector<double>& p_values) {
  CheckPValues(p_values, "BonferroniAdjust");
  std::vector<double> adjusted(p_values.size());
  for (size_t i = 0; i < p_values.size(); ++i)
    adjusted[i] = std::min(1.0, static_cast<double>(p_values.size()) * p_values[i]);
  return adjusted;
}

// ---------------------------------------------------------------------------

std::string PairedSamples::Describe() const {
  if (complete()) return StrCat("paired on all ", labels.size(), " trials");
  const size_t n_a = labels.size() + dropped_from_a.size();
  const size_t n_b = labels.size() + dropped_from_b.size();
  std::string out = StrCat("paired on the intersection: ", labels.size(), " trials");
  if (!dropped_from_a.empty())
    out += StrCat("; dropped from ", name_a, " (", dropped_from_a.size(), " of ", n_a,
                  "): ", Join(dropped_from_a, ", "));
  if (!dropped_from_b.empty())
    out += StrCat("; dropped from ", name_b, " (", dropped_from_b.size(), " of ", n_b,
                  "): ", Join(dropped_from_b, ", "));
  return out;
}

PairedSamples PairByLabel(const std::vector<LabelledValue>& a,
                          const std::vector<LabelledValue>& b, std::string_view name_a,
                          std::string_view name_b) {
  // Index one sample, rejecting duplicates and non-finite values by name.
  auto index = [](const std::vector<LabelledValue>& s, std::string_view name) {
    std::unordered_map<std::string, double> by_label;
    for (size_t i = 0; i < s.size(); ++i) {
      if (!std::isfinite(s[i].value))
        HB_THROW("PairByLabel: ", name, " trial '", s[i].label, "' (index ", i,
                 ") has value ", s[i].value,
                 ", which is not finite; report a failed trial as failed, not as NaN");
      if (!by_label.emplace(s[i].label, s[i].value).second)
        HB_THROW("PairByLabel: ", name, " has trial '", s[i].label,
                 "' twice (index ", i, "); trial ids must be unique within a sample");
    }
    return by_label;
  };
  const auto in_a = index(a, name_a);
  const auto in_b = index(b, name_b);
  PairedSamples out;
  out.name_a = std::string(name_a);
  out.name_b = std::string(name_b);
  for (const LabelledValue& x : a) {
    const auto it = in_b.find(x.label);
    if (it == in_b.end()) {
      out.dropped_from_a.push_back(x.label);
    } else {
      out.labels.push_back(x.label);
      out.a.push_back(x.value);
      out.b.push_back(it->second);
    }
  }
  for (const LabelledValue& y : b)
    if (!in_a.count(y.label)) out.dropped_from_b.push_back(y.label);
  return out;
}

// ---------------------------------------------------------------------------

PairedComparison ComparePaired(const PairedSamples& pairs,
                               const PairedComparisonOptions& options) {
  PairedComparison out;
  out.pairs = pairs;
  out.pairing = pairs.Describe();
  out.t_test = PairedTTest(pairs.a, pairs.b, options.t_test);
  out.wilcoxon = WilcoxonSignedRank(pairs.a, pairs.b, options.wilcoxon);
  out.bootstrap = BootstrapMeanDifference(pairs.a, pairs.b, options.bootstrap);
  return out;
}

}  // namespace hb
