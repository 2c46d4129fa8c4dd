// The failsafe's eye on the command path (HITL and lockstep): at the end of
// every period, whether a new command took effect in it. The path is stale
// once `stale_after_periods` periods in a row have passed without one: a
// dead or stopped server, a dead FC, a broken link, or commands refused
// (command_check.hpp). It recovers in the first period in which a new
// command takes effect. A constant delay, however long, is not staleness:
// new commands still arrive every period (the loop delay measures it).
//
// Before the first command the path is not watched (the loop has started
// and no answer has come yet: LoopStats::no_command_steps counts that).
//
// What rt_sim does while it is stale is FailsafeAction: keep the last
// command (hold, the behaviour of a rig without a failsafe: only reported),
// a hover trim command (both motors at the hover throttle tau_t,0, elevons
// centred: open loop), motors off, or stop the run. It acts from the period
// after the one that found the path stale, until a new command takes
// effect. Pure and real-time safe.
#pragma once

#include <cstdint>
#include <string_view>

namespace xvert::sim::node {

enum class FailsafeAction : std::uint8_t { kHold = 0, kHover = 1, kMotorsOff = 2, kStop = 3 };
const char* ToString(FailsafeAction a);  // "hold", "hover", "motors_off", "stop"
bool ParseFailsafeAction(std::string_view s, FailsafeAction* out);

class CommandPathWatch {
 public:
  enum class Event : std::uint8_t { kNone, kStale, kRecovered };

  explicit CommandPathWatch(std::int64_t stale_after_periods) : stale_after_(stale_after_periods) {}

  // The end of period k: `new_command` when a command took effect in it
  // for the first time, `any_command` when one ever has.
  Event EndOfPeriod(std::int64_t k, bool new_command, bool any_command);

  bool stale() const { return stale_; }
  std::uint64_t events() const { return events_; }            // times it went stale
  std::uint64_t stale_periods() const { return stale_periods_; }  // periods spent stale
  std::uint64_t longest_periods() const { return longest_; }   // the longest stale episode so far
  std::int64_t first_stale_k() const { return first_k_; }     // -1: never

 private:
  const std::int64_t stale_after_;
  bool stale_ = false;
  std::int64_t quiet_ = 0;  // periods in a row without a new command
  std::int64_t episode_ = 0;
  std::uint64_t events_ = 0, stale_periods_ = 0, longest_ = 0;
  std::int64_t first_k_ = -1;
};

}  // namespace xvert::sim::node
