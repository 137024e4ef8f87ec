#include "core/options.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/registry.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

struct DemoOptions {
  double sigma_m = 0.02;          // metres
  int min_cameras = 2;
  bool smooth = true;
  std::string mode = "fast";
  uint64_t seed = 7;
  std::vector<double> thresholds_px = {5, 10};
  void Check() const { Fields().Check(*this); }
  static const OptionFields<DemoOptions>& Fields() {
    static const auto* f = &(*new OptionFields<DemoOptions>("DemoOptions"))
                                .Add("sigma_m", &DemoOptions::sigma_m, "m", "spread",
                                     Rule::Positive())
                                .Add("min_cameras", &DemoOptions::min_cameras, "",
                                     "minimum views", Rule::AtLeast(2))
                                .Add("smooth", &DemoOptions::smooth, "", "smooth or not")
                                .Add("mode", &DemoOptions::mode, "", "speed",
                                     Rule::OneOf({"fast", "exact"}))
                                .Add("seed", &DemoOptions::seed, "", "random seed")
                                .Add("thresholds_px", &DemoOptions::thresholds_px, "px",
                                     "thresholds", Rule::NonNegative());
    return *f;
  }
};

ConfigNode Map(std::vector<std::pair<std::string, std::string>> kv, int first_line = 1) {
  ConfigNode m = ConfigNode::Map(SourceMark{"exp.yaml", first_line, 1});
  int line = first_line;
  for (auto& [k, v] : kv) {
    const SourceMark mark{"exp.yaml", line++, 3};
    m.Set(k, ConfigNode::Scalar(v, mark), mark);
  }
  return m;
}

TEST(OptionFields, AppliesValuesOfEveryType) {
  DemoOptions o;
  ConfigNode node = Map({{"sigma_m", "0.05"}, {"min_cameras", "3"}, {"smooth", "false"},
                         {"mode", "exact"}, {"seed", "18446744073709551615"}});
  ConfigNode seq = ConfigNode::Sequence();
  seq.Append(ConfigNode::Scalar("1"));
  seq.Append(ConfigNode::Scalar("2.5"));
  node.Set("thresholds_px", seq);
  DemoOptions::Fields().Apply(node, &o);
  EXPECT_EQ(o.sigma_m, 0.05);
  EXPECT_EQ(o.min_cameras, 3);
  EXPECT_FALSE(o.smooth);
  EXPECT_EQ(o.mode, "exact");
  EXPECT_EQ(o.seed, 18446744073709551615ull);
  EXPECT_EQ(o.thresholds_px, (std::vector<double>{1, 2.5}));
  EXPECT_NO_THROW(o.Check());
}

TEST(OptionFields, UnknownKeyNamesFileLineAndSuggests) {
  DemoOptions o;
  try {
    DemoOptions::Fields().Apply(Map({{"sigma_m", "1"}, {"sigmaa_m", "0.1"}}, 10), &o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("exp.yaml:11"));
    EXPECT_THAT(e.what(), HasSubstr("unknown key 'sigmaa_m'"));
    EXPECT_THAT(e.what(), HasSubstr("Did you mean 'sigma_m'?"));
    EXPECT_THAT(e.what(), HasSubstr("min_cameras"));
  }
}

TEST(OptionFields, WrongTypeNamesKeyLineValueAndType) {
  DemoOptions o;
  try {
    DemoOptions::Fields().Apply(Map({{"min_cameras", "two"}}, 4), &o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("exp.yaml:4"));
    EXPECT_THAT(e.what(), HasSubstr("'min_cameras'"));
    EXPECT_THAT(e.what(), HasSubstr("'two'"));
    EXPECT_THAT(e.what(), HasSubstr("int"));
  }
  EXPECT_THROW(DemoOptions::Fields().Apply(Map({{"sigma_m", "0.1x"}}), &o), Error);
  EXPECT_THROW(DemoOptions::Fields().Apply(Map({{"smooth", "maybe"}}), &o), Error);
  EXPECT_THROW(DemoOptions::Fields().Apply(Map({{"seed", "-1"}}), &o), Error);
  EXPECT_THROW(DemoOptions::Fields().Apply(Map({{"sigma_m", ".nan"}}), &o), Error);
  EXPECT_THROW(DemoOptions::Fields().Apply(Map({{"sigma_m", "1e999"}}), &o), Error);
  // Decimal numbers only: strtod alone would read these as 16 and infinity.
  for (const char* text : {"0x10", "inf", "infinity", ".inf"})
    EXPECT_THROW(DemoOptions::Fields().Apply(Map({{"sigma_m", text}}), &o), Error) << text;
  DemoOptions::Fields().Apply(Map({{"sigma_m", "-1.5e-3"}}), &o);
  EXPECT_EQ(o.sigma_m, -1.5e-3);
}

