// What the DDS hop delivered to the server: every SensorFrame taken, and the
// frames of a run that never arrived (the periodic streams are best effort),
// by the project's one sequence accounting (xvert/rt/sequence_tracker.hpp):
// a restarted server joins the simulator's run where it is (joined_at_seq),
// a soak's next repetition carries the seqs on, any other new run counts
// from its seq 0, and a frame that arrives late fills its gap.
//
// Threads: Count on the downlink thread only; the counts from any thread.
// Real-time safe.
#pragma once

#include <atomic>
#include <cstdint>

#include "xvert/rt/sequence_tracker.hpp"

namespace xvert::hil {

class TakenFrames {
 public:
  // One frame taken: seq of run run_id.
  void Count(std::uint32_t run_id, std::uint64_t seq);

  std::uint64_t taken() const { return taken_.load(std::memory_order_relaxed); }
  std::uint64_t missed() const { return missed_.load(std::memory_order_relaxed); }
  // The first frame taken was this one of a run in progress (-1: none).
  std::int64_t joined_at_seq() const { return joined_at_seq_.load(std::memory_order_relaxed); }

 private:
  std::atomic<std::uint64_t> taken_{0}, missed_{0};
  std::atomic<std::int64_t> joined_at_seq_{-1};
  rt::SequenceTracker seq_;
};

}  // namespace xvert::hil
