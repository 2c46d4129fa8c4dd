// The HIL server's per-exchange classification, in synthetic time: exact.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "xvert/hil/link_monitor.hpp"

namespace xvert::hil {
namespace {

constexpr std::int64_t kMs = 1'000'000;

link::Uplink Reply(std::uint32_t seq, std::uint32_t boot = 7, std::uint32_t loop = 0, std::uint32_t fc_ns = 200'000) {
  link::Uplink u{};
  u.run_id = 1;
  u.echo_seq = seq;
  u.boot_id = boot;
  u.loop_counter = loop;
  u.fc_proc_ns = fc_ns;
  return u;
}

TEST(LinkMonitor, InOrderRepliesAreOnTimeWithTheirTimes) {
  LinkMonitor m;
  for (std::uint32_t k = 0; k < 100; ++k) {
    const std::int64_t t = std::int64_t(k) * 5 * kMs;
    m.OnSent(k, t);
    const auto r = m.OnReply(Reply(k, 7, k), t + kMs);
    EXPECT_EQ(r.cls, ReplyClass::kOnTime);
    EXPECT_TRUE(r.first);
    EXPECT_EQ(r.rtt_ns, kMs);
    EXPECT_EQ(r.fc_ns, 200'000);
    EXPECT_EQ(r.network_ns, 800'000);
  }
  EXPECT_EQ(m.counters().on_time, 100u);
  EXPECT_EQ(m.counters().outstanding, 0u);
  EXPECT_EQ(m.rtt().count(), 100u);
  EXPECT_EQ(m.rtt().min(), kMs);
  EXPECT_EQ(m.rtt().max(), kMs);
  EXPECT_DOUBLE_EQ(m.jitter_ns(), 0.0);
}

TEST(LinkMonitor, OverdueNamesEachUnansweredFrameOnceAtItsLateDeadline) {
  LinkMonitor m({5 * kMs, 100 * kMs});
  for (std::uint32_t k = 0; k < 4; ++k) m.OnSent(k, static_cast<std::int64_t>(k) * 5 * kMs);  // 200 Hz
  m.OnReply(Reply(0), 1 * kMs);  // answered in time: never overdue
  std::vector<std::uint32_t> overdue;
  auto collect = [&](std::uint32_t s) { overdue.push_back(s); };
  EXPECT_EQ(m.NextOverdueNs(), 10 * kMs);  // frame 1's: frame 0 is answered and waits for no deadline
  EXPECT_EQ(m.Overdue(10 * kMs - 1, collect), 0);
  EXPECT_EQ(m.Overdue(10 * kMs, collect), 1);  // frame 1, sent at 5 ms, unanswered at 10 ms
  EXPECT_EQ(m.NextOverdueNs(), 15 * kMs);
  EXPECT_EQ(m.Overdue(10 * kMs, collect), 0);  // once only
  m.OnReply(Reply(2), 12 * kMs);
  EXPECT_EQ(m.Overdue(30 * kMs, collect), 1);  // frame 3; 2 was answered
  EXPECT_EQ(overdue, (std::vector<std::uint32_t>{1, 3}));
  EXPECT_EQ(m.NextOverdueNs(), INT64_MAX);
  // The classification is the loss threshold's: frame 1 answered at 20 ms is late, not lost.
  EXPECT_EQ(m.OnReply(Reply(1), 20 * kMs).cls, ReplyClass::kLate);
  EXPECT_EQ(m.counters().lost, 0u);
}

// An answered frame waits for no deadline: the server's uplink thread sleeps
// until the next deadline, and one that stayed on an answered frame (one
// period, or the loss threshold, after its send) was a timer on the frame
// grid, firing as the next frame came in.
TEST(LinkMonitor, AnsweredFramesLeaveNoDeadline) {
  LinkMonitor m({5 * kMs, 100 * kMs});
  for (std::uint32_t k = 0; k < 50; ++k) {
    const std::int64_t t = std::int64_t(k) * 5 * kMs;
    m.OnSent(k, t);
    EXPECT_EQ(m.NextOverdueNs(), t + 5 * kMs);
    EXPECT_EQ(m.NextExpiryNs(), t + 100 * kMs);
    m.OnReply(Reply(k, 7, k), t + kMs / 20);
    EXPECT_EQ(m.NextOverdueNs(), INT64_MAX) << k;
    EXPECT_EQ(m.NextExpiryNs(), INT64_MAX) << k;
  }
  // Out of order: frame 50's deadlines hold until it is answered too.
  m.OnSent(50, 250 * kMs);
  m.OnSent(51, 255 * kMs);
  m.OnReply(Reply(51, 7, 51), 256 * kMs);
  EXPECT_EQ(m.NextOverdueNs(), 255 * kMs);
  EXPECT_EQ(m.NextExpiryNs(), 350 * kMs);
  m.OnReply(Reply(50, 7, 50), 257 * kMs);
  EXPECT_EQ(m.NextOverdueNs(), INT64_MAX);
  EXPECT_EQ(m.NextExpiryNs(), INT64_MAX);
  // A lost frame's deadlines are spent; the answered one after it waits for none.
  m.OnSent(52, 260 * kMs);
  m.OnSent(53, 265 * kMs);
  m.OnReply(Reply(53, 7, 53), 266 * kMs);
  std::vector<std::uint32_t> overdue, lost;
  EXPECT_EQ(m.Overdue(265 * kMs, [&](std::uint32_t s) { overdue.push_back(s); }), 1);
  EXPECT_EQ(m.NextOverdueNs(), INT64_MAX);
  EXPECT_EQ(m.Expire(360 * kMs, [&](std::uint32_t s) { lost.push_back(s); }), 1);
  EXPECT_EQ(m.NextExpiryNs(), INT64_MAX);
  EXPECT_EQ(overdue, std::vector<std::uint32_t>{52});
  EXPECT_EQ(lost, std::vector<std::uint32_t>{52});
  EXPECT_EQ(m.counters().on_time, 52u);
  EXPECT_EQ(m.counters().lost, 1u);
  EXPECT_EQ(m.counters().outstanding, 0u);
}

TEST(LinkMonitor, LateLostDuplicateOutOfOrderUnknownAndAfterLoss) {
  LinkMonitor m({5 * kMs, 100 * kMs});
  for (std::uint32_t k = 0; k < 5; ++k) m.OnSent(k, 0);
  EXPECT_EQ(m.OnReply(Reply(1), 7 * kMs).cls, ReplyClass::kLate);         // after 5 ms
  const auto ooo = m.OnReply(Reply(0), 8 * kMs);                          // older than 1
  EXPECT_EQ(ooo.cls, ReplyClass::kLate);
  EXPECT_TRUE(ooo.out_of_order);
  EXPECT_EQ(m.OnReply(Reply(1), 9 * kMs).cls, ReplyClass::kDuplicate);
  EXPECT_FALSE(m.OnReply(Reply(1), 9 * kMs).first);
  EXPECT_EQ(m.OnReply(Reply(4000), 9 * kMs).cls, ReplyClass::kUnknown);  // never sent
  std::vector<std::uint32_t> lost;
  EXPECT_EQ(m.Expire(99 * kMs, [&](std::uint32_t s) { lost.push_back(s); }), 0);
  EXPECT_EQ(m.Expire(100 * kMs, [&](std::uint32_t s) { lost.push_back(s); }), 3);
  EXPECT_EQ(lost, (std::vector<std::uint32_t>{2, 3, 4}));
  EXPECT_EQ(m.OnReply(Reply(3), 101 * kMs).cls, ReplyClass::kAfterLoss);
  const LinkCounters& c = m.counters();
  EXPECT_EQ(c.frames_sent, 5u);
  EXPECT_EQ(c.on_time, 0u);
  EXPECT_EQ(c.late, 2u);
  EXPECT_EQ(c.lost, 3u);
  EXPECT_EQ(c.duplicate, 2u);
  EXPECT_EQ(c.out_of_order, 1u);
  EXPECT_EQ(c.unknown, 1u);
  EXPECT_EQ(c.after_loss, 1u);
  EXPECT_EQ(c.outstanding, 0u);
}

TEST(LinkMonitor, RebootIsNoticedByBootIdOrLoopCounter) {
  LinkMonitor m;
  for (std::uint32_t k = 0; k < 6; ++k) m.OnSent(k, 0);
  EXPECT_FALSE(m.OnReply(Reply(0, 7, 10), kMs).reboot);
  EXPECT_FALSE(m.OnReply(Reply(1, 7, 11), kMs).reboot);
  EXPECT_TRUE(m.OnReply(Reply(2, 9, 0), kMs).reboot);    // new boot id
  EXPECT_FALSE(m.OnReply(Reply(3, 9, 1), kMs).reboot);
  EXPECT_TRUE(m.OnReply(Reply(4, 9, 0), kMs).reboot);    // counter went back
  EXPECT_EQ(m.counters().reboots, 2u);
  EXPECT_EQ(m.counters().on_time, 5u);  // replies across a reboot still count
}

TEST(LinkMonitor, ReorderedAndDuplicatedRepliesAreNotReboots) {
  LinkMonitor m;
  for (std::uint32_t k = 0; k < 4; ++k) m.OnSent(k, 0);
  m.OnReply(Reply(1, 7, 11), kMs);
  EXPECT_FALSE(m.OnReply(Reply(0, 7, 10), kMs).reboot);  // older frame, older counter: reordered
  EXPECT_FALSE(m.OnReply(Reply(1, 7, 11), kMs).reboot);  // duplicate
  EXPECT_FALSE(m.OnReply(Reply(2, 7, 12), kMs).reboot);
  EXPECT_TRUE(m.OnReply(Reply(3, 7, 0), kMs).reboot);    // newest frame, counter back: a reboot
  EXPECT_EQ(m.counters().reboots, 1u);
}

TEST(LinkMonitor, AGapLongerThanTheWindowSettlesTheSkippedFramesAsLost) {
  LinkMonitor m;
  for (std::uint32_t k = 0; k < 10; ++k) m.OnSent(k, 0);
  m.OnSent(10000, kMs);
  m.Expire(1000 * kMs, [](std::uint32_t) {});
  EXPECT_EQ(m.counters().lost, 11u);
  EXPECT_EQ(m.counters().outstanding, 0u);
  EXPECT_EQ(m.counters().frames_sent, 11u);
}

TEST(LinkMonitor, Rfc3550JitterOfAlternatingRoundTrips) {
  // |D| = 1 ms every time: J = J + (1 ms - J)/16 converges to 1 ms.
  LinkMonitor m;
  for (std::uint32_t k = 0; k < 400; ++k) {
    m.OnSent(k, 0);
    m.OnReply(Reply(k), (k % 2 ? 2 : 1) * kMs);
  }
  EXPECT_NEAR(m.jitter_ns(), double(kMs), 1.0);
}

// A seeded mix of fates: every frame ends on time, late or lost, and the
// counters equal what was injected, exactly.
TEST(LinkMonitor, EveryFrameIsAccountedForUnderASeededMix) {
  LinkMonitor m({5 * kMs, 100 * kMs});
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uint64_t want_lost = 0, want_late = 0, want_on_time = 0, want_dup = 0, want_ooo = 0;
  std::int64_t t = 0;
  bool held = false;
  std::uint32_t held_seq = 0;
  for (std::uint32_t k = 0; k < 20000; ++k, t += 5 * kMs) {
    m.OnSent(k, t);
    const double x = u(rng);
    if (x < 0.05) {
      ++want_lost;  // never answered
    } else if (x < 0.06 && !held) {
      held = true;  // answered after the next frame's reply: out of order
      held_seq = k;
    } else {
      const bool late = x > 0.97;
      m.OnReply(Reply(k), t + (late ? 7 : 1) * kMs);
      late ? ++want_late : ++want_on_time;
      if (x > 0.5 && x < 0.51) {
        m.OnReply(Reply(k), t + 2 * kMs);
        ++want_dup;
      }
      if (held) {
        m.OnReply(Reply(held_seq), t + 2 * kMs);  // 7 ms after its send: late
        ++want_late;
        ++want_ooo;
        held = false;
      }
    }
    m.Expire(t, [](std::uint32_t) {});
  }
  m.Expire(t + 200 * kMs, [](std::uint32_t) {});
  const LinkCounters& c = m.counters();
  EXPECT_EQ(c.lost, want_lost);
  EXPECT_EQ(c.late, want_late);
  EXPECT_EQ(c.on_time, want_on_time);
  EXPECT_EQ(c.duplicate, want_dup);
  EXPECT_EQ(c.out_of_order, want_ooo);
  EXPECT_EQ(c.on_time + c.late + c.lost + c.outstanding, c.frames_sent);
  EXPECT_GT(want_lost, 800u);
  EXPECT_GT(want_ooo, 100u);
}

TEST(LinkMonitor, SequenceWrapAroundIsInOrder) {
  LinkMonitor m;
  const std::uint32_t start = 0xFFFFFFF0u;
  for (std::uint32_t i = 0; i < 32; ++i) {
    m.OnSent(start + i, 0);
    const auto r = m.OnReply(Reply(start + i), kMs);
    EXPECT_FALSE(r.out_of_order) << i;
  }
  EXPECT_EQ(m.counters().on_time, 32u);
}

}  // namespace
}  // namespace xvert::hil
