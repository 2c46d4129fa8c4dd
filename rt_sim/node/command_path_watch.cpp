#include "command_path_watch.hpp"

#include <algorithm>

#include "xvert/msg/loop_stats_names.hpp"

namespace xvert::sim::node {

const char* ToString(FailsafeAction a) {
  const auto i = static_cast<std::size_t>(a);
  return i < msg::kFailsafeActionNames.size() ? msg::kFailsafeActionNames[i].data() : "?";
}

bool ParseFailsafeAction(std::string_view s, FailsafeAction* out) {
  for (const FailsafeAction a :
       {FailsafeAction::kHold, FailsafeAction::kHover, FailsafeAction::kMotorsOff, FailsafeAction::kStop}) {
    if (s == ToString(a)) {
      *out = a;
      return true;
    }
  }
  return false;
}

CommandPathWatch::Event CommandPathWatch::EndOfPeriod(std::int64_t k, bool new_command, bool any_command) {
  if (!any_command) return Event::kNone;
  if (new_command) {
    quiet_ = 0;
    if (!stale_) return Event::kNone;
    stale_ = false;
    return Event::kRecovered;
  }
  ++quiet_;
  if (stale_) {
    ++stale_periods_;
    longest_ = std::max<std::uint64_t>(longest_, static_cast<std::uint64_t>(++episode_));
    return Event::kNone;
  }
  if (quiet_ < stale_after_) return Event::kNone;
  stale_ = true;
  episode_ = 1;
  ++events_;
  ++stale_periods_;
  longest_ = std::max<std::uint64_t>(longest_, 1);
  if (first_k_ < 0) first_k_ = k;
  return Event::kStale;
}

}  // namespace xvert::sim::node
