#include "quadnav/io/config.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "quadnav/io/error.hpp"

namespace quadnav::io {
namespace {

// Runs `f` and returns the InputError it throws (fails the test if none).
template <typename F>
InputError expect_input_error(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError thrown";
  return InputError("", 0, "", "");
}

TEST(Config, ReadsValuesAndKeepsDefaults) {
  const auto root = ConfigNode::load_string("a: 1.5\nb:\n  c: true\n  n: 7\n", "t.yaml");
  double a = 0, missing = 42;
  root.read_double("a", a);
  root.read_double("zz", missing);
  EXPECT_DOUBLE_EQ(a, 1.5);
  EXPECT_DOUBLE_EQ(missing, 42.0);
  bool c = false;
  std::int64_t n = 0;
  const auto b = root.child("b");
  b.read_bool("c", c);
  b.read_int("n", n);
  EXPECT_TRUE(c);
  EXPECT_EQ(n, 7);
  EXPECT_NO_THROW(root.check_unknown_keys());
}

TEST(Config, UnknownKeyNamesFileKeyAndLine) {
  const auto root = ConfigNode::load_string("a: 1\nb:\n  c: 2\n  typo: 3\n", "s.yaml");
  double v = 0;
  root.read_double("a", v);
  root.child("b").read_double("c", v);
  const auto e = expect_input_error([&] { root.check_unknown_keys(); });
  EXPECT_EQ(e.file(), "s.yaml");
  EXPECT_EQ(e.key(), "b.typo");
  EXPECT_EQ(e.line(), 4u);
}

TEST(Config, WrongTypeNonFiniteAndRange) {
  const auto root = ConfigNode::load_string("x: abc\ny: .nan\nz: -1\nw: [1, 2]\n", "r.yaml");
  double v = 0;
  auto e = expect_input_error([&] { root.read_double("x", v); });
  EXPECT_EQ(e.line(), 1u);
  EXPECT_EQ(e.key(), "x");
  e = expect_input_error([&] { root.read_double("y", v); });
  EXPECT_EQ(e.line(), 2u);
  EXPECT_NE(std::string(e.what()).find("finite"), std::string::npos);
  e = expect_input_error([&] { root.read_double("z", v, Range::positive()); });
  EXPECT_EQ(e.line(), 3u);
  double vec3[3];
  e = expect_input_error([&] { root.read_vector("w", vec3, 3); });
  EXPECT_EQ(e.line(), 4u);
}

TEST(Config, MissingRequiredKeyAndSyntaxError) {
  const auto root = ConfigNode::load_string("a: 1\n", "m.yaml");
  const auto e = expect_input_error([&] { root.require_double("b"); });
  EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos);
  const auto s = expect_input_error([] { ConfigNode::load_string("a: [1, 2\nb: 3\n", "bad.yaml"); });
  EXPECT_EQ(s.file(), "bad.yaml");
  EXPECT_GT(s.line(), 0u);
}

TEST(Config, SequenceElementsCarryTheirPath) {
  const auto root = ConfigNode::load_string("wp:\n  - {t: 0}\n  - {t: 1, q: 2}\n", "w.yaml");
  double t = 0;
  for (const auto& el : root.child("wp").elements()) el.read_double("t", t);
  const auto e = expect_input_error([&] { root.check_unknown_keys(); });
  EXPECT_EQ(e.key(), "wp[1].q");
  EXPECT_EQ(e.line(), 3u);
}

TEST(Config, ChoiceListsAllowedValues) {
  const auto root = ConfigNode::load_string("m: fancy\n", "c.yaml");
  std::string m = "complete";
  const auto e = expect_input_error([&] { root.read_choice("m", m, {"complete", "simplified"}); });
  EXPECT_NE(std::string(e.what()).find("complete, simplified"), std::string::npos);
}

}  // namespace
}  // namespace quadnav::io

