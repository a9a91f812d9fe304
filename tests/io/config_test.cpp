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

}  // namespace
}  // namespace quadnav::io
