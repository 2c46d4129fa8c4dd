// What rt_sim refuses before the plant (command_check.hpp) and the
// failsafe's watch on the command path (command_path_watch.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "command_check.hpp"
#include "command_path_watch.hpp"

namespace xvert::sim::node {
namespace {

constexpr float kDeltaMax = 0.681f;

CommandPod Good() {
  CommandPod c;
  c.run_id = 7;
  c.frame_seq = 41;
  c.source = CommandSource::kFc;
  c.delta_right_rad = 0.1f;
  c.delta_left_rad = -0.1f;
  c.tau_right = 0.55f;
  c.tau_left = 0.55f;
  return c;
}

CommandExpectation Expect() { return {7, 41, kDeltaMax}; }

TEST(CommandCheck, APlausibleCommandOfThisRunPasses) {
  EXPECT_FALSE(CheckCommand(Good(), Expect()).has_value());
  CommandPod f = Good();
  f.source = CommandSource::kFailsafe;  // the server's fallback is the server's
  EXPECT_FALSE(CheckCommand(f, Expect()).has_value());
  CommandPod edge = Good();  // exactly at the limits, as the FC saturates in float
  edge.delta_right_rad = kDeltaMax;
  edge.delta_left_rad = -kDeltaMax;
  edge.tau_right = 1.0f;
  edge.tau_left = 0.0f;
  EXPECT_FALSE(CheckCommand(edge, Expect()).has_value());
}

TEST(CommandCheck, EachReasonIsNamed) {
  auto reason = [](const CommandPod& c) { return CheckCommand(c, Expect()); };
  CommandPod c = Good();
  c.from_expected_writer = false;
  EXPECT_EQ(reason(c), CommandReject::kForeignWriter);
  c = Good();
  c.source = CommandSource::kSil;
  EXPECT_EQ(reason(c), CommandReject::kWrongSource);
  c = Good();
  c.run_id = 8;
  EXPECT_EQ(reason(c), CommandReject::kWrongRun);
  c = Good();
  c.frame_seq = 42;  // a frame not yet sent
  EXPECT_EQ(reason(c), CommandReject::kFutureFrame);
  EXPECT_EQ(CheckCommand(Good(), {7, -1, kDeltaMax}), CommandReject::kFutureFrame);  // nothing sent yet
  c = Good();
  c.tau_t = std::numeric_limits<float>::quiet_NaN();  // even a field the plant does not use
  EXPECT_EQ(reason(c), CommandReject::kNonFinite);
  c = Good();
  c.delta_left_rad = -std::numeric_limits<float>::infinity();
  EXPECT_EQ(reason(c), CommandReject::kNonFinite);
  c = Good();
  c.delta_right_rad = 0.69f;
  EXPECT_EQ(reason(c), CommandReject::kOutOfRange);
  c = Good();
  c.tau_left = -0.01f;
  EXPECT_EQ(reason(c), CommandReject::kOutOfRange);
  c = Good();
  c.tau_right = 1.001f;
  EXPECT_EQ(reason(c), CommandReject::kOutOfRange);
  EXPECT_STREQ(ToString(CommandReject::kForeignWriter), "foreign_writer");
  EXPECT_STREQ(ToString(CommandReject::kOutOfRange), "out_of_range");
}

TEST(CommandCheck, TheFirstFailureInTheDocumentedOrderIsCounted) {
  CommandPod c = Good();
  c.from_expected_writer = false;
  c.run_id = 99;
  c.delta_a_rad = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(CheckCommand(c, Expect()), CommandReject::kForeignWriter);
  c.from_expected_writer = true;
  EXPECT_EQ(CheckCommand(c, Expect()), CommandReject::kWrongRun);
}

TEST(CommandPathWatch, StaleAfterThePeriodsWithoutANewCommandAndBackAtTheFirst) {
  CommandPathWatch w(2);
  using E = CommandPathWatch::Event;
  EXPECT_EQ(w.EndOfPeriod(0, false, false), E::kNone);  // no command yet: not watched
  EXPECT_EQ(w.EndOfPeriod(1, false, false), E::kNone);
  EXPECT_EQ(w.EndOfPeriod(2, false, false), E::kNone);
  EXPECT_EQ(w.EndOfPeriod(3, true, true), E::kNone);
  EXPECT_EQ(w.EndOfPeriod(4, false, true), E::kNone);  // one period without: not yet
  EXPECT_EQ(w.EndOfPeriod(5, true, true), E::kNone);
  EXPECT_EQ(w.EndOfPeriod(6, false, true), E::kNone);
  EXPECT_EQ(w.EndOfPeriod(7, false, true), E::kStale);  // the second in a row
  EXPECT_TRUE(w.stale());
  EXPECT_EQ(w.first_stale_k(), 7);
  EXPECT_EQ(w.EndOfPeriod(8, false, true), E::kNone);
  EXPECT_EQ(w.EndOfPeriod(9, false, true), E::kNone);
  EXPECT_EQ(w.EndOfPeriod(10, true, true), E::kRecovered);
  EXPECT_FALSE(w.stale());
  EXPECT_EQ(w.events(), 1u);
  EXPECT_EQ(w.stale_periods(), 3u);   // periods 7, 8, 9
  EXPECT_EQ(w.longest_periods(), 3u);
  EXPECT_EQ(w.EndOfPeriod(11, false, true), E::kNone);
  EXPECT_EQ(w.EndOfPeriod(12, false, true), E::kStale);
  EXPECT_EQ(w.EndOfPeriod(13, true, true), E::kRecovered);
  EXPECT_EQ(w.events(), 2u);
  EXPECT_EQ(w.stale_periods(), 4u);
  EXPECT_EQ(w.longest_periods(), 3u);
  EXPECT_EQ(w.first_stale_k(), 7);
}

TEST(CommandPathWatch, ANewCommandEveryPeriodIsNeverStaleHoweverOld) {
  // A constant delay of many periods still brings a new command each period.
  CommandPathWatch w(2);
  for (int k = 0; k < 1000; ++k) EXPECT_EQ(w.EndOfPeriod(k, true, true), CommandPathWatch::Event::kNone);
  EXPECT_EQ(w.events(), 0u);
}

TEST(FailsafeAction, ParsesItsNamesOnly) {
  FailsafeAction a = FailsafeAction::kHold;
  for (const char* n : {"hold", "hover", "motors_off", "stop"}) {
    ASSERT_TRUE(ParseFailsafeAction(n, &a)) << n;
    EXPECT_STREQ(ToString(a), n);
  }
  EXPECT_FALSE(ParseFailsafeAction("HOVER", &a));
  EXPECT_FALSE(ParseFailsafeAction("", &a));
}

}  // namespace
}  // namespace xvert::sim::node
