#include "taken_frames.hpp"

namespace xvert::hil {

void TakenFrames::Count(std::uint32_t run_id, std::uint64_t seq) {
  taken_.fetch_add(1, std::memory_order_relaxed);
  const bool new_run = !any_ || run_id != run_;
  // Frames this server should have taken and did not (the file comment).
  std::uint64_t missed = 0;
  if (!any_) {
    if (seq > 0) joined_at_seq_.store(static_cast<std::int64_t>(seq), std::memory_order_relaxed);
  } else if (new_run) {
    missed = run_id == run_ + 1u && seq >= next_ ? seq - next_ : seq;
  } else if (seq > next_) {
    missed = seq - next_;
  }
  if (missed > 0) missed_.fetch_add(missed, std::memory_order_relaxed);
  if (new_run || seq >= next_) {
    run_ = run_id;
    next_ = seq + 1;
    any_ = true;
  }
}

}  // namespace xvert::hil
