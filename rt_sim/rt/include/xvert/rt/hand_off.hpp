// A real-time thread's hand-off of samples to a thread that may block (DDS,
// files), in the spirit of realtime_tools' RealtimePublisher, and the one
// the rig's processes use for it (rt_sim's frames, ground truth and
// statistics to its publisher thread; hil_server's FC telemetry to its
// telemetry thread). Two parts:
//
//   the samples     a fixed-size lock-free queue per stream (SpscQueue,
//                   spsc_queue.hpp), copied in by the real-time side,
//                   drained in order by the other; a full queue refuses the
//                   sample and the producer counts what it could not hand
//                   over: it never waits
//   HandOffSignal   the wake-up: a futex word the consumer sleeps on. The
//                   producer's Notify is a load when nobody waits and one
//                   FUTEX_WAKE when somebody does; the consumer's WaitFor
//                   returns on a Notify after the value it saw, or on its
//                   timeout. Several hand-offs may share one signal.
//
// Never the other way round: the real-time side never waits for the
// consumer. Notify is real-time safe (no lock, no allocation, at most one
// system call); any number of threads may notify, one thread waits.
#pragma once

#include <linux/futex.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <climits>
#include <cstdint>

namespace xvert::rt {

class HandOffSignal {
 public:
  // Any thread. Real-time safe.
  void Notify() {
    // Sequentially consistent, both here and in WaitFor: either this load
    // sees the consumer's waiter count, or the consumer's futex sees the new
    // word and does not sleep.
    word_.fetch_add(1, std::memory_order_seq_cst);
    if (waiters_.load(std::memory_order_seq_cst) > 0) Futex(FUTEX_WAKE_PRIVATE, INT_MAX, nullptr);
  }
  // The value to wait past: read it, drain, then WaitFor(seen).
  std::uint32_t Seen() const { return word_.load(std::memory_order_acquire); }
  // Until a Notify after `seen` (at once if one came already), or timeout_ns
  // (< 0: none). True when notified.
  bool WaitFor(std::uint32_t seen, std::int64_t timeout_ns = -1) {
    if (word_.load(std::memory_order_acquire) != seen) return true;
    waiters_.fetch_add(1, std::memory_order_seq_cst);
    timespec ts{static_cast<time_t>(timeout_ns / 1'000'000'000), static_cast<long>(timeout_ns % 1'000'000'000)};
    // Sleeps only while the word still holds `seen`: a Notify between the
    // load above and the wait makes it return at once.
    Futex(FUTEX_WAIT_PRIVATE, seen, timeout_ns >= 0 ? &ts : nullptr);
    waiters_.fetch_sub(1, std::memory_order_acq_rel);
    return word_.load(std::memory_order_acquire) != seen;
  }

 private:
  long Futex(int op, std::uint32_t value, const timespec* timeout) {
    static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t) &&
                  std::atomic<std::uint32_t>::is_always_lock_free);
    return syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word_), op, value, timeout, nullptr, 0);
  }

  std::atomic<std::uint32_t> word_{0};
  std::atomic<int> waiters_{0};
};

}  // namespace xvert::rt
