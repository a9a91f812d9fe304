// The ULog reader on hand-built bytes (tests/ulog/ulog_bytes.hpp): every message type, nested
// formats, multi-instance topics, appended data, tagged logging, dropouts, truncation at every
// byte, and bad input with the byte offset it names.

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "quadnav/ulog/reader.hpp"
#include "ulog_bytes.hpp"
#include "ulog_seeds.hpp"

namespace quadnav::ulog {
namespace {

using testing::UlogBytes;
using B = UlogBytes;

// The error `bytes` give, with its offset; fails the test if they parse.
FormatError parse_error(const std::string& bytes) {
  try {
    parse(bytes, "t.ulg");
  } catch (const FormatError& e) {
    return e;
  }
  ADD_FAILURE() << "parsed without an error";
  return FormatError("t.ulg", 0, "none");
}

// Expects `bytes` refused with a message holding `fragment` (at byte `offset` when given).
void expect_refused(const std::string& bytes, const std::string& fragment, std::optional<std::uint64_t> offset = {}) {
  const FormatError e = parse_error(bytes);
  EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  if (offset) {
    EXPECT_EQ(e.offset(), *offset) << e.what();
  }
}

// A log with one topic: `sample` (timestamp, float x) and one data message of x = 1.5 at 2000 us.
UlogBytes one_topic() {
  UlogBytes b;
  b.format("sample:uint64_t timestamp;float x;");
  b.add(0, 0, "sample");
  b.data(0, B::le(std::uint64_t{2000}) + B::le(1.5f));
  return b;
}

TEST(UlogReader, HeaderVersionAndStartTime) {
  const Log log = parse(UlogBytes(1, 123456789).str(), "t.ulg");
  EXPECT_EQ(log.version, 1);
  EXPECT_EQ(log.start_time_us, 123456789u);
  EXPECT_FALSE(log.has_flag_bits);
  EXPECT_TRUE(log.subscriptions.empty());
  EXPECT_TRUE(log.truncations.empty());
  // A future version is read as the specification asks.
  EXPECT_EQ(parse(UlogBytes(7).str(), "t.ulg").version, 7);
}

TEST(UlogReader, NotAULogNamesTheFileAndByteZero) {
  const FormatError e = parse_error("t_s,gyro_x_rad_s\n0,1\n");
  EXPECT_EQ(e.offset(), 0u);
  EXPECT_EQ(e.file(), "t.ulg");
  const std::string what = e.what();
  EXPECT_NE(what.find("t.ulg: byte 0: not a ULog file"), std::string::npos) << what;
  EXPECT_NE(what.find("74 5f 73"), std::string::npos) << what;  // the bytes it found
  // The magic without the rest of the header.
  const std::string cut = UlogBytes().str().substr(0, 12);
  expect_refused(cut, "shorter than the 16-byte header");
  expect_refused("", "not a ULog file");
}

TEST(UlogReader, FlagBitsAreReadAndUnknownIncompatibleFlagsRefused) {
  UlogBytes b;
  b.flag_bits(0x01, 0x00);  // compat: default parameters
  const Log log = parse(b.str(), "t.ulg");
  EXPECT_TRUE(log.has_flag_bits);
  EXPECT_EQ(log.compat_flags[0], 0x01);
  EXPECT_EQ(log.incompat_flags[0], 0x00);

  UlogBytes bad;
  bad.flag_bits(0, 0x02);  // bit 1 of incompat_flags[0]: not defined
  expect_refused(bad.str(), "unknown incompatible flag bits 0x02 in incompat_flags[0]", 16u);
  UlogBytes bad7;
  bad7.flag_bits(0, 0, {}, 7, 0x80);
  expect_refused(bad7.str(), "incompat_flags[7]");

  // Unknown compat flags are fine; a longer flag message is fine (future fields).
  UlogBytes longer;
  longer.message('B', std::string(8, '\xFF') + std::string(8, '\0') + std::string(24, '\0') + "future");
  EXPECT_EQ(parse(longer.str(), "t.ulg").compat_flags[7], 0xFF);

  UlogBytes short_flags;
  short_flags.message('B', std::string(20, '\0'));
  expect_refused(short_flags.str(), "flag bits message ('B') of 20 bytes");

  UlogBytes late = one_topic();
  const std::size_t at = late.offset();
  late.flag_bits(0, 0);
  expect_refused(late.str(), "not first", at);
}

TEST(UlogReader, NestedFormatsArraysCharAndPadding) {
  UlogBytes b;
  // `outer` uses `vec` before `vec` is defined (allowed), an array of it, a char[] and padding:
  // one in the middle (skipped, its bytes kept) and one at the end (not logged in a data message).
  b.format("outer:uint64_t timestamp;vec[2] v;uint8_t[3] _padding0;char[4] name;int16_t k;bool on;uint8_t[5] _padding1;");
  b.format("vec:float x;double y;int8_t z;");
  b.add(0, 3, "outer");
  std::string d = B::le(std::uint64_t{5000});
  d += B::le(1.25f) + B::le(-2.5) + B::le(std::int8_t{-7});
  d += B::le(3.5f) + B::le(4.0) + B::le(std::int8_t{8});
  d += std::string(3, '\x55');  // padding
  d += std::string("ab\0\0", 4);
  d += B::le(std::int16_t{-300});
  d += std::string(1, '\x01');
  b.data(3, d);
  const Log log = parse(b.str(), "t.ulg");
  ASSERT_EQ(log.subscriptions.size(), 1u);
  const Subscription& s = log.subscriptions[0];
  EXPECT_EQ(s.layout.size, 8u + 2 * 13 + 3 + 4 + 2 + 1 + 5);
  EXPECT_EQ(s.layout.logged_size, s.layout.size - 5);
  std::vector<std::string> names;
  for (const Field& f : s.layout.fields) names.push_back(f.name);
  EXPECT_EQ(names, (std::vector<std::string>{"timestamp", "v[0].x", "v[0].y", "v[0].z", "v[1].x", "v[1].y", "v[1].z",
                                             "name", "k", "on"}));
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s.time_us[0], 5000u);
  const auto data = log.data(s, 0);
  EXPECT_EQ(read_number(data, *s.layout.find("v[0].x")), 1.25);
  EXPECT_EQ(read_number(data, *s.layout.find("v[0].y")), -2.5);
  EXPECT_EQ(read_number(data, *s.layout.find("v[0].z")), -7.0);
  EXPECT_EQ(read_number(data, *s.layout.find("v[1].y")), 4.0);
  EXPECT_EQ(s.layout.find("v[1].z")->offset, 8u + 13 + 12);
  EXPECT_EQ(read_text(data, *s.layout.find("name")), "ab");
  EXPECT_EQ(read_number(data, *s.layout.find("k")), -300.0);
  EXPECT_EQ(read_number(data, *s.layout.find("on")), 1.0);
  EXPECT_EQ(s.layout.find("_padding0"), nullptr);
}

TEST(UlogReader, DataWithTheTrailingPaddingIsReadToo) {
  UlogBytes b;
  b.format("p:uint64_t timestamp;uint8_t u;uint8_t[7] _padding0;");
  b.add(0, 0, "p");
  b.data(0, B::le(std::uint64_t{10}) + std::string(1, '\x09'));                       // without it
  b.data(0, B::le(std::uint64_t{20}) + std::string(1, '\x0A') + std::string(7, '\0'));  // with it
  const Log log = parse(b.str(), "t.ulg");
  const Subscription& s = log.subscriptions[0];
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(read_number(log.data(s, 1), *s.layout.find("u")), 10.0);
}

TEST(UlogReader, ArraysOfEveryBaseType) {
  UlogBytes b;
  b.format("all:uint64_t timestamp;int8_t a;uint8_t b;int16_t c;uint16_t d;int32_t e;uint32_t f;int64_t g;float[2] h;"
           "double i;char j;");
  b.add(0, 0, "all");
  b.data(0, B::le(std::uint64_t{1}) + B::le(std::int8_t{-1}) + B::le(std::uint8_t{255}) + B::le(std::int16_t{-2}) +
                B::le(std::uint16_t{65535}) + B::le(std::int32_t{-3}) + B::le(std::uint32_t{4000000000u}) +
                B::le(std::int64_t{-5000000000}) + B::le(0.5f) + B::le(-0.25f) + B::le(1e300) + "Z");
  const Log log = parse(b.str(), "t.ulg");
  const Subscription& s = log.subscriptions[0];
  const auto d = log.data(s, 0);
  const auto at = [&](const char* n, std::uint32_t k = 0) { return read_number(d, *s.layout.find(n), k); };
  EXPECT_EQ(at("a"), -1.0);
  EXPECT_EQ(at("b"), 255.0);
  EXPECT_EQ(at("c"), -2.0);
  EXPECT_EQ(at("d"), 65535.0);
  EXPECT_EQ(at("e"), -3.0);
  EXPECT_EQ(at("f"), 4e9);
  EXPECT_EQ(at("g"), -5e9);
  EXPECT_EQ(at("h", 1), -0.25);
  EXPECT_EQ(at("i"), 1e300);
  EXPECT_EQ(at("j"), static_cast<double>('Z'));
  EXPECT_EQ(s.layout.find("h")->count, 2u);
  EXPECT_TRUE(s.layout.find("h")->array);
}

TEST(UlogReader, BadFormatsNameTheirByteOffset) {
  struct Case {
    const char* format;
    const char* message;
  };
  const Case cases[] = {
      {"nocolon", "is not 'name:type field;...'"},
      {"x:", "has no field"},
      {"x:float;", "is not 'type name'"},
      {"x:float a;;", "an empty field"},
      {"x:float[] a;", "bad array type"},
      {"x:float[0] a;", "array of length 0"},
      {"x:float[2x] a;", "bad array length"},
      {"x:float[70000] a;", "array longer than a message can hold (field overflow)"},
      {"x:float a.b;", "field name 'a.b' is not a C identifier"},  // would pass for a nested field
      {"x:float 2a;", "field name '2a' is not a C identifier"},
  };
  for (const Case& c : cases) {
    UlogBytes b;
    b.format("ok:uint64_t timestamp;");
    const std::size_t at = b.offset();
    b.format(c.format);
    SCOPED_TRACE(c.format);
    expect_refused(b.str(), c.message, at);
    expect_refused(b.str(), "t.ulg: byte " + std::to_string(at) + ":");
  }
  UlogBytes twice;
  twice.format("x:uint64_t timestamp;");
  twice.format("x:uint64_t timestamp;");
  expect_refused(twice.str(), "defined twice (first at byte 16)");
}

TEST(UlogReader, UnknownTypeCyclesAndOversizedFormatsAreRefusedWhenSubscribed) {
  UlogBytes unknown;
  unknown.format("t:uint64_t timestamp;quaternion q;");
  unknown.add(0, 0, "t");
  expect_refused(unknown.str(), "unknown type 'quaternion'", 16u);  // the format that uses it

  UlogBytes no_format;
  no_format.add(0, 0, "missing");
  expect_refused(no_format.str(), "unknown type 'missing'", 16u);

  // A cycle; and 100 x 100 x 24 bytes, where each field fits but the whole does not (a message
  // holds 65535).
  const struct {
    const char* formats[3];
    const char* message;
  } nested[] = {{{"a:uint64_t timestamp;b inner;", "b:a again;", "c:float x;"}, "'a' nests itself"},
                {{"a:uint64_t timestamp;mid[100] m;", "mid:leaf[100] l;", "leaf:double[3] v;"},
                 "'a' is larger than a message can hold"}};
  for (const auto& n : nested) {
    UlogBytes b;
    for (const char* f : n.formats) b.format(f);
    b.add(0, 0, "a");
    expect_refused(b.str(), n.message);
  }

  UlogBytes no_time;
  no_time.format("nt:float x;");
  const std::size_t nt_at = no_time.offset();
  no_time.add(0, 0, "nt");
  expect_refused(no_time.str(), "has no timestamp field", nt_at);
}

TEST(UlogReader, InfoAndMultiInfo) {
  UlogBytes b;
  b.info("char[3] sys_name", "PX4");
  b.info("uint32_t ver_sw_release", B::le(std::uint32_t{0x010402ff}));
  b.info("int32_t time_ref_utc", B::le(std::int32_t{-3600}));
  b.multi_info(false, "char[5] perf", "ab");
  b.multi_info(true, "char[5] perf", "cd");
  b.multi_info(false, "char[5] perf", "ef");
  const Log log = parse(b.str(), "t.ulg");
  EXPECT_EQ(log.info.at("sys_name").text(), "PX4");
  EXPECT_FALSE(log.info.at("sys_name").number());
  EXPECT_EQ(log.info.at("ver_sw_release").number(), static_cast<double>(0x010402ff));
  EXPECT_FALSE(log.info.at("ver_sw_release").text());
  EXPECT_EQ(log.info.at("time_ref_utc").number(), -3600.0);
  ASSERT_EQ(log.multi_info.at("perf").size(), 2u);
  EXPECT_EQ(log.multi_info.at("perf")[0].raw, "abcd");  // continued: joined
  EXPECT_EQ(log.multi_info.at("perf")[1].raw, "ef");

  UlogBytes wrong;
  wrong.info("uint32_t x", "abc");
  expect_refused(wrong.str(), "value of 3 bytes where its type has 4", 16u);

  UlogBytes overflow;
  overflow.message('I', std::string(1, '\x40') + "char[1] k");  // key_len 64 in a 10-byte message
  expect_refused(overflow.str(), "(field overflow)");
}

TEST(UlogReader, ParametersAndDefaultParameters) {
  UlogBytes b;
  b.flag_bits(0x01, 0);
  b.parameter("int32_t SYS_AUTOSTART", B::le(std::int32_t{4001}));
  b.parameter("float MC_ROLL_P", B::le(6.5f));
  b.default_parameter(0x01, "float MC_ROLL_P", B::le(6.0f));
  b.default_parameter(0x02, "float MC_ROLL_P", B::le(7.0f));
  b.format("t:uint64_t timestamp;");
  b.add(0, 0, "t");
  const std::size_t change_at = b.offset();
  b.parameter("float MC_ROLL_P", B::le(8.0f));  // changed in flight
  const Log log = parse(b.str(), "t.ulg");
  EXPECT_EQ(log.parameters.at("SYS_AUTOSTART").value, 4001.0);
  EXPECT_EQ(log.parameters.at("SYS_AUTOSTART").type, BaseType::kInt32);
  EXPECT_EQ(log.parameters.at("MC_ROLL_P").value, 8.0);  // the last value
  ASSERT_EQ(log.parameter_changes.size(), 1u);
  EXPECT_EQ(log.parameter_changes[0].offset, change_at);
  ASSERT_EQ(log.default_parameters.size(), 2u);
  EXPECT_EQ(log.default_parameters[0].default_types, 0x01);
  EXPECT_EQ(log.default_parameters[0].value, 6.0);
  EXPECT_EQ(log.default_parameters[1].default_types, 0x02);

  UlogBytes bad;
  bad.parameter("double X", B::le(1.0));
  expect_refused(bad.str(), "a parameter is int32_t or float");
}

TEST(UlogReader, MultiInstanceTopics) {
  UlogBytes b;
  b.format("sensor_mag:uint64_t timestamp;float x;");
  b.add(0, 0, "sensor_mag");
  b.add(1, 1, "sensor_mag");
  b.data(1, B::le(std::uint64_t{100}) + B::le(2.0f));
  b.data(0, B::le(std::uint64_t{110}) + B::le(1.0f));
  b.data(1, B::le(std::uint64_t{200}) + B::le(2.5f));
  const Log log = parse(b.str(), "t.ulg");
  const Subscription* m0 = log.find("sensor_mag", 0);
  const Subscription* m1 = log.find("sensor_mag", 1);
  ASSERT_TRUE(m0 && m1);
  EXPECT_EQ(m0->size(), 1u);
  EXPECT_EQ(m1->size(), 2u);
  EXPECT_EQ(read_number(log.data(*m1, 1), *m1->layout.find("x")), 2.5);
  EXPECT_EQ(log.find("sensor_mag", 2), nullptr);
  const auto all = log.instances("sensor_mag");
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0]->multi_id, 0);
  EXPECT_EQ(all[1]->multi_id, 1);
  EXPECT_EQ(log.data_messages, 3u);

  UlogBytes reuse;
  reuse.format("a:uint64_t timestamp;");
  reuse.add(0, 4, "a");
  const std::size_t at = reuse.offset();
  reuse.add(1, 4, "a");
  expect_refused(reuse.str(), "msg_id 4 already names topic 'a'", at);
}

