// rt::HandOffSignal, the wake-up of the rig's real-time hand-off: a Notify
// before the wait is never lost, a wait without one ends at its timeout and
// says so, a sleeping consumer is woken, and a producer that hands 100,000
// samples through an SpscQueue with a Notify each loses none and keeps
// their order while the consumer sleeps between them. Notify allocates
// nothing.
#include "xvert/rt/hand_off.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>

#include "alloc_counter.hpp"
#include "xvert/rt/clock.hpp"
#include "xvert/rt/spsc_queue.hpp"

namespace xvert::rt {
namespace {

TEST(HandOffSignal, ANotifyBeforeTheWaitIsNotLost) {
  HandOffSignal s;
  const std::uint32_t seen = s.Seen();
  s.Notify();
  const std::int64_t t0 = MonotonicNs();
  EXPECT_TRUE(s.WaitFor(seen, 5'000'000'000));
  EXPECT_LT(MonotonicNs() - t0, 1'000'000'000);  // at once, not after the 5 s
  EXPECT_NE(s.Seen(), seen);
}

TEST(HandOffSignal, AWaitWithoutANotifyEndsAtItsTimeout) {
  HandOffSignal s;
  const std::int64_t t0 = MonotonicNs();
  EXPECT_FALSE(s.WaitFor(s.Seen(), 50'000'000));
  EXPECT_GE(MonotonicNs() - t0, 50'000'000);
}

TEST(HandOffSignal, ASleepingConsumerIsWoken) {
  HandOffSignal s;
  std::atomic<bool> woken{false};
  const std::uint32_t seen = s.Seen();
  std::thread consumer([&] { woken = s.WaitFor(seen); });  // no timeout: only a Notify ends it
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  s.Notify();
  consumer.join();
  EXPECT_TRUE(woken);
}

TEST(HandOffSignal, HandsOffEverySampleInOrder) {
  constexpr std::uint64_t kSamples = 100'000;
  SpscQueue<std::uint64_t, 64> queue;
  HandOffSignal s;
  std::atomic<bool> done{false};
  std::uint64_t received = 0, out_of_order = 0, waits = 0;
  std::thread consumer([&] {
    std::uint32_t seen = s.Seen();
    std::uint64_t v = 0;
    for (;;) {
      const bool finishing = done.load(std::memory_order_acquire);
      bool any = false;
      while (queue.Pop(&v)) {
        any = true;
        out_of_order += v != received;
        ++received;
      }
      if (finishing && !any) return;
      if (!any) {
        ++waits;
        s.WaitFor(seen, 1'000'000'000);
        seen = s.Seen();
      }
    }
  });
  std::uint64_t refused = 0;
  for (std::uint64_t k = 0; k < kSamples;) {
    if (queue.Push(k)) {
      ++k;
    } else {
      ++refused;  // full: the producer never waits; here it tries again
      std::this_thread::yield();
    }
    s.Notify();
  }
  done.store(true, std::memory_order_release);
  s.Notify();
  consumer.join();
  EXPECT_EQ(received, kSamples);
  EXPECT_EQ(out_of_order, 0u);
  RecordProperty("refused_pushes", static_cast<int>(refused));
  RecordProperty("consumer_waits", static_cast<int>(waits));
}

TEST(HandOffSignal, NotifyAllocatesNothing) {
  HandOffSignal s;
  std::uint64_t allocations = 0;
  {
    test_support::AllocationCounter counter;
    for (int i = 0; i < 1000; ++i) s.Notify();
    allocations = counter.allocations();
  }
  EXPECT_EQ(allocations, 0u);
}

}  // namespace
}  // namespace xvert::rt