TEST(OptionFields, CheckNamesStructFieldValueAndRule) {
  DemoOptions o;
  o.sigma_m = -1;
  try {
    o.Check();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "DemoOptions::sigma_m = -1. Violated constraint: sigma_m > 0");
  }
  o = DemoOptions();
  o.mode = "slow";
  EXPECT_THROW(o.Check(), Error);
  o = DemoOptions();
  o.min_cameras = 1;
  EXPECT_THROW(o.Check(), Error);
  o = DemoOptions();
  o.thresholds_px = {1, -2};
  EXPECT_THROW(o.Check(), Error);
  o = DemoOptions();
  o.sigma_m = std::nan("");
  EXPECT_THROW(o.Check(), Error);
}

TEST(OptionFields, DumpRoundTripsThroughApply) {
  DemoOptions o;
  o.sigma_m = 0.1;  // not exactly representable: needs the shortest round-trip text
  o.mode = "exact";
  const ConfigNode dump = DemoOptions::Fields().Dump(o);
  DemoOptions back;
  back.sigma_m = 5;
  DemoOptions::Fields().Apply(dump, &back);
  EXPECT_EQ(back.sigma_m, 0.1);
  EXPECT_EQ(back.mode, "exact");
  EXPECT_EQ(back.thresholds_px, o.thresholds_px);
  EXPECT_THAT(dump.ToYaml(), HasSubstr("sigma_m: 0.1\n"));
}

TEST(OptionFields, DescribeGivesDefaultsUnitsAndRules) {
  const std::vector<FieldInfo> info = DemoOptions::Fields().Describe();
  ASSERT_EQ(info.size(), 6u);
  EXPECT_EQ(info[0].name, "sigma_m");
  EXPECT_EQ(info[0].default_value, "0.02");
  EXPECT_EQ(info[0].unit, "m");
  EXPECT_EQ(info[0].rule, "sigma_m > 0");
  EXPECT_EQ(info[3].rule, "mode in {fast, exact}");
  EXPECT_EQ(info[5].type, "list of double");
}

// A struct holding DemoOptions twice (plain names and "fine_" names) and a
// preset that sets both groups.
struct NestedOptions {
  std::string preset = "coarse";
  double weight = 1;
  DemoOptions coarse;
  DemoOptions fine;
  void Check() const { Fields().Check(*this); }
  static const OptionFields<NestedOptions>& Fields() {
    static const auto* f =
        &(*new OptionFields<NestedOptions>("NestedOptions"))
             .Add("preset", &NestedOptions::preset, "", "starting values",
                  Rule::OneOf({"coarse", "exact"}))
             .Add("weight", &NestedOptions::weight, "", "weight", Rule::Positive())
             .AddGroup("", &NestedOptions::coarse, DemoOptions::Fields(), "coarse: ")
             .AddGroup("fine_", &NestedOptions::fine, DemoOptions::Fields(), "fine: ")
             .Preset({"preset"}, [](NestedOptions* o) {
               if (o->preset != "coarse" && o->preset != "exact")
                 HB_THROW("unknown preset '", o->preset, "'");
               o->coarse.mode = o->fine.mode = o->preset == "exact" ? "exact" : "fast";
               o->fine.min_cameras = o->preset == "exact" ? 4 : 2;
             });
    return *f;
  }
};

