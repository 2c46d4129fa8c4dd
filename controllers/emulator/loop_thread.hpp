// The emulator's one thread, the exchange loop's (exchange_loop.hpp):
//   - its stop: SIGINT and SIGTERM set a flag the loop polls at least every
//     kPollNs (a sig_atomic_t store is all the handler does); the handlers
//     are installed once the link is open;
//   - its placement: SCHED_FIFO at --fifo with mlockall and pinned to --cpu
//     (rt::EnterRealtime) when --fifo > 0, else only pinned to --cpu when it
//     is >= 0. A refusal is one line on stderr, and the note the stats JSON
//     keeps.
#pragma once

#include <csignal>
#include <cstdint>
#include <string>

#include "xvert/rt/realtime.hpp"

namespace xvert::emulator {

// How long one wait for a downlink lasts before the stop flag and the
// duration are looked at again.
constexpr std::int64_t kPollNs = 50'000'000;

extern volatile std::sig_atomic_t g_stop;
void InstallStopHandlers();
inline bool StopRequested() { return g_stop != 0; }

rt::RealtimeGrant PlaceLoopThread(int fifo, int cpu, std::string* note);

// The end of a run of duration_s seconds from t0_ns (0: no end).
inline std::int64_t RunEndNs(std::int64_t t0_ns, double duration_s) {
  return duration_s > 0.0 ? t0_ns + static_cast<std::int64_t>(duration_s * 1e9) : INT64_MAX;
}

}  // namespace xvert::emulator
