// What the node says on stderr while it runs, from the publisher thread, one
// look per loop-statistics snapshot:
//   progress  one line per stats period (NodeOptions::progress; the soak
//             summaries replace it when they are on): wake-up latency of the
//             period, overruns, missed deadlines, commands, timeouts
//   faults    said as they happen, whatever the progress setting: commands
//             refused (a line per snapshot that finds more), the command
//             path going stale and coming back (at most a line a second
//             each, with the totals, so that a lossy link does not flood
//             the terminal)
#pragma once

#include <cstdint>

#include "node.hpp"

namespace xvert::sim::node {

void PrintProgress(const LoopStatsPod& p, std::int64_t total_steps);

class FaultCrier {
 public:
  void Say(const LoopStatsPod& st, const NodeOptions& o);

 private:
  LoopStatsPod said_;  // the last snapshot spoken of
  std::int64_t stale_line_ns_ = 0, back_line_ns_ = 0;
  std::uint64_t stale_said_ = 0;  // stale events spoken of
};

}  // namespace xvert::sim::node