TEST(UlogReader, RemovedSubscriptionIsMarked) {
  UlogBytes b = one_topic();
  b.remove(0);
  const Log log = parse(b.str(), "t.ulg");
  EXPECT_TRUE(log.subscriptions[0].removed);
}

TEST(UlogReader, DataOfAnUnknownIdOrTheWrongSizeNamesItsOffset) {
  UlogBytes unknown = one_topic();
  const std::size_t at = unknown.offset();
  unknown.data(9, B::le(std::uint64_t{1}) + B::le(1.0f));
  expect_refused(unknown.str(), "msg_id 9, which no add-logged message defined", at);

  UlogBytes size = one_topic();
  const std::size_t size_at = size.offset();
  size.data(0, B::le(std::uint64_t{3000}) + B::le(1.0));  // a double where the format has a float
  expect_refused(size.str(), "holds 16 bytes, but its format has 12 (message size mismatch)", size_at);

  UlogBytes empty = one_topic();
  empty.message('D', "");
  expect_refused(empty.str(), "needs at least 2");
}

TEST(UlogReader, LoggedStringsPlainAndTagged) {
  UlogBytes b = one_topic();
  b.logging('6', 2500, "[logger] started");
  b.tagged('3', 7, 2600, "camera: no trigger");
  const Log log = parse(b.str(), "t.ulg");
  ASSERT_EQ(log.strings.size(), 2u);
  EXPECT_EQ(log.strings[0].level, '6');
  EXPECT_FALSE(log.strings[0].tag);
  EXPECT_EQ(log.strings[0].time_us, 2500u);
  EXPECT_EQ(log.strings[0].text, "[logger] started");
  EXPECT_EQ(log.strings[1].tag, 7);
  EXPECT_EQ(log.strings[1].time_us, 2600u);
  EXPECT_EQ(log.strings[1].text, "camera: no trigger");

  UlogBytes short_tagged = one_topic();
  short_tagged.message('C', std::string(10, '\0'));
  expect_refused(short_tagged.str(), "'C' message of 10 bytes");
}

