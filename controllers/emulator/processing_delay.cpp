#include "processing_delay.hpp"

#include "xvert/rt/clock.hpp"

namespace xvert::emulator {

ProcessingDelay::Target ProcessingDelay::Next(std::uint64_t run_frame) {
  Target t;
  if (opt_.m0_time != nullptr) {
    t.m0 = true;
    t.m0_ns = opt_.m0_time->StepNs(run_frame);
    t.ns += t.m0_ns;
    t.wait = true;
  }
  if (opt_.proc_delay_ns > 0 || opt_.proc_jitter_ns > 0) {
    std::int64_t d = opt_.proc_delay_ns;
    if (opt_.proc_jitter_ns > 0) {
      std::uniform_int_distribution<std::int64_t> jitter(0, opt_.proc_jitter_ns - 1);
      d += jitter(jitter_rng_);
    }
    t.ns += d;
    t.wait = true;
  }
  return t;
}

void ProcessingDelay::WaitUntil(std::int64_t deadline_ns) {
  if (deadline_ns - rt::MonotonicNs() > kSpinNs) rt::SleepUntilNs(deadline_ns - kSpinNs);
  while (rt::MonotonicNs() < deadline_ns) {
  }
}

}  // namespace xvert::emulator
