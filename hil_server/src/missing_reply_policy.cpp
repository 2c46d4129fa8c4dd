#include "missing_reply_policy.hpp"

namespace xvert::hil {

const char* ToString(MissingPolicy p) {
  switch (p) {
    case MissingPolicy::kHold: return "hold";
    case MissingPolicy::kHover: return "hover";
    case MissingPolicy::kCut: return "cut";
  }
  return "?";
}

bool ParsePolicy(const std::string& s, MissingPolicy* p) {
  if (s == "hold") *p = MissingPolicy::kHold;
  else if (s == "hover") *p = MissingPolicy::kHover;
  else if (s == "cut") *p = MissingPolicy::kCut;
  else return false;
  return true;
}

void MissingReplyPolicy::Act(std::int64_t now_ns, LinkMonitor& m, std::uint32_t run_id, CommandPublisher& commands) {
  m.Overdue(now_ns, [&](std::uint32_t seq) {
    if (policy_ == MissingPolicy::kHold) return;
    ++commands_;
    const float tau = policy_ == MissingPolicy::kHover ? hover_tau_ : 0.0f;
    commands.Publish(run_id, seq, msg::COMMAND_FAILSAFE, 0.0f, 0.0f, tau, tau);
  });
}

}  // namespace xvert::hil
