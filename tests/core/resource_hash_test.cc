// ResourceHashHex (core/resource_hash.h): the contents of the files a
// detector reads, and nothing else, decide the hash.

#include "core/resource_hash.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;

TEST(ResourceHash, FollowsFileContentsOnly) {
  testing::TempDir dir;
  testing::WriteFile(dir.File("weights.onnx"), "abc");
  const std::string a = ResourceHashHex({dir.File("weights.onnx")});
  EXPECT_EQ(a.size(), 16u);
  // The same bytes written again (a new modification time).
  testing::WriteFile(dir.File("weights.onnx"), "abc");
  EXPECT_EQ(ResourceHashHex({dir.File("weights.onnx")}), a);
  // The same bytes under another path (the path is not hashed).
  testing::WriteFile(dir.File("copy.onnx"), "abc");
  EXPECT_EQ(ResourceHashHex({dir.File("copy.onnx")}), a);
  // One byte more, one byte changed.
  testing::WriteFile(dir.File("weights.onnx"), "abcd");
  EXPECT_NE(ResourceHashHex({dir.File("weights.onnx")}), a);
  testing::WriteFile(dir.File("weights.onnx"), "abd");
  EXPECT_NE(ResourceHashHex({dir.File("weights.onnx")}), a);
}

TEST(ResourceHash, DirectoriesHashTheirFilesByNameAndMissingPathsDiffer) {
  testing::TempDir dir;
  fs::create_directories(dir.File("json/sub"));
  testing::WriteFile(dir.File("json/f0.json"), "[1]");
  testing::WriteFile(dir.File("json/f1.json"), "[2]");
  const std::string a = ResourceHashHex({dir.File("json")});
  // A file in a subdirectory is not read by precomputed: not hashed.
  testing::WriteFile(dir.File("json/sub/x.json"), "[3]");
  EXPECT_EQ(ResourceHashHex({dir.File("json")}), a);
  // Renaming a file (frame ids come from names) or editing one changes it.
  fs::rename(dir.File("json/f1.json"), dir.File("json/f2.json"));
  EXPECT_NE(ResourceHashHex({dir.File("json")}), a);
  fs::rename(dir.File("json/f2.json"), dir.File("json/f1.json"));
  EXPECT_EQ(ResourceHashHex({dir.File("json")}), a);
  testing::WriteFile(dir.File("json/f1.json"), "[4]");
  EXPECT_NE(ResourceHashHex({dir.File("json")}), a);
  // Missing, empty file and no paths are three different hashes; the order
  // and the number of paths count.
  testing::WriteFile(dir.File("empty"), "");
  const std::string missing = ResourceHashHex({dir.File("absent")});
  EXPECT_NE(missing, ResourceHashHex({dir.File("empty")}));
  EXPECT_NE(missing, ResourceHashHex({}));
  testing::WriteFile(dir.File("x"), "x");
  testing::WriteFile(dir.File("y"), "y");
  EXPECT_NE(ResourceHashHex({dir.File("x"), dir.File("y")}),
            ResourceHashHex({dir.File("y"), dir.File("x")}));
}

TEST(ResourceHash, TheCacheReadsEachPathOnceAndGivesTheSameHash) {
  testing::TempDir dir;
  testing::WriteFile(dir.File("model.onnx"), "weights");
  testing::WriteFile(dir.File("boxes1.csv"), "1");
  testing::WriteFile(dir.File("boxes2.csv"), "2");
  ResourceHashCache cache;
  const std::string t1 = ResourceHashHex({dir.File("model.onnx"), dir.File("boxes1.csv")}, &cache);
  EXPECT_EQ(t1, ResourceHashHex({dir.File("model.onnx"), dir.File("boxes1.csv")}));
  EXPECT_EQ(cache.size(), 2u);
  const std::string t2 = ResourceHashHex({dir.File("model.onnx"), dir.File("boxes2.csv")}, &cache);
  EXPECT_EQ(t2, ResourceHashHex({dir.File("model.onnx"), dir.File("boxes2.csv")}));
  EXPECT_EQ(cache.size(), 3u);
  // The cached value is used (the file is not read again).
  testing::WriteFile(dir.File("model.onnx"), "other weights");
  EXPECT_EQ(ResourceHashHex({dir.File("model.onnx"), dir.File("boxes1.csv")}, &cache), t1);
  EXPECT_NE(ResourceHashHex({dir.File("model.onnx"), dir.File("boxes1.csv")}), t1);
}

}  // namespace
}  // namespace hb
