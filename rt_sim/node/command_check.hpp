// What rt_sim checks of every command before it may touch the plant, in
// this order (the first failure is the reason counted):
//
//   foreign_writer  not written by the command path's writer: the matched
//                   server's (a participant of the server role, pinned at
//                   its first command; command_writer_gate.hpp), or the
//                   in-process responder's
//   wrong_source    its source field does not fit the mode: HITL and
//                   lockstep take COMMAND_FC and COMMAND_FAILSAFE (the
//                   server's fallback), never COMMAND_SIL
//   wrong_run       another run's (run_id), but for a late answer to the
//                   previous run's frames (a soak's repetitions)
//   future_frame    it answers a frame not yet sent (frame_seq)
//   non_finite      a NaN or infinite value in any field
//   out_of_range    an elevon beyond +-delta_max or a throttle outside
//                   [0, 1] (a float rounding's margin allowed)
//
// A command that passes may still never take effect: an older one arriving
// after a newer one took effect is stale (command_timeline.hpp). Rejected
// commands change nothing in the plant: the command in force stays in
// force (and the failsafe, rt_loop.hpp, watches for its age).
// Pure and real-time safe.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "messages.hpp"

namespace xvert::sim::node {

enum class CommandReject : std::uint8_t {
  kForeignWriter = 0,
  kWrongSource,
  kWrongRun,
  kFutureFrame,
  kNonFinite,
  kOutOfRange,
};
static_assert(static_cast<int>(CommandReject::kOutOfRange) + 1 == kCommandRejectReasons);
// "foreign_writer", "wrong_source", ... (msg::kCommandRejectNames, in the
// report, the JSON, LoopStats and the monitor).
const char* ToString(CommandReject r);

struct CommandExpectation {
  std::uint32_t run_id = 0;
  std::int64_t last_sent_seq = -1;  // -1: no frame sent yet
  float elevon_max_rad = 0.0f;
  // A soak's repetitions are runs of their own (a new run id each, seqs
  // carrying on): the answers to the previous run's last frames, arriving
  // after the new run began, are consistent too. run_first_seq 0: no
  // previous run.
  std::uint32_t previous_run_id = 0;
  std::int64_t run_first_seq = 0;
};

// nullopt: the command may go to the plant.
std::optional<CommandReject> CheckCommand(const CommandPod& c, const CommandExpectation& e);

}  // namespace xvert::sim::node
