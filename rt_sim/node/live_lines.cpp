#include "live_lines.hpp"

#include <cinttypes>
#include <cstdio>
#include <string>

#include "xvert/rt/clock.hpp"

namespace xvert::sim::node {

void PrintProgress(const LoopStatsPod& p, std::int64_t total_steps) {
  std::fprintf(stderr,
               "[rt_sim] t %6.1f s  step %7" PRIu64 "/%" PRId64 "  wake-up p50 %5.0f us p99 %6.0f us max %7.0f us  "
               "overruns %" PRIu64 "  missed %" PRIu64 "  commands %" PRIu64 "  timeouts %" PRIu64 "\n",
               p.sim_time_s, p.steps, total_steps, double(p.wakeup_window.p50_ns) * 1e-3,
               double(p.wakeup_window.p99_ns) * 1e-3, double(p.wakeup_window.max_ns) * 1e-3, p.overruns,
               p.missed_deadlines, p.commands_received, p.command_timeouts);
}

void FaultCrier::Say(const LoopStatsPod& st, const NodeOptions& o) {
  const std::int64_t now = rt::MonotonicNs();
  if (st.commands_rejected != said_.commands_rejected) {
    std::string reasons;
    for (int i = 0; i < kCommandRejectReasons; ++i) {
      const auto b = static_cast<size_t>(i);
      if (st.commands_rejected[b] == said_.commands_rejected[b]) continue;
      // Appended piece by piece: GCC 12 warns (-Wrestrict, falsely) on the
      // chain of operator+ here.
      reasons += " ";
      reasons += ToString(static_cast<CommandReject>(i));
      reasons += " +";
      reasons += std::to_string(st.commands_rejected[b] - said_.commands_rejected[b]);
      reasons += " (total ";
      reasons += std::to_string(st.commands_rejected[b]);
      reasons += ")";
    }
    std::fprintf(stderr, "[rt_sim] t %.3f s: REFUSED commands before the plant:%s\n", st.sim_time_s,
                 reasons.c_str());
  }
  if (st.stale_events != stale_said_ && (stale_said_ == 0 || now - stale_line_ns_ >= 1'000'000'000)) {
    std::fprintf(stderr,
                 "[rt_sim] t %.3f s: COMMAND PATH STALE: %" PRId64 " periods without a new command (%" PRIu64
                 " times so far, %" PRIu64 " periods stale in all); failsafe: %s%s\n",
                 st.sim_time_s, o.loop.stale_after_periods, st.stale_events, st.failsafe_periods,
                 ToString(o.loop.failsafe), st.stopped_by_failsafe ? ", the run stops" : "");
    stale_said_ = st.stale_events;
    stale_line_ns_ = now;
  }
  if (said_.failsafe_engaged && !st.failsafe_engaged && now - back_line_ns_ >= 1'000'000'000) {
    std::fprintf(stderr, "[rt_sim] t %.3f s: command path back (longest stale episode so far %.0f ms)\n",
                 st.sim_time_s, double(st.failsafe_longest_periods) / st.rate_hz * 1e3);
    back_line_ns_ = now;
  }
  said_ = st;
}

}  // namespace xvert::sim::node
