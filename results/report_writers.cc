#include "results/report.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "results/report_internal.h"

namespace hb {

namespace report_internal {

std::string RowLabel(const Table2Row& row) {
  return row.sweep_label.empty() ? row.label : row.label + " (" + row.sweep_label + ")";
}

}  // namespace report_internal

using report_internal::RowLabel;

// ---------------------------------------------------------------------------
// Formatting

std::string IdentifierKey(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (std::isalnum(static_cast<unsigned char>(ch))) out += ch;
    else if (!out.empty() && out.back() != '_') out += '_';
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out;
}

std::string FormatFixed(double value, int decimals) {
  if (!std::isfinite(value)) return std::isnan(value) ? "nan" : (value > 0 ? "inf" : "-inf");
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  std::string s = buf;
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string FormatPValue(double p) {
  char buf[64];
  if (p >= 0.0001) {
    std::snprintf(buf, sizeof buf, "%.4f", p);
  } else {
    std::snprintf(buf, sizeof buf, "%.1e", p);
  }
  return buf;
}

namespace {

enum class Style { kMarkdown, kLatex };

std::string Signed(const std::string& s) { return s[0] == '-' || s == FormatFixed(0, 3) ? s : "+" + s; }

std::string Dash(Style st) { return st == Style::kLatex ? "--" : "–"; }

std::string ValueCell(const MethodSummary& s, Style st) {
  if (!s.mean) return Dash(st);
  std::string out = FormatFixed(*s.mean, 3);
  if (s.sd) out += (st == Style::kLatex ? " $\\pm$ " : " ± ") + FormatFixed(*s.sd, 3);
  return out;
}

std::string DeltaCell(const MetricCell& c, const Table2Metric& m, Style st) {
  if (m.kind == "fraction") {
    if (!c.delta_percent) return Dash(st);
    std::string s = FormatFixed(*c.delta_percent, 1);
    s = (s[0] == '-' || s == "0.0") ? s : "+" + s;
    return s + (st == Style::kLatex ? "\\%" : "%");
  }
  if (!c.delta) return Dash(st);
  return Signed(FormatFixed(*c.delta, 3));
}

std::string StatusText(StatStatus s, int n) {
  switch (s) {
    case StatStatus::kTooFewPairs: return StrCat("n/a (n=", n, ")");
    case StatStatus::kZeroVariance: return "n/a (sd=0)";
    case StatStatus::kAllDifferencesZero: return "n/a (identical)";
    case StatStatus::kDegenerate: return "n/a (degenerate)";
    case StatStatus::kOk: break;
  }
  return "";
}

struct TestColumn {
  std::string test;
  std::string header;
};

std::vector<TestColumn> TestColumns(const Table2& t) {
  std::vector<TestColumn> cols;
  const bool holm = t.correction == "holm";
  for (const std::string& test : t.tests) {
    if (test == "paired_t") cols.push_back({test, "p (paired t)"});
    if (test == "paired_t" && holm) cols.push_back({"paired_t_holm", "p Holm (paired t)"});
    if (test == "wilcoxon") cols.push_back({test, "p (Wilcoxon)"});
    if (test == "wilcoxon" && holm) cols.push_back({"wilcoxon_holm", "p Holm (Wilcoxon)"});
    if (test == "bootstrap") cols.push_back({test, "95% CI of Δ (bootstrap)"});
  }
  return cols;
}

std::string TestCell(const MetricCell& c, const std::string& test, Style st) {
  if (test == "paired_t" && c.t_test) {
    if (c.t_test->ok() && c.t_test->p_value) return FormatPValue(*c.t_test->p_value);
    return StatusText(c.t_test->status, c.t_test->n);
  }
  if (test == "wilcoxon" && c.wilcoxon) {
    if (c.wilcoxon->ok() && c.wilcoxon->p_value) return FormatPValue(*c.wilcoxon->p_value);
    return StatusText(c.wilcoxon->status, c.wilcoxon->n);
  }
  if (test == "paired_t_holm" && c.t_test) {
    if (c.t_test_p_holm) return FormatPValue(*c.t_test_p_holm);
    return StatusText(c.t_test->status, c.t_test->n);
  }
  if (test == "wilcoxon_holm" && c.wilcoxon) {
    if (c.wilcoxon_p_holm) return FormatPValue(*c.wilcoxon_p_holm);
    return StatusText(c.wilcoxon->status, c.wilcoxon->n);
  }
  if (test == "bootstrap" && c.bootstrap) {
    if (c.bootstrap->ok() && c.bootstrap->ci) {
      return "[" + FormatFixed(c.bootstrap->ci->lower, 3) + ", " + FormatFixed(c.bootstrap->ci->upper, 3) + "]";
    }
    return StatusText(c.bootstrap->status, c.bootstrap->n);
  }
  return Dash(st);
}

// "0", or "3 (two_stage 1, end_to_end 2)" from the two methods' trial lists.
std::string CountCell(const PairCell& c, const std::vector<std::string>& baseline,
                      const std::vector<std::string>& other) {
  const size_t total = baseline.size() + other.size();
  if (total == 0) return "0";
  return StrCat(total, " (", c.baseline, " ", baseline.size(), ", ", c.other, " ", other.size(),
                ")");
}

std::string FailedCell(const PairCell& c) {
  return CountCell(c, c.failed_baseline, c.failed_other);
}

std::string NotConvergedCell(const PairCell& c) {
  return CountCell(c, c.not_converged_baseline, c.not_converged_other);
}

std::string LatexEscape(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    const char ch = s[i];
    if (ch == '_' || ch == '%' || ch == '&' || ch == '#' || ch == '$' || ch == '{' || ch == '}') {
      out += '\\';
      out += ch;
    } else if (s.compare(i, 2, "±") == 0) {
      out += "$\\pm$";
      i += 1;
    } else if (s.compare(i, 2, "Δ") == 0) {
      out += "$\\Delta$";
      i += 1;
    } else if (s.compare(i, 3, "–") == 0) {
      out += "--";
      i += 2;
    } else if (s.compare(i, 3, "−") == 0) {
      out += "$-$";
      i += 2;
    } else if (ch == '~') {
      out += "\\textasciitilde{}";
    } else if (ch == '^') {
      out += "\\textasciicircum{}";
    } else if (ch == '\\') {
      out += "\\textbackslash{}";
    } else {
      out += ch;
    }
  }
  return out;
}

std::string Caption(const Table2& t) {
  std::string s = t.factor == "method"
                      ? StrCat("Table II: ", Join(t.others, ", "), " against the baseline ", t.baseline, " per detector.")
                      : StrCat("Comparison of ", t.levels_noun, ": ", Join(t.others, ", "), " against the baseline ",
                               t.baseline, " per ", t.row_noun, ".");
  std::vector<std::string> described;
  for (const Table2Metric& m : t.metrics) {
    if (m.name == "pixel_mpjpe_mm") {
      described.push_back("MPJPE: the paper's pixel-derived MPJPE (G.2, median over cameras), mm");
    } else if (!GcThresholdText(m.name).empty()) {
      described.push_back(StrCat("GC: geometric consistency q(", GcThresholdText(m.name), " px, 0.5) (G.1)"));
    } else if (m.name == "true_mpjpe_hand_mm") {
      described.push_back("true MPJPE: 3D error of the 21 hand keypoints against ground truth, mm");
    } else {
      described.push_back(StrCat(m.header, ": task metric ", m.name, " (docs/metrics.md)"));
    }
  }
  s += " " + Join(described, "; ");
  s += StrCat(". Values: mean ± sd over the paired trials; Δ = other − baseline (fractions such as GC: "
              "relative change, %); n = trials where both tasks succeeded; failed = failed tasks; not conv. = succeeded tasks "
              "whose fit stopped without meeting its convergence test (included in the statistics).");
  if (!t.source.empty()) s += " Source: " + t.source + ".";
  return s;
}

}  // namespace

std::string Table2Markdown(const Table2& t) {
  const std::vector<TestColumn> tests = TestColumns(t);
  std::vector<std::string> header = {t.row_header};
  for (const std::string& other : t.others) {
    const std::string pre = t.others.size() > 1 ? other + " vs " + t.baseline + ": " : "";
    for (const Table2Metric& m : t.metrics) {
      header.push_back(pre + m.header + " " + t.baseline);
      header.push_back(pre + m.header + " " + other);
      header.push_back(pre + "Δ " + m.header.substr(0, m.header.find(" (")) +
                       (m.kind == "fraction" ? " (%)" : " (" + m.kind + ")"));
      for (const TestColumn& c : tests) header.push_back(pre + m.header.substr(0, m.header.find(" (")) + " " + c.header);
    }
    header.push_back(pre + "n");
    header.push_back(pre + "failed");
    header.push_back(pre + "not conv.");
  }
  std::ostringstream out;
  out << Caption(t) << "\n\n";
  auto line = [&out](const std::vector<std::string>& cells) {
    out << "|";
    for (const std::string& c : cells) out << " " << c << " |";
    out << "\n";
  };
  line(header);
  std::vector<std::string> sep(header.size(), "---:");
  sep[0] = ":---";
  line(sep);
  for (const Table2Row& row : t.rows) {
    std::vector<std::string> cells = {row.is_average ? std::string("**Average**") : RowLabel(row)};
    for (const PairCell& pc : row.pairs) {
      for (size_t m = 0; m < t.metrics.size(); ++m) {
        const MetricCell& c = pc.metrics[m];
        cells.push_back(ValueCell(c.baseline, Style::kMarkdown));
        cells.push_back(ValueCell(c.other, Style::kMarkdown));
        cells.push_back(DeltaCell(c, t.metrics[m], Style::kMarkdown));
        for (const TestColumn& tc : tests) cells.push_back(TestCell(c, tc.test, Style::kMarkdown));
      }
      cells.push_back(StrCat(pc.n_trials));
      cells.push_back(FailedCell(pc));
      cells.push_back(NotConvergedCell(pc));
    }
    line(cells);
  }
  if (!t.notes.empty()) {
    out << "\nNotes:\n";
    for (const std::string& n : t.notes) out << "- " << n << "\n";
  }
  return out.str();
}

std::string Table2Latex(const Table2& t) {
  const std::vector<TestColumn> tests = TestColumns(t);
  const size_t per_metric = 3 + tests.size();
  const size_t per_pair = per_metric * t.metrics.size() + 3;
  std::ostringstream out;
  out << "% Generated by handbench report; requires \\usepackage{booktabs}.\n";
  out << "\\begin{table*}[t]\n\\centering\n\\small\n";
  out << "\\caption{" << LatexEscape(Caption(t)) << "}\n";
  out << "\\label{tab:" << (t.factor == "method" ? std::string("table2") : "compare_" + IdentifierKey(t.factor)) << "}\n";
  out << "\\begin{tabular}{l";
  for (size_t p = 0; p < t.others.size(); ++p) out << std::string(per_pair, 'r');
  out << "}\n\\toprule\n";
  // Header 1: pairs (when more than one), header 2: metric groups, header 3: columns.
  if (t.others.size() > 1) {
    out << " ";
    for (const std::string& other : t.others) {
      out << " & \\multicolumn{" << per_pair << "}{c}{" << LatexEscape(other + " vs " + t.baseline) << "}";
    }
    out << " \\\\\n";
  }
  out << " ";
  size_t col = 2;
  std::string rules;
  for (size_t p = 0; p < t.others.size(); ++p) {
    for (const Table2Metric& m : t.metrics) {
      const bool lower_better = m.kind != "fraction";
      out << " & \\multicolumn{" << per_metric << "}{c}{" << (lower_better ? "$\\downarrow$ " : "$\\uparrow$ ")
          << LatexEscape(m.header) << "}";
      rules += StrCat("\\cmidrule(lr){", col, "-", col + per_metric - 1, "}");
      col += per_metric;
    }
    out << " & & & ";
    col += 3;
  }
  out << " \\\\\n" << rules << "\n";
  out << LatexEscape(t.row_header);
  for (const std::string& other : t.others) {
    for (const Table2Metric& m : t.metrics) {
      out << " & " << LatexEscape(t.baseline) << " & " << LatexEscape(other) << " & $\\Delta$"
          << (m.kind == "fraction" ? "" : " (" + LatexEscape(m.kind) + ")");
      for (const TestColumn& c : tests) out << " & " << LatexEscape(c.header);
    }
    out << " & $n$ & failed & not conv.";
  }
  out << " \\\\\n\\midrule\n";
  for (const Table2Row& row : t.rows) {
    if (row.is_average) out << "\\midrule\n";
    out << LatexEscape(RowLabel(row));
    for (const PairCell& pc : row.pairs) {
      for (size_t m = 0; m < t.metrics.size(); ++m) {
        const MetricCell& c = pc.metrics[m];
        out << " & " << ValueCell(c.baseline, Style::kLatex) << " & " << ValueCell(c.other, Style::kLatex)
            << " & " << DeltaCell(c, t.metrics[m], Style::kLatex);
        for (const TestColumn& tc : tests) out << " & " << LatexEscape(TestCell(c, tc.test, Style::kLatex));
      }
      out << " & " << pc.n_trials << " & " << LatexEscape(FailedCell(pc)) << " & "
          << LatexEscape(NotConvergedCell(pc));
    }
    out << " \\\\\n";
  }
  out << "\\bottomrule\n\\end{tabular}\n";
  if (!t.notes.empty()) {
    out << "\\par\\smallskip\\footnotesize\n\\begin{itemize}\n";
    for (const std::string& n : t.notes) out << "\\item " << LatexEscape(n) << "\n";
    out << "\\end{itemize}\n";
  }
  out << "\\end{table*}\n";
  return out.str();
}

namespace {

std::string CsvNumber(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", *v);
  return buf;
}

}  // namespace

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string Table2Csv(const Table2& t) {
  std::vector<std::string> header = {
      IdentifierKey(t.row_noun),   "sweep",           "baseline",     "other",
      "n_trials",           "failed_baseline", "failed_other", "not_converged_baseline",
      "not_converged_other"};
  for (const Table2Metric& m : t.metrics) {
    for (const char* f : {"baseline_n", "baseline_mean", "baseline_sd", "other_n", "other_mean",
                          "other_sd", "n_pairs", "delta", "delta_percent"}) {
      header.push_back(m.name + "_" + f);
    }
    for (const std::string& test : t.tests) {
      if (test == "bootstrap") {
        header.push_back(m.name + "_bootstrap_ci_lower");
        header.push_back(m.name + "_bootstrap_ci_upper");
      } else {
        header.push_back(m.name + "_p_" + test);
        if (t.correction == "holm") header.push_back(m.name + "_p_" + test + "_holm");
      }
    }
  }
  std::ostringstream out;
  out << Join(header, ",") << "\n";
  for (const Table2Row& row : t.rows) {
    for (const PairCell& pc : row.pairs) {
      std::vector<std::string> cells = {CsvField(row.label),
                                        CsvField(row.sweep_label),
                                        CsvField(pc.baseline),
                                        CsvField(pc.other),
                                        StrCat(pc.n_trials),
                                        StrCat(pc.failed_baseline.size()),
                                        StrCat(pc.failed_other.size()),
                                        StrCat(pc.not_converged_baseline.size()),
                                        StrCat(pc.not_converged_other.size())};
      for (const MetricCell& c : pc.metrics) {
        cells.push_back(StrCat(c.baseline.n));
        cells.push_back(CsvNumber(c.baseline.mean));
        cells.push_back(CsvNumber(c.baseline.sd));
        cells.push_back(StrCat(c.other.n));
        cells.push_back(CsvNumber(c.other.mean));
        cells.push_back(CsvNumber(c.other.sd));
        cells.push_back(StrCat(c.pairs.labels.size()));
        cells.push_back(CsvNumber(c.delta));
        cells.push_back(CsvNumber(c.delta_percent));
        for (const std::string& test : t.tests) {
          const bool holm = t.correction == "holm";
          if (test == "paired_t") cells.push_back(CsvNumber(c.t_test ? c.t_test->p_value : std::nullopt));
          if (test == "paired_t" && holm) cells.push_back(CsvNumber(c.t_test_p_holm));
          if (test == "wilcoxon") cells.push_back(CsvNumber(c.wilcoxon ? c.wilcoxon->p_value : std::nullopt));
          if (test == "wilcoxon" && holm) cells.push_back(CsvNumber(c.wilcoxon_p_holm));
          if (test == "bootstrap") {
            const bool ok = c.bootstrap && c.bootstrap->ci;
            cells.push_back(CsvNumber(ok ? std::optional<double>(c.bootstrap->ci->lower) : std::nullopt));
            cells.push_back(CsvNumber(ok ? std::optional<double>(c.bootstrap->ci->upper) : std::nullopt));
          }
        }
      }
      out << Join(cells, ",") << "\n";
    }
  }
  return out.str();
}

}  // namespace hb