TEST(OptionFields, GroupsReachTheSubStructUnderTheirPrefix) {
  NestedOptions o;
  NestedOptions::Fields().Apply(Map({{"sigma_m", "0.5"}, {"fine_sigma_m", "0.25"}}), &o);
  EXPECT_EQ(o.coarse.sigma_m, 0.5);
  EXPECT_EQ(o.fine.sigma_m, 0.25);
  // Names, docs, units, defaults and rules come from the sub-struct.
  const std::vector<FieldInfo> info = NestedOptions::Fields().Describe();
  ASSERT_EQ(info.size(), 2 + 2 * DemoOptions::Fields().Describe().size());
  EXPECT_EQ(info[2].name, "sigma_m");
  EXPECT_EQ(info[2].doc, "coarse: spread");
  EXPECT_EQ(info[2].unit, "m");
  EXPECT_EQ(info[8].name, "fine_sigma_m");
  EXPECT_EQ(info[8].default_value, "0.02");
  EXPECT_EQ(info[9].rule, "fine_min_cameras >= 2");
  // The dump reads back to the same options.
  NestedOptions back;
  NestedOptions::Fields().Apply(NestedOptions::Fields().Dump(o), &back);
  EXPECT_EQ(back.coarse.sigma_m, 0.5);
  EXPECT_EQ(back.fine.sigma_m, 0.25);
  // A violated rule names the key as the holding struct spells it.
  o.fine.min_cameras = 1;
  EXPECT_THAT(hb::testing::ErrorOf([&] { o.Check(); }),
              HasSubstr("NestedOptions::fine_min_cameras = 1. Violated constraint: "
                        "fine_min_cameras >= 2"));
  // An unknown key lists the prefixed keys.
  EXPECT_THAT(hb::testing::ErrorOf([&] {
                NestedOptions::Fields().Apply(Map({{"fine_sigma", "1"}}), &o);
              }),
              HasSubstr("Did you mean 'fine_sigma_m'?"));
}

TEST(OptionFields, PresetComesFirstAndExplicitKeysWin) {
  NestedOptions o;
  // Given after the key it would override, the preset still applies first.
  NestedOptions::Fields().Apply(Map({{"fine_mode", "fast"}, {"preset", "exact"}}), &o);
  EXPECT_EQ(o.coarse.mode, "exact");
  EXPECT_EQ(o.fine.mode, "fast");
  EXPECT_EQ(o.fine.min_cameras, 4);
  // An explicit key equal to the default still wins over the preset.
  NestedOptions p;
  NestedOptions::Fields().Apply(Map({{"preset", "exact"}, {"fine_min_cameras", "2"}}), &p);
  EXPECT_EQ(p.fine.min_cameras, 2);
  // An unknown preset is reported at its key.
  NestedOptions q;
  EXPECT_THAT(hb::testing::ErrorOf([&] {
                NestedOptions::Fields().Apply(Map({{"weight", "2"}, {"preset", "huge"}}, 7), &q);
              }),
              HasSubstr("exp.yaml:8: key 'preset': unknown preset 'huge'"));
}

struct Thing {
  virtual ~Thing() = default;
  virtual double Value() const = 0;
};
struct DemoThing : Thing {
  explicit DemoThing(const DemoOptions& o) : o_(o) {}
  double Value() const override { return o_.sigma_m; }
  DemoOptions o_;
};

TEST(Registry, CreatesWithOptionsAndRejectsUnknownNames) {
  Registry<Thing> registry("method");
  RegisterPlugin<DemoThing, DemoOptions>(&registry, "two_stage", "demo");
  ConfigNode node = Map({{"name", "x"}, {"plugin", "two_stage"}, {"sigma_m", "0.5"}});
  EXPECT_EQ(registry.Create("two_stage", node)->Value(), 0.5);
  try {
    registry.Create("two_stag", node);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "Unknown method 'two_stag'. Did you mean 'two_stage'? Known: two_stage");
  }
  // Check() runs on creation.
  EXPECT_THROW(registry.Create("two_stage", Map({{"sigma_m", "0"}})), Error);
  ASSERT_EQ(registry.entries().size(), 1u);
  EXPECT_EQ(registry.entries()[0].options.size(), 6u);
}

}  // namespace
}  // namespace hb
