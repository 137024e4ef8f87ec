// The include matrix of docs/architecture.md s.1: detectors/, methods/, synthetic/ and
// results/ include only core/ (and third-party headers), never each other;
// core/ includes only core/; experiments/ may include everything. yaml-cpp
// lives in experiments/, HDF5 in results/ (and detectors/), toml++ and CLI11
// in one file each. This test reads every source file and fails on a
// forbidden include, naming the file and line.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "tests/testing.h"

namespace fs = std::filesystem;

namespace {

struct Include {
  std::string file;
  int line;
  std::string target;
};

std::vector<Include> IncludesUnder(const std::string& folder) {
  std::vector<Include> out;
  const fs::path root = fs::path(hb::testing::SourcePath(folder));
  if (!fs::exists(root)) return out;
  const std::regex re(R"(^\s*#\s*include\s*[<"]([^>"]+)[>"])");
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".h" && ext != ".cc") continue;
    std::ifstream in(entry.path());
    std::string text;
    int n = 0;
    while (std::getline(in, text)) {
      ++n;
      std::smatch m;
      if (std::regex_search(text, m, re))
        out.push_back({fs::relative(entry.path(), hb::testing::SourcePath("")).string(), n, m[1]});
    }
  }
  return out;
}

const std::vector<std::string> kProjectFolders = {"core/", "detectors/", "methods/",
                                                  "synthetic/", "experiments/", "results/",
                                                  "tests/"};

std::string ProjectFolderOf(const std::string& include) {
  for (const std::string& f : kProjectFolders)
    if (include.rfind(f, 0) == 0) return f.substr(0, f.size() - 1);
  return "";
}

TEST(IncludeMatrix, FoldersIncludeOnlyWhatTheyMay) {
  const std::map<std::string, std::set<std::string>> allowed = {
      {"core", {"core"}},
      {"detectors", {"core", "detectors"}},
      {"methods", {"core", "methods"}},
      {"synthetic", {"core", "synthetic"}},
      {"results", {"core", "results"}},
      {"experiments",
       {"core", "detectors", "methods", "synthetic", "results", "experiments"}},
  };
  int checked = 0;
  for (const auto& [folder, ok] : allowed) {
    for (const Include& inc : IncludesUnder(folder)) {
      ++checked;
      const std::string target = ProjectFolderOf(inc.target);
      if (target.empty()) continue;  // system or third-party header
      EXPECT_TRUE(ok.count(target)) << inc.file << ":" << inc.line << " includes \""
                                    << inc.target << "\": " << folder << "/ may include only "
                                    << "its own folder and lower layers (docs/architecture.md s.1)";
    }
  }
  EXPECT_GT(checked, 10) << "found almost no includes: is hb::testing::SourcePath right?";
}

TEST(IncludeMatrix, ThirdPartyLibrariesStayInTheirFolders) {
  // header prefix -> folders allowed to include it
  const std::vector<std::pair<std::string, std::set<std::string>>> rules = {
      {"yaml-cpp/", {"experiments"}},
      {"H5Cpp.h", {"results", "detectors"}},
      {"hdf5.h", {"results", "detectors"}},
      {"core/hdf5_io.h", {"results", "detectors"}},  // it includes <hdf5.h>
      {"CLI/", {"experiments"}},
  };
  // The shared HDF5 toolkit is the one place in core/ that includes <hdf5.h>.
  const std::set<std::string> hdf5_toolkit = {"core/hdf5_io.h", "core/hdf5_io.cc"};
  for (const std::string folder :
       {"core", "detectors", "methods", "synthetic", "results", "experiments"}) {
    for (const Include& inc : IncludesUnder(folder)) {
      for (const auto& [prefix, folders] : rules) {
        if (inc.target.rfind(prefix, 0) != 0) continue;
        if ((prefix == "hdf5.h" || prefix == "core/hdf5_io.h") && hdf5_toolkit.count(inc.file))
          continue;
        EXPECT_TRUE(folders.count(folder))
            << inc.file << ":" << inc.line << " includes <" << inc.target << ">, which only "
            << "these folders may include: " << *folders.begin();
      }
    }
  }
}

TEST(IncludeMatrix, SlowHeadersAreCompiledOnce) {
  // CLI11 and toml++ are slow to compile: one .cc file each (docs/dependencies.md).
  for (const std::string header : {"CLI/", "toml++/"}) {
    std::set<std::string> files;
    for (const std::string folder : {"core", "detectors", "methods", "synthetic", "results",
                                     "experiments"})
      for (const Include& inc : IncludesUnder(folder))
        if (inc.target.rfind(header, 0) == 0) files.insert(inc.file);
    EXPECT_LE(files.size(), 1u) << header << " is included by " << files.size() << " files";
    for (const std::string& f : files) EXPECT_EQ(f.substr(f.size() - 3), ".cc") << f;
  }
}

TEST(IncludeMatrix, MethodsNeverSeeGroundTruth) {
  // GroundTruth is declared in core/data.h, which methods need; what they
  // must not do is name it.
  const std::regex re(R"(\bGroundTruth\b|\bground_truth\b)");
  const fs::path root = fs::path(hb::testing::SourcePath("methods"));
  if (!fs::exists(root)) return;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    std::ifstream in(entry.path());
    std::string text;
    int n = 0;
    while (std::getline(in, text)) {
      ++n;
      EXPECT_FALSE(std::regex_search(text, re))
          << fs::relative(entry.path(), hb::testing::SourcePath("")).string() << ":" << n
          << " mentions ground truth; methods must never see it (docs/architecture.md s.1)";
    }
  }
}

}  // namespace