namespace quadnav::io {
namespace {

TEST(Config, InfinityOnlyWhereTheRangeAllowsIt) {
  const auto root = ConfigNode::load_string("a: .inf\nb: -.inf\n", "i.yaml");
  double a = 0, b = 0;
  EXPECT_THROW(root.read_double("a", a), InputError);
  root.read_double("a", a, Range::non_negative_or_inf());
  EXPECT_TRUE(std::isinf(a));
  EXPECT_THROW(root.read_double("b", b, Range::non_negative_or_inf()), InputError);
}

TEST(Config, DuplicateKeyIsAnErrorAtItsSecondLine) {
  // yaml-cpp keeps both and every lookup finds the first: the second was silently ignored.
  const InputError e = expect_input_error([] { ConfigNode::load_string("a: 1\nb:\n  c: 2\n  c: 3\n", "d.yaml"); });
  EXPECT_EQ(e.file(), "d.yaml");
  EXPECT_EQ(e.line(), 4u);
  EXPECT_EQ(e.key(), "b.c");
  EXPECT_NE(std::string(e.what()).find("duplicate key (first given at line 3)"), std::string::npos) << e.what();
  // Inside a list element too; the same key in two elements is fine.
  EXPECT_THROW(ConfigNode::load_string("l:\n  - {t: 1, t: 2}\n", "d.yaml"), InputError);
  EXPECT_NO_THROW(ConfigNode::load_string("l:\n  - {t: 1}\n  - {t: 2}\n", "d.yaml"));
}

TEST(Config, SecondDocumentIsAnError) {
  const InputError e = expect_input_error([] { ConfigNode::load_string("a: 1\n---\na: 2\n", "two.yaml"); });
  EXPECT_EQ(e.line(), 3u);
  EXPECT_NE(std::string(e.what()).find("a second YAML document"), std::string::npos) << e.what();
  // One document with its optional markers is fine.
  EXPECT_NO_THROW(ConfigNode::load_string("---\na: 1\n...\n", "one.yaml"));
}

TEST(Config, AliasExpansionIsBounded) {
  // 10^6 leaves from 60 lines of text ("billion laughs"): refused, not walked for minutes.
  std::string text = "l0: &l0 [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]\n";
  for (int k = 1; k <= 6; ++k) {
    text += "l" + std::to_string(k) + ": &l" + std::to_string(k) + " [";
    for (int i = 0; i < 10; ++i) text += (i ? ", *l" : "*l") + std::to_string(k - 1);
    text += "]\n";
  }
  const InputError e = expect_input_error([&text] { ConfigNode::load_string(text, "laughs.yaml"); });
  EXPECT_NE(std::string(e.what()).find("anchors and aliases expanding"), std::string::npos) << e.what();
  // A few aliases are fine.
  EXPECT_NO_THROW(ConfigNode::load_string("a: &v [1, 2]\nb: *v\n", "ok.yaml"));
}

TEST(Config, AnOpenEndOfARangeStandsForTheLargestSaneMagnitude) {
  const auto root = ConfigNode::load_string("big: 1e308\nlarge: 1e9\nneg: -2e9\ninf: .inf\n", "m.yaml");
  double v = 0;
  const InputError e = expect_input_error([&] { root.read_double("big", v, Range::positive()); });
  EXPECT_NE(std::string(e.what()).find("m.yaml:1: 'big': value 1e308 outside (0, 1e+09]"), std::string::npos)
      << e.what();
  EXPECT_THROW(root.read_double("big", v), InputError);                // no range given: the same bound
  EXPECT_THROW(root.read_double("neg", v), InputError);                // on both sides
  root.read_double("large", v, Range::positive());                     // the bound itself is in
  EXPECT_EQ(v, limits::kMaxMagnitude);
  root.read_double("big", v, Range::between(0.0, 1e308));             // an explicit finite end is the range's own
  EXPECT_EQ(v, 1e308);
  root.read_double("inf", v, Range::non_negative_or_inf());           // infinity where allowed
  EXPECT_TRUE(std::isinf(v));
  const InputError inf = expect_input_error([&] { root.read_double("big", v, Range::non_negative_or_inf()); });
  EXPECT_NE(std::string(inf.what()).find("outside [0, 1e+09] or .inf"), std::string::npos) << inf.what();
}

TEST(Config, NamedRangesOfTheKindsOfQuantity) {
  const auto root = ConfigNode::load_string("slow: 1e-300\nroom: 1e308\nvar: 2e6\nok_rate: 0.001\nzero: 0\n", "k.yaml");
  double v = 0;
  EXPECT_THROW(root.read_double("slow", v, Range::rate_hz()), InputError);
  EXPECT_THROW(root.read_double("room", v, Range::room_m()), InputError);
  EXPECT_THROW(root.read_double("var", v, Range::variance()), InputError);
  EXPECT_THROW(root.read_double("zero", v, Range::positive_variance()), InputError);
  EXPECT_THROW(root.read_double("slow", v, Range::spacing_s()), InputError);
  root.read_double("ok_rate", v, Range::rate_hz());
  EXPECT_EQ(v, limits::kMinRate_hz);
  root.read_double("zero", v, Range::variance());
  EXPECT_EQ(v, 0.0);
}

TEST(Config, FileThatIsADirectoryIsAnError) {
  const InputError e = expect_input_error([] { ConfigNode::load_file("/tmp"); });
  EXPECT_EQ(e.file(), "/tmp");
  EXPECT_NE(std::string(e.what()).find("is a directory, not a file"), std::string::npos) << e.what();
}

}  // namespace
}  // namespace quadnav::io

namespace quadnav::io {
namespace {

// Fuzzing findings (docs/reliability.md, "Findings" 3 and 4), kept in fuzz/corpus/ as well.
TEST(Config, ARecursiveAliasIsAnInputErrorNotAStackOverflow) {
  const InputError e = expect_input_error([] { ConfigNode::load_string("a: &w {b: 1, c: *w}\n", "rec.yaml"); });
  EXPECT_NE(std::string(e.what()).find("nested deeper than"), std::string::npos) << e.what();
}

TEST(Config, InputThatHungYamlCppsLoadAllIsAnswered) {
  // "- 1\n,2-2\n": yaml-cpp 0.7's LoadAll never returned on it; the document check is textual now.
  try {
    (void)ConfigNode::load_string("- 1\n,2-2\n", "hang.yaml");
  } catch (const InputError&) {
    // a syntax error or "the top level must be a map": either is an answer
  }
  SUCCEED();
}

}  // namespace
}  // namespace quadnav::io
