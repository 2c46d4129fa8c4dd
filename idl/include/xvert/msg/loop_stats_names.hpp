// Names of the indices and codes in LoopStats (idl/xvert_msgs.idl), for
// every program that prints them: rt_sim's report and the monitor say the
// same words.
#pragma once

#include <array>
#include <string_view>

namespace xvert::msg {

// LoopStats::commands_rejected[i]: why rt_sim refused a command before the
// plant, in the order it checks (rt_sim/node/command_check.hpp).
inline constexpr std::array<std::string_view, 6> kCommandRejectNames = {
    "foreign_writer", "wrong_source", "wrong_run", "future_frame", "non_finite", "out_of_range"};

// LoopStats::failsafe_action: what rt_sim does while the command path is
// stale (rt_sim/node/command_path_watch.hpp).
inline constexpr std::array<std::string_view, 4> kFailsafeActionNames = {"hold", "hover", "motors_off", "stop"};

}  // namespace xvert::msg
