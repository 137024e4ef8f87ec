// The repository explains itself: every Markdown file that a comment, a doc
// or a build file names exists in the repository (relative to the root, or
// to the naming file's folder for Markdown links).

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;

bool Scanned(const fs::path& p) {
  const std::string ext = p.extension().string();
  return ext == ".cc" || ext == ".h" || ext == ".md" || ext == ".cmake" || ext == ".txt" ||
         ext == ".yaml" || ext == ".py" || p.filename() == "install-deps" ||
         p.filename() == "slurm-cluster" || p.filename() == "run";
}

TEST(DocReferences, EveryNamedMarkdownFileExists) {
  const fs::path root = testing::SourcePath("");
  std::vector<fs::path> files = {root / "README.md", root / "CMakeLists.txt"};
  for (const char* dir : {"core", "detectors", "methods", "synthetic", "results", "experiments",
                          "models", "tests", "docs", "cmake", ".ci"}) {
    if (!fs::is_directory(root / dir)) continue;
    for (const auto& e : fs::recursive_directory_iterator(root / dir))
      if (e.is_regular_file() && Scanned(e.path())) files.push_back(e.path());
  }
  // What counts as naming a document: a path into a repository folder
  // ("docs/metrics.md", "results/published/quickstart/README.md"), a bare
  // capitalised name ("README.md"), or a Markdown link target. Names of files
  // that handbench writes (table2.md, DIR/README.md) are none of these.
  const std::regex in_repo(
      R"((?:^|[^A-Za-z0-9_/.-])((?:docs|results|experiments|tests|models|core|methods|synthetic|detectors|cmake)/[A-Za-z0-9_./-]*\.md)\b)");
  const std::regex capitalised(R"((?:^|[^A-Za-z0-9_/.-])([A-Z][A-Z_]+\.md)\b)");
  const std::regex link(R"(\]\(([^)#\s]+\.md)[)#])");
  int checked = 0;
  for (const fs::path& file : files) {
    std::ifstream in(file);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      for (const std::regex* re : {&in_repo, &capitalised, &link}) {
        for (std::sregex_iterator it(line.begin(), line.end(), *re), end; it != end; ++it) {
          const std::string ref = (*it)[1].str();
          if (ref.find("://") != std::string::npos) continue;
          ++checked;
          const bool found = fs::exists(root / ref) || fs::exists(file.parent_path() / ref);
          EXPECT_TRUE(found) << fs::relative(file, root).string() << ":" << n << " names " << ref
                             << ", which is not in the repository";
        }
      }
    }
  }
  EXPECT_GT(checked, 100);  // the scan found the references it is meant to check
}

}  // namespace
}  // namespace hb
