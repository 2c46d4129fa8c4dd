// What the DDS hop delivered to the server: every SensorFrame taken, and the
// gaps in a run's sequence (frames rt_sim published that never arrived: the
// periodic streams are best effort).
//
// The first frame the server ever takes may be in the middle of a run (a
// restarted server joins the simulator's run where it is): the frames before
// it were not its own, and joined_at_seq says where it joined. A soak's next
// repetition is the next run id with the seqs carrying on: a gap across the
// boundary is missed frames. Any other new run counts from its seq 0.
//
// Threads: Count on the downlink thread only; the counts from any thread.
// Real-time safe.
#pragma once

#include <atomic>
#include <cstdint>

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
  std::uint32_t run_ = 0;    // the run of the newest frame taken
  std::uint64_t next_ = 0;   // the seq expected next in it
  bool any_ = false;
};

}  // namespace xvert::hil