TEST(UlogReader, DropoutsSyncAndUnknownMessages) {
  UlogBytes b = one_topic();
  b.sync();
  b.dropout(250);
  b.message('Z', "future message type");
  b.message('Z', "");
  b.dropout(15);
  const Log log = parse(b.str(), "t.ulg");
  ASSERT_EQ(log.dropouts.size(), 2u);
  EXPECT_EQ(log.dropouts[0].duration_ms, 250);
  EXPECT_EQ(log.dropouts[0].after_time_us, 2000u);  // the last data timestamp before it
  EXPECT_EQ(log.total_dropout_ms(), 265u);
  EXPECT_EQ(log.sync_messages, 1u);
  EXPECT_EQ(log.unknown_messages.at('Z'), 2u);

  UlogBytes bad = one_topic();
  const std::size_t at = bad.offset();
  bad.message('S', std::string(8, '\x2F'));
  expect_refused(bad.str(), "not the sync magic", at);
}

TEST(UlogReader, LogCutAtEveryByteOfItsLastMessageIsReadUpToThere) {
  UlogBytes b = one_topic();
  const std::size_t last = b.offset();
  b.data(0, B::le(std::uint64_t{3000}) + B::le(2.5f));
  const std::string whole = b.str();
  for (std::size_t cut = last + 1; cut < whole.size(); ++cut) {
    const Log log = parse(whole.substr(0, cut), "t.ulg");
    ASSERT_EQ(log.subscriptions[0].size(), 1u) << cut;  // the first data message only
    ASSERT_EQ(log.truncations.size(), 1u) << cut;
    EXPECT_EQ(log.truncations[0].offset, last);
    EXPECT_EQ(log.truncations[0].bytes, cut - last);
    EXPECT_FALSE(log.truncations[0].resumed_at);
  }
  EXPECT_TRUE(parse(whole, "t.ulg").truncations.empty());
  EXPECT_EQ(parse(whole, "t.ulg").subscriptions[0].size(), 2u);
  // Cut inside the definitions: nothing subscribed, still a log.
  EXPECT_TRUE(parse(whole.substr(0, 20), "t.ulg").subscriptions.empty());
}

