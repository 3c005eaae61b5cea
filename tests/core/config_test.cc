#include "autodig/core/config.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace autodig::core {
namespace {

struct Inner {
  double gain = 0.5;
  std::array<double, 2> pair{1.0, 2.0};
  template <class A>
  void Serialize(A* a) {
    a->Visit("gain", &gain, 0.0, 1.0);
    a->Visit("pair", &pair, -10.0, 10.0);
  }
};

struct Outer {
  int count = 3;
  std::string mode = "approach";
  bool flag = false;
  Inner inner;
  template <class A>
  void Serialize(A* a) {
    a->Visit("count", &count, 1, 10);
    a->Visit("mode", &mode, {"approach", "transport"});
    a->Visit("flag", &flag);
    a->Visit("inner", &inner);
  }
};

std::string ErrorOf(const std::string& yaml) {
  try {
    LoadConfigFromString<Outer>(yaml, "cfg.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigTest, MissingKeysKeepDefaults) {
  Outer o = LoadConfigFromString<Outer>("count: 5\ninner: {gain: 0.25}\n");
  EXPECT_EQ(o.count, 5);
  EXPECT_EQ(o.mode, "approach");
  EXPECT_DOUBLE_EQ(o.inner.gain, 0.25);
  EXPECT_DOUBLE_EQ(o.inner.pair[1], 2.0);
}

TEST(ConfigTest, OutOfRangeNamesFileKeyAndRange) {
  std::string e = ErrorOf("inner:\n  gain: 1.5\n");
  EXPECT_NE(e.find("cfg.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("inner.gain"), std::string::npos) << e;
  EXPECT_NE(e.find("[0, 1]"), std::string::npos) << e;
}

TEST(ConfigTest, UnknownKeyIsRejectedWithKnownKeys) {
  std::string e = ErrorOf("inner:\n  gian: 0.1\n");
  EXPECT_NE(e.find("inner.gian"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
  EXPECT_NE(e.find("gain"), std::string::npos) << e;
}

TEST(ConfigTest, WrongTypesAndChoicesAreRejected) {
  EXPECT_NE(ErrorOf("count: many\n").find("expected an integer"), std::string::npos);
  EXPECT_NE(ErrorOf("mode: dig\n").find("not one of"), std::string::npos);
  EXPECT_NE(ErrorOf("inner: {pair: [1]}\n").find("list of 2"), std::string::npos);
  EXPECT_NE(ErrorOf("count: [1\n").find("malformed YAML"), std::string::npos);
}

// Found by fuzz/machine_yaml_fuzz: a list or mapping used as a key escaped Finish() as
// YAML::TypedBadConversion (no file, no key) instead of a ConfigError.
TEST(ConfigTest, NonScalarKeyIsAConfigErrorNamingTheFile) {
  for (const char* text : {"? [a, b]\n: 1\n", "inner:\n  ? {x: 1}\n  : 2\n", "? \n: 3\n"}) {
    const std::string e = ErrorOf(text);
    EXPECT_NE(e.find("cfg.yaml"), std::string::npos) << text << ": " << e;
    EXPECT_NE(e.find("as a key"), std::string::npos) << text << ": " << e;
  }
}

TEST(ConfigTest, SaveThenLoadRoundTrips) {
  Outer o;
  o.count = 7;
  o.mode = "transport";
  o.flag = true;
  o.inner.gain = 0.125;
  o.inner.pair = {-3.5, 4.25};
  auto path = std::filesystem::temp_directory_path() / "autodig_config_test.yaml";
  SaveConfig(o, path.string());
  Outer r = LoadConfig<Outer>(path.string());
  EXPECT_EQ(r.count, 7);
  EXPECT_EQ(r.mode, "transport");
  EXPECT_TRUE(r.flag);
  EXPECT_DOUBLE_EQ(r.inner.gain, 0.125);
  EXPECT_DOUBLE_EQ(r.inner.pair[0], -3.5);
  std::filesystem::remove(path);
}

TEST(ConfigTest, MissingFileIsAClearError) {
  EXPECT_THROW(LoadConfig<Outer>("/nonexistent/x.yaml"), ConfigError);
}

}  // namespace
}  // namespace autodig::core
