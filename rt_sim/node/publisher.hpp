// The publisher: the non-real-time half of the loop's hand-off to DDS. The
// loop thread never touches DDS or a file: it pushes each sensor frame,
// ground-truth sample and statistics snapshot into a lock-free queue
// (RtLoop::frames_out, states_out, stats_out) and notifies a futex word
// (RtLoop::publish_signal): the rig's one real-time hand-off,
// xvert/rt/hand_off.hpp. This thread waits on the word, never the other
// way round, and drains the queues in order, writing each sample to DDS:
//   frames        to xvert_sensor_frame
//   ground truth  to xvert_vehicle_state, and to the truth recorder and the
//                 tracking metrics (a repetition's end to the soak summary)
//   statistics    to xvert_loop_stats, and to the live lines and, when a
//                 snapshot closes a window, the soak summary
// Everything the loop hands over goes out, in order, until `done` is set
// and the queues are empty. A DDS thread (thread_placement.hpp).
#pragma once

#include <atomic>
#include <cstdint>

#include "command_intake.hpp"
#include "live_lines.hpp"
#include "node.hpp"
#include "node_dds.hpp"
#include "soak_summary.hpp"
#include "tracking_recorder.hpp"
#include "truth_recorder.hpp"

namespace xvert::sim::node {

class Publisher {
 public:
  Publisher(RtLoop& loop, NodeDds& dds, const NodeOptions& o, const CommandIntake& intake, TruthRecorder& truth,
            TrackingRecorder& tracking, SoakSummary& soak);

  void Run(const std::atomic<bool>& done);  // the thread's body
  // From another thread: the queues have more, or `done` was set. The
  // producer's wake-up, for when the loop thread has ended.
  void Wake();

  // Once Run has returned: the samples DDS took, the summary windows.
  void Finish(NodeResult* r) const;

 private:
  // Each drains its queue; true when it found anything.
  bool DrainFrames();
  bool DrainStates();
  bool DrainStats(bool finishing);

  RtLoop& loop_;
  NodeDds& dds_;
  const NodeOptions& o_;
  const CommandIntake& intake_;
  TruthRecorder& truth_;
  TrackingRecorder& tracking_;
  SoakSummary& soak_;
  const bool summaries_;
  FaultCrier faults_;
  std::uint64_t frames_published_ = 0, states_published_ = 0, summaries_written_ = 0;
};

}  // namespace xvert::sim::node
