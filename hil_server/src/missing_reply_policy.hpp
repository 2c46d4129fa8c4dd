// The missing-reply policy (ServerOptions::policy, MissingPolicy): what the
// simulator gets for a frame whose reply does not come.
//
// It acts when a reply is due late (late_after_ns, one period: the
// simulator's next period has begun without the command), not when the
// frame is declared lost. Its fallback is open loop: a fixed throttle
// (hover: both at the trim's tau_t0) or none (cut), elevons centred, as a
// COMMAND_FAILSAFE for that frame. hold sends nothing: the simulator holds
// the last command (zero-order hold). A reply that comes later still
// counts as late (LinkMonitor::Overdue changes no classification).
//
// Threads: the uplink thread only.
#pragma once

#include <cstdint>

#include "command_publisher.hpp"
#include "xvert/hil/link_monitor.hpp"
#include "xvert/hil/server.hpp"

namespace xvert::hil {

class MissingReplyPolicy {
 public:
  MissingReplyPolicy(MissingPolicy policy, float hover_tau) : policy_(policy), hover_tau_(hover_tau) {}

  // The earliest time it may have to act (INT64_MAX: never, for hold).
  std::int64_t NextDueNs(const LinkMonitor& m) const {
    return policy_ == MissingPolicy::kHold ? INT64_MAX : m.NextOverdueNs();
  }
  // Every frame of run run_id overdue at now_ns gets the fallback.
  void Act(std::int64_t now_ns, LinkMonitor& m, std::uint32_t run_id, CommandPublisher& commands);
  std::uint64_t failsafe_commands() const { return commands_; }

 private:
  MissingPolicy policy_;
  float hover_tau_;
  std::uint64_t commands_ = 0;
};

}  // namespace xvert::hil
