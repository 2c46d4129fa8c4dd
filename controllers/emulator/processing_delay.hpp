// Step 4 of the emulator's exchange: how long the reply waits after the
// downlink's receive stamp, so that receive-to-send mimics the Cortex-M0+
// and the W5500:
//
//   target(n) = m0(n) + D + U[0, J)
//
// m0(n): --m0-time's modelled M0+ time of frame n of the run (m0_time.hpp;
// no term without a table); D, J: --proc-delay-us, --proc-jitter-us; U one
// draw of a std::mt19937_64 seeded with --seed per reply, drawn only when
// J > 0. Without a table and with D = J = 0 the reply does not wait at all.
//
// WaitUntil sleeps until kSpinNs before the deadline, then spins: a timer
// wake-up is late by tens of microseconds (ARCHITECTURE.md, "What this
// machine allows"), a spin is not. Real-time safe: no allocation.
#pragma once

#include <cstdint>
#include <random>

#include "m0_time.hpp"

namespace xvert::emulator {

class ProcessingDelay {
 public:
  struct Options {
    std::int64_t proc_delay_ns = 0;
    std::int64_t proc_jitter_ns = 0;
    std::uint64_t seed = 1;
    const M0Time* m0_time = nullptr;  // --m0-time: the modelled M0+ time of each step (null: none)
  };

  // One reply's wait: whether it waits, until rx + ns, and the M0+ part.
  struct Target {
    bool wait = false;
    std::int64_t ns = 0;
    bool m0 = false;  // --m0-time: m0_ns is part of ns
    std::int64_t m0_ns = 0;
  };

  explicit ProcessingDelay(const Options& o) : opt_(o), jitter_rng_(o.seed) {}

  // The wait of frame run_frame of the run (0: its first).
  Target Next(std::uint64_t run_frame);

  static void WaitUntil(std::int64_t deadline_ns);

 private:
  static constexpr std::int64_t kSpinNs = 200'000;

  Options opt_;
  std::mt19937_64 jitter_rng_;
};

}  // namespace xvert::emulator
