// The main-loop model (section 8-1, Table 8-1): read order, rates of the loop, the slot, RC,
// magnetometer and downlink, what the slot samples, determinism.
#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <vector>

#include "quadnav/onboard/main_loop.hpp"

namespace quadnav::onboard {
namespace {

// A sensor source that encodes the input and time in the value, so the tests can see which
// sample reached the slot.
int32_t probe_value(Input in, uint64_t t) {
  return static_cast<int32_t>((static_cast<uint64_t>(in) * 37u + t / 7u) % 1000u);
}

TEST(MainLoop, AdcReadOrderIsTable8_1AndConversionsAre109_2us) {
  MainLoopModel loop(FlightParams{}, MainLoopTiming{}, 1000);
  std::vector<Request> adc;
  while (adc.size() < 48) {
    const Request r = loop.next_request();
    if (static_cast<int>(r.input) <= static_cast<int>(Input::channel_8)) adc.push_back(r);
    loop.provide(512);
  }
  const Input expected[24] = {
      Input::gyro_x, Input::gyro_y, Input::gyro_z, Input::acc_x, Input::acc_y, Input::acc_z,
      Input::gyro_x, Input::gyro_y, Input::gyro_z, Input::battery, Input::channel_1,
      Input::channel_2, Input::gyro_x, Input::gyro_y, Input::gyro_z, Input::channel_3,
      Input::channel_4, Input::channel_5, Input::gyro_x, Input::gyro_y, Input::gyro_z,
      Input::channel_6, Input::channel_7, Input::channel_8};
  for (std::size_t k = 0; k < adc.size(); ++k) {
    EXPECT_EQ(adc[k].input, expected[k % 24]) << k;
    EXPECT_EQ(adc[k].time_us, 1000u + (k + 1) * 546u / 5u) << k;
  }
}

TEST(MainLoop, RatesOfLoopSlotRcDownlinkAndMagnetometer) {
  MainLoopModel loop(FlightParams{}, MainLoopTiming{});
  int loops = 0, slots = 0, rc = 0, resets = 0;
  std::map<Input, int> mag;
  uint64_t last_slot_us = 0;
  std::vector<uint64_t> slot_gaps;
  const uint64_t end_us = 10'000'000;  // 10 s
  for (Request r = loop.next_request(); r.time_us <= end_us; r = loop.next_request()) {
    if (r.input == Input::mag_x || r.input == Input::mag_y || r.input == Input::mag_z) {
      ++mag[r.input];
    }
    if (!loop.provide(probe_value(r.input, r.time_us))) continue;
    const LoopEvent& ev = loop.last_event();
    ++loops;
    rc += ev.rc_updated ? 1 : 0;
    resets += ev.downlink_reset ? 1 : 0;
    if (ev.slot_ran) {
      EXPECT_EQ(ev.loop_index % 4, 3u);
      EXPECT_EQ(ev.downlink_count, 0);
      if (slots > 0) slot_gaps.push_back(ev.time_us - last_slot_us);
      last_slot_us = ev.time_us;
      ++slots;
    }
  }
  EXPECT_NEAR(loops, 15262, 1);  // 1526.25 Hz
  EXPECT_NEAR(slots, 3815, 1);   // 381.56 Hz
  EXPECT_NEAR(rc, 500, 1);       // 50 Hz
  EXPECT_NEAR(resets, 1008, 1);  // 100.8065 Hz: one reset per 9920 us
  for (const uint64_t gap : slot_gaps) {
    EXPECT_TRUE(gap == 2620 || gap == 2621) << gap;  // 2620.8 us, integer microseconds
  }
  EXPECT_NEAR(mag[Input::mag_x], 833, 1);  // one axis every 4 ms, x, y, z in turn
  EXPECT_NEAR(mag[Input::mag_z], 833, 1);
}

TEST(MainLoop, EveryDownlinkAddressIsSentOncePerResetInPairs) {
  MainLoopModel loop(FlightParams{}, MainLoopTiming{});
  std::vector<int> sent;
  int periods = 0;
  auto check_period = [&]() {
    ASSERT_EQ(sent.size(), 20u);
    for (int a = 0; a < 20; ++a) EXPECT_EQ(sent[a], a);
  };
  run_main_loop_until(
      loop, 2'000'000, [](Input in, uint64_t t) { return probe_value(in, t); },
      [&](const LoopEvent& ev) {
        if (ev.downlink_reset) {
          if (periods > 0) check_period();
          sent.clear();
          ++periods;
        }
        EXPECT_LE(ev.downlink_count, 2);
        if (!ev.slot_ran && sent.size() < 20) {
          EXPECT_EQ(ev.downlink_count, 2);
        }
        for (int i = 0; i < ev.downlink_count; ++i) sent.push_back(ev.downlink_address[i]);
      });
  EXPECT_GT(periods, 200);
}

TEST(MainLoop, SlotUsesTheLatestGyrosTheAccelerometersAndTheLatestRcFrame) {
  FlightParams params;
  MainLoopModel loop(params, MainLoopTiming{});
  std::map<Input, int32_t> last;
  std::map<Input, int32_t> rc_frame_at_flag;
  bool pending_rc = false;
  int checked = 0;
  for (int n = 0; n < 200000 && checked < 2000; ++n) {
    const Request r = loop.next_request();
    const int32_t v = probe_value(r.input, r.time_us) +
                      (r.input >= Input::rc_throttle ? 2500 : 0);
    const bool done = loop.provide(v);
    last[r.input] = v;
    if (r.input == Input::rc_yaw) pending_rc = true;
    if (!done) continue;
    const LoopEvent& ev = loop.last_event();
    if (ev.rc_updated) {
      EXPECT_TRUE(pending_rc);
      pending_rc = false;
      rc_frame_at_flag = last;
    }
    if (!ev.slot_ran) continue;
    const SlotInput& in = loop.last_slot_input();
    EXPECT_EQ(in.gyro_x, last[Input::gyro_x]);
    EXPECT_EQ(in.gyro_y, last[Input::gyro_y]);
    EXPECT_EQ(in.gyro_z, last[Input::gyro_z]);
    EXPECT_EQ(in.acc_x, last[Input::acc_x]);
    EXPECT_EQ(in.acc_y, last[Input::acc_y]);
    EXPECT_EQ(in.mag_x, static_cast<int16_t>(last[Input::mag_x]));
    if (!rc_frame_at_flag.empty()) {
      EXPECT_EQ(in.command.rc.throttle_ticks, rc_frame_at_flag[Input::rc_throttle]);
      EXPECT_EQ(in.command.rc.yaw_ticks, rc_frame_at_flag[Input::rc_yaw]);
    }
    // The slot output is flight_slot_step of that input.
    for (int m = 0; m < 4; ++m) EXPECT_EQ(ev.motor_pwm[m], loop.last_slot().control.motor_pwm[m]);
    ++checked;
  }
  EXPECT_EQ(checked, 2000);
}

TEST(MainLoop, PwmChangesOnlyInSlotsAndAdcValuesAreClipped) {
  MainLoopModel loop(FlightParams{}, MainLoopTiming{});
  uint16_t pwm[4] = {0, 0, 0, 0};
  int changes_outside_slot = 0;
  run_main_loop_until(
      loop, 1'000'000,
      [](Input in, uint64_t t) -> int32_t {
        if (in == Input::rc_throttle) return 3000 + static_cast<int32_t>(t % 900);
        if (in >= Input::rc_roll) return 3000;
        if (in == Input::gyro_x) return (t / 1000) % 2 ? 5000 : -5000;  // out of range
        return 512;
      },
      [&](const LoopEvent& ev) {
        for (int m = 0; m < 4; ++m) {
          if (!ev.slot_ran && ev.motor_pwm[m] != pwm[m]) ++changes_outside_slot;
          pwm[m] = ev.motor_pwm[m];
        }
      });
  EXPECT_EQ(changes_outside_slot, 0);
  EXPECT_TRUE(loop.last_slot_input().gyro_x == 0 || loop.last_slot_input().gyro_x == 1023);
}

TEST(MainLoop, SameSamplesGiveTheSameEvents) {
  auto run = [](std::vector<LoopEvent>& out, int salt) {
    MainLoopModel loop(FlightParams{}, MainLoopTiming{});
    run_main_loop_until(
        loop, 3'000'000,
        [salt](Input in, uint64_t t) {
          if (in >= Input::rc_throttle) return int32_t{3000} + static_cast<int32_t>(t % 500);
          return (probe_value(in, t) + salt) % 1024;
        },
        [&](const LoopEvent& ev) { out.push_back(ev); });
    return loop.filter_state();
  };
  std::vector<LoopEvent> a, b, c;
  const FlightState sa = run(a, 0);
  const FlightState sb = run(b, 0);
  const FlightState sc = run(c, 1);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].time_us, b[i].time_us);
    for (int m = 0; m < 4; ++m) ASSERT_EQ(a[i].motor_pwm[m], b[i].motor_pwm[m]);
  }
  EXPECT_EQ(sa.roll.angle_q8, sb.roll.angle_q8);
  EXPECT_EQ(sa.pitch.bias_q24, sb.pitch.bias_q24);
  EXPECT_NE(sa.roll.angle_q8, sc.roll.angle_q8);
}

}  // namespace
}  // namespace quadnav::onboard
