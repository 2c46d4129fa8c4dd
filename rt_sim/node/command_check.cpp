#include "command_check.hpp"

#include <cmath>

#include "xvert/msg/loop_stats_names.hpp"

namespace xvert::sim::node {

const char* ToString(CommandReject r) {
  const auto i = static_cast<std::size_t>(r);
  return i < msg::kCommandRejectNames.size() ? msg::kCommandRejectNames[i].data() : "?";
}

std::optional<CommandReject> CheckCommand(const CommandPod& c, const CommandExpectation& e) {
  if (!c.from_expected_writer) return CommandReject::kForeignWriter;
  if (c.source != CommandSource::kFc && c.source != CommandSource::kFailsafe) return CommandReject::kWrongSource;
  const bool previous_run = e.run_first_seq > 0 && c.run_id == e.previous_run_id &&
                            c.frame_seq < static_cast<std::uint64_t>(e.run_first_seq);
  if (c.run_id != e.run_id && !previous_run) return CommandReject::kWrongRun;
  if (e.last_sent_seq < 0 || c.frame_seq > static_cast<std::uint64_t>(e.last_sent_seq))
    return CommandReject::kFutureFrame;
  const float values[] = {c.delta_right_rad, c.delta_left_rad, c.tau_right, c.tau_left,
                          c.delta_a_rad,     c.delta_e_rad,    c.tau_r,     c.tau_t};
  for (const float v : values)
    if (!std::isfinite(v)) return CommandReject::kNonFinite;
  // The FC saturates in float to float(delta_max); the plant's limit is the
  // double. A relative margin of 1e-6 covers the rounding, nothing more.
  const float d_max = e.elevon_max_rad * (1.0f + 1e-6f);
  constexpr float kTauMax = 1.0f + 1e-6f;
  if (std::fabs(c.delta_right_rad) > d_max || std::fabs(c.delta_left_rad) > d_max) return CommandReject::kOutOfRange;
  if (c.tau_right < 0.0f || c.tau_right > kTauMax || c.tau_left < 0.0f || c.tau_left > kTauMax)
    return CommandReject::kOutOfRange;
  return std::nullopt;
}

}  // namespace xvert::sim::node
