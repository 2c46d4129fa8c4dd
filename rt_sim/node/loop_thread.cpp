#include "loop_thread.hpp"

#include <pthread.h>

#include "xvert/rt/clock.hpp"
#include "xvert/rt/periodic_timer.hpp"

namespace xvert::sim::node {

void RunLoopThread(RtLoop& loop, const NodeOptions& o, const cpu_set_t& original_mask,
                   const std::atomic<bool>* stop, rt::RealtimeGrant* grant) {
  pthread_setaffinity_np(pthread_self(), sizeof original_mask, &original_mask);
  *grant = rt::EnterRealtime(o.realtime);
  loop.SetGrant(*grant);
  const bool paced = o.clock_paced && o.loop.mode != Mode::kLockstep;
  if (paced) {
    const auto period_ns = static_cast<std::int64_t>(o.loop.sim.dt_s * 1e9 + 0.5);
    rt::PeriodicTimer timer(period_ns);
    timer.Start(rt::MonotonicNs() + period_ns);
    while (!(stop && stop->load(std::memory_order_relaxed))) {
      const rt::PeriodicTimer::Tick tick = timer.WaitNext();
      if (!loop.Step(&tick)) break;
    }
  } else {
    while (!(stop && stop->load(std::memory_order_relaxed)) && loop.Step(nullptr)) {
    }
  }
}

}  // namespace xvert::sim::node