TEST(UlogReader, AppendedDataIsReadAfterAMessageCutAtTheAppendOffset) {
  // The log as a crash left it: its last data message cut (7 bytes of 17), data appended from there.
  const std::string bytes = testing::appended_after_cut();
  std::uint64_t append_at = 0;
  for (int i = 7; i >= 0; --i) append_at = (append_at << 8) | static_cast<unsigned char>(bytes[16 + 3 + 16 + i]);
  const std::uint64_t cut_at = append_at - 7;
  const Log log = parse(bytes, "t.ulg");
  EXPECT_EQ(log.appended_offsets[0], append_at);
  const Subscription& s = log.subscriptions[0];
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s.time_us[1], 4000u);
  EXPECT_EQ(read_number(log.data(s, 1), *s.layout.find("x")), 3.0);
  ASSERT_EQ(log.truncations.size(), 1u);
  EXPECT_EQ(log.truncations[0].offset, cut_at);
  EXPECT_EQ(log.truncations[0].bytes, 7u);
  EXPECT_EQ(log.truncations[0].resumed_at, append_at);
  ASSERT_EQ(log.strings.size(), 1u);
  EXPECT_EQ(log.strings[0].text, "hardfault");

  // Offsets must come after the flag bits and rise.
  UlogBytes bad;
  bad.flag_bits(0, 0x01, {100, 50});
  expect_refused(bad.str(), "appended-data offset 50", 16u + 3 + 16);
  // Without the flag, the offsets are not used.
  UlogBytes unflagged;
  unflagged.flag_bits(0, 0, {5});
  EXPECT_NO_THROW(parse(unflagged.str(), "t.ulg"));
}

