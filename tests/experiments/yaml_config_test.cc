#include "experiments/yaml_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/options.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

TEST(YamlConfig, KeepsStructureAndLines) {
  const ConfigNode root = ParseYamlString(
      "name: demo\n"
      "seed: 7\n"
      "methods:\n"
      "  - {name: a, plugin: dlt}\n"
      "  - name: b\n"
      "    plugin: robust_triangulation\n"
      "    sigma_m: 0.02\n",
      "exp.yaml");
  ASSERT_TRUE(root.IsMap());
  EXPECT_EQ(root.Find("name")->scalar(), "demo");
  EXPECT_EQ(root.FindEntry("seed")->key_mark.line, 2);
  const ConfigNode& methods = *root.Find("methods");
  ASSERT_TRUE(methods.IsSequence());
  ASSERT_EQ(methods.items().size(), 2u);
  EXPECT_EQ(methods.items()[1].FindEntry("sigma_m")->key_mark.line, 7);
  EXPECT_EQ(methods.items()[1].Find("sigma_m")->Where(), "exp.yaml:7");
  EXPECT_EQ(ParseDouble(*methods.items()[1].Find("sigma_m"), "sigma_m"), 0.02);
}

TEST(YamlConfig, SyntaxErrorsNameFileAndLine) {
  try {
    ParseYamlString("a: 1\nb: [1, 2\nc: 3\n", "bad.yaml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.yaml:"));
    EXPECT_THAT(e.what(), HasSubstr("YAML syntax error"));
  }
}

TEST(YamlConfig, DuplicateKeysAreErrors) {
  try {
    ParseYamlString("a: 1\nb: 2\na: 3\n", "dup.yaml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("dup.yaml:3: duplicate key 'a'"));
  }
}

TEST(YamlConfig, MissingFileIsAnError) {
  try {
    LoadYamlFile("/nonexistent/exp.yaml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/exp.yaml: no such file"));
  }
}

TEST(YamlConfig, LoadsFilesAndDumpsBackToEquivalentYaml) {
  testing::TempDir dir;
  const std::string path = dir.File("e.yaml");
  testing::WriteFile(path, "x: 1.5\nlist: [a, b]\nnested:\n  k: v\n  seq:\n    - {p: 1}\n");
  const ConfigNode root = LoadYamlFile(path);
  EXPECT_EQ(root.Find("x")->Where(), path + ":1");
  const ConfigNode again = ParseYamlString(root.ToYaml(), "dump");
  EXPECT_EQ(again.ToYaml(), root.ToYaml());
  EXPECT_EQ(again.Find("nested")->Find("seq")->items()[0].Find("p")->scalar(), "1");
}

}  // namespace
}  // namespace hb
