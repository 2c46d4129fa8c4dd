// The command intake: actuator commands from DDS into the loop's queue
// (RtLoop::commands_in), on a DDS thread of its own (thread_placement.hpp).
// Each command taken is stamped with when DDS received it (SampleMeta's
// reception stamp; when there is none, or it is later than the take, the
// instant it was taken) and marked with whether its writer is the command
// path's (command_writer_gate.hpp: the pinned server counts as dead after
// kPinnedServerSilentPeriods periods without a command from it). A full
// queue means the loop is gone: the command is dropped.
//
// Counts: commands taken (readable from any thread while it runs), how many
// of them carried DDS's stamp, and how often the server's writer changed.
#pragma once

#include <atomic>
#include <cstdint>

#include "node.hpp"
#include "node_dds.hpp"

namespace xvert::sim::node {

class CommandIntake {
 public:
  CommandIntake(RtLoop& loop, NodeDds& dds, const NodeOptions& o) : loop_(loop), dds_(dds), o_(o) {}

  void Run();   // the thread's body, until Stop()
  void Stop();  // from another thread: Run returns within one wait

  std::uint64_t taken() const { return taken_.load(std::memory_order_relaxed); }
  void Finish(NodeResult* r) const;  // the counts, once Run has returned

 private:
  RtLoop& loop_;
  NodeDds& dds_;
  const NodeOptions& o_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> taken_{0}, dds_stamped_{0}, writer_changes_{0};
};

}  // namespace xvert::sim::node