TEST(UlogReader, NarrowTimestampsAreUnrolledOverTheirWrapArounds) {
  UlogBytes b;
  b.format("n:uint16_t timestamp;");
  b.format("m:uint8_t timestamp;");
  b.add(0, 0, "n");
  b.add(0, 1, "m");
  for (const int t : {65000, 65500, 100, 200}) b.data(0, B::le(static_cast<std::uint16_t>(t)));
  for (const int t : {250, 5}) b.data(1, B::le(static_cast<std::uint8_t>(t)));
  const Log log = parse(b.str(), "t.ulg");
  EXPECT_EQ(log.subscriptions[0].time_us, (std::vector<std::uint64_t>{65000, 65500, 65636, 65736}));
  EXPECT_EQ(log.subscriptions[1].time_us, (std::vector<std::uint64_t>{250000, 261000}));  // uint8: ms
}

TEST(UlogReader, FilesAreReadWithLimits) {
  const auto dir = std::filesystem::temp_directory_path();
  EXPECT_THROW(read_file(dir.string()), io::InputError);  // a directory
  EXPECT_THROW(read_file((dir / "quadnav_no_such.ulg").string()), io::InputError);
  const auto path = dir / ("quadnav_ulog_reader_" + std::to_string(static_cast<long>(::getpid())) + ".ulg");
  {
    std::ofstream(path, std::ios::binary) << one_topic().str();
  }
  const Log log = read_file(path.string());
  EXPECT_EQ(log.file, path.string());
  EXPECT_EQ(log.subscriptions[0].size(), 1u);
  std::filesystem::remove(path);
}

TEST(UlogReader, PrintableEscapesWhatATerminalShouldNotSee) {
  EXPECT_EQ(printable(std::string("a\x01\xff", 3)), "a\\x01\\xff");
  EXPECT_EQ(printable(std::string(100, 'x'), 4), "xxxx...");
}

}  // namespace
}  // namespace quadnav::ulog
