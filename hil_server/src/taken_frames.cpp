#include "taken_frames.hpp"

namespace xvert::hil {

void TakenFrames::Count(std::uint32_t run_id, std::uint64_t seq) {
  seq_.Add(run_id, seq);
  taken_.store(seq_.received(), std::memory_order_relaxed);
  missed_.store(seq_.missing(), std::memory_order_relaxed);
  if (seq_.joined_at_seq() > 0) joined_at_seq_.store(seq_.joined_at_seq(), std::memory_order_relaxed);
}

}  // namespace xvert::hil
