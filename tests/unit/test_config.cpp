// JSON configs: defaults, round trip, and errors that name the key.
#include <gtest/gtest.h>

#include "trj/config/json_config.hpp"

using namespace trj;

namespace {
struct Inner {
  int width = 64;
  std::string activation = "relu";
  void visit(ConfigVisitor& v) {
    v.field("width", width, "layer width", Range{1, 4096});
    v.field("activation", activation, "nonlinearity", {"relu", "tanh"});
  }
};
struct Outer {
  double lr = 1e-3;
  bool detach = false;
  std::vector<double> sizes{1, 2};
  Inner net;
  void visit(ConfigVisitor& v) {
    v.field("lr", lr, "learning rate", positive());
    v.field("detach", detach, "detach encodings");
    v.field("sizes", sizes, "a list");
    v.section("net", net);
  }
};
struct List {
  std::vector<Inner> layers{Inner{}};
  void visit(ConfigVisitor& v) { v.sections("layers", layers); }
};
std::string errorOf(const std::string& text) {
  try {
    parseConfig<Outer>(parseJsonText(text, "c.json"), "c.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Config, DefaultsAndValues) {
  Outer o = parseConfig<Outer>(parseJsonText(R"({"lr": 0.01, "net": {"width": 8}})", "c.json"), "c.json");
  EXPECT_DOUBLE_EQ(o.lr, 0.01);
  EXPECT_EQ(o.net.width, 8);
  EXPECT_EQ(o.net.activation, "relu");
  EXPECT_FALSE(o.detach);
}

TEST(Config, ResolvedConfigRoundTrips) {
  Outer o;
  o.lr = 0.5;
  o.net.activation = "tanh";
  nlohmann::json j = configToJson(o);
  EXPECT_EQ(j["net"]["width"], 64);
  Outer back = parseConfig<Outer>(j, "resolved");
  EXPECT_DOUBLE_EQ(back.lr, 0.5);
  EXPECT_EQ(back.net.activation, "tanh");
}

TEST(Config, ErrorsNameTheKey) {
  EXPECT_EQ(errorOf(R"({"lrr": 1})"), "c.json: unknown key 'lrr' (did you mean 'lr'?)");
  EXPECT_EQ(errorOf(R"({"net": {"widht": 3}})"), "c.json: unknown key 'net.widht' (did you mean 'net.width'?)");
  EXPECT_EQ(errorOf(R"({"lr": "fast"})"), "c.json: key 'lr': expected a number, got \"fast\"");
  EXPECT_EQ(errorOf(R"({"net": {"width": 2.5}})"), "c.json: key 'net.width': expected an integer, got 2.5");
  EXPECT_EQ(errorOf(R"({"net": {"width": 0}})"), "c.json: key 'net.width': value 0 is out of range (expected in [1, 4096])");
  EXPECT_EQ(errorOf(R"({"lr": -1})"), "c.json: key 'lr': value -1 is out of range (expected > 0)");
  EXPECT_EQ(errorOf(R"({"net": {"activation": "relux"}})"),
            "c.json: key 'net.activation': 'relux' is not one of relu, tanh (did you mean 'relu'?)");
  EXPECT_EQ(errorOf(R"({"detach": 1})"), "c.json: key 'detach': expected true or false, got 1");
  EXPECT_EQ(errorOf(R"({"net": 3})"), "c.json: key 'net' must be an object, got 3");
  EXPECT_EQ(errorOf(R"({"sizes": [1, "x"]})"), "c.json: key 'sizes': expected a list of numbers, got [1,\"x\"]");
  EXPECT_EQ(errorOf(R"({"_comment": "ignored"})"), "");
}

TEST(Config, JsonSyntaxErrorsGiveLineAndColumn) {
  try {
    parseJsonText("{\n  \"a\": 1,\n  \"b\": ,\n}", "bad.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("bad.json:3:", 0), 0u) << e.what();
  }
}

TEST(Config, OverridesSetNestedValues) {
  nlohmann::json j = nlohmann::json::object();
  applyOverride(j, "net.width=32");
  applyOverride(j, "lr=1e-4");
  applyOverride(j, "net.activation=tanh");
  applyOverride(j, "sizes=[3,4]");
  Outer o = parseConfig<Outer>(j, "overrides");
  EXPECT_EQ(o.net.width, 32);
  EXPECT_DOUBLE_EQ(o.lr, 1e-4);
  EXPECT_EQ(o.net.activation, "tanh");
  EXPECT_EQ(o.sizes.size(), 2u);
  EXPECT_THROW(applyOverride(j, "novalue"), UsageError);
  EXPECT_THROW(applyOverride(j, "lr.x=3"), UsageError);
}

// Found by fuzzing (tests/data/fuzz/config/): a number beyond double's range and a
// --set value that is not UTF-8 (configs are saved as JSON) are errors that name
// them, not a nlohmann exception escaping.
TEST(Config, NumbersBeyondDoubleAndTextThatIsNotUtf8AreRefused) {
  try {
    parseJsonText(R"({"lr": 1e999})", "big.json");
    ADD_FAILURE() << "1e999 parsed";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("big.json: invalid JSON: number overflow parsing '1e999'"), std::string::npos)
        << e.what();
  }
  nlohmann::json j = nlohmann::json::object();
  try {
    applyOverride(j, "lr=1e999");
    ADD_FAILURE() << "--set lr=1e999 applied";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--set 'lr': the number '1e999' is out of range"), std::string::npos) << e.what();
  }
  try {
    applyOverride(j, "net.activation=ta\xbanh");
    ADD_FAILURE() << "a value that is not UTF-8 applied";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("is not valid UTF-8 text"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(j.empty()) << j.dump();
}

TEST(Config, ArraysOfSectionsReadWriteAndNameTheElement) {
  List l = parseConfig<List>(parseJsonText(R"({"layers": [{"width": 8}, {"activation": "tanh"}]})", "c.json"), "c.json");
  ASSERT_EQ(l.layers.size(), 2u);
  EXPECT_EQ(l.layers[0].width, 8);
  EXPECT_EQ(l.layers[0].activation, "relu");  // each element starts from the defaults
  EXPECT_EQ(l.layers[1].width, 64);
  EXPECT_EQ(l.layers[1].activation, "tanh");
  nlohmann::json j = configToJson(l);
  EXPECT_EQ(j["layers"].size(), 2u);
  EXPECT_EQ(j["layers"][1]["activation"], "tanh");
  EXPECT_EQ(parseConfig<List>(j, "again").layers[0].width, 8);
  // A missing key keeps the default list; an empty one empties it.
  EXPECT_EQ(parseConfig<List>(nlohmann::json::object(), "c.json").layers.size(), 1u);
  EXPECT_TRUE(parseConfig<List>(parseJsonText(R"({"layers": []})", "c.json"), "c.json").layers.empty());
  auto listError = [](const std::string& text) {
    try {
      parseConfig<List>(parseJsonText(text, "c.json"), "c.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(listError(R"({"layers": [{}, {"widht": 3}]})"),
            "c.json: unknown key 'layers[1].widht' (did you mean 'layers[1].width'?)");
  EXPECT_EQ(listError(R"({"layers": [{"width": 0}]})"),
            "c.json: key 'layers[0].width': value 0 is out of range (expected in [1, 4096])");
  EXPECT_EQ(listError(R"({"layers": [3]})"), "c.json: key 'layers[0]' must be an object, got 3");
  EXPECT_EQ(listError(R"({"layers": {"width": 3}})"), "c.json: key 'layers': expected an array of objects, got {\"width\":3}");
}

// Integers too large for their field are range errors that name the key, never a
// silent wrap (a `--set frames=5000000000` once became 705032704).
namespace {
struct Wide {
  int frames = 10;
  int64_t steps = 0;
  std::vector<int> widths{1};
  void visit(ConfigVisitor& v) {
    v.field("frames", frames, "an int field");
    v.field("steps", steps, "a 64-bit field");
    v.field("widths", widths, "a list of ints");
  }
};
std::string wideError(const std::string& text) {
  try {
    parseConfig<Wide>(parseJsonText(text, "w.json"), "w.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Config, IntegersThatDoNotFitAreRefusedByKey) {
  EXPECT_EQ(wideError(R"({"frames": 5000000000})"),
            "w.json: key 'frames': value 5000000000 is out of range (expected a 32-bit integer, at most 2147483647)");
  EXPECT_EQ(wideError(R"({"frames": -5000000000})"),
            "w.json: key 'frames': value -5000000000 is out of range (expected a 32-bit integer, at most 2147483647)");
  EXPECT_EQ(wideError(R"({"steps": 18446744073709551615})"),
            "w.json: key 'steps': value 18446744073709551615 is out of range (expected a 64-bit integer)");
  EXPECT_NE(wideError(R"({"steps": 1e30})").find("key 'steps': value 1e+30 is out of range"), std::string::npos)
      << wideError(R"({"steps": 1e30})");
  EXPECT_NE(wideError(R"({"widths": [4, 5000000000]})").find("key 'widths': expected a list of 32-bit integers"),
            std::string::npos);
  // The largest values that fit are read exactly.
  Wide w = parseConfig<Wide>(parseJsonText(R"({"frames": 2147483647, "steps": 9223372036854775807,
                                               "widths": [2147483647, -2147483648]})", "w.json"), "w.json");
  EXPECT_EQ(w.frames, 2147483647);
  EXPECT_EQ(w.steps, INT64_MAX);
  EXPECT_EQ(w.widths, (std::vector<int>{2147483647, -2147483648}));
}
