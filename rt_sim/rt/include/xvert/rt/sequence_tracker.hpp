// Sequence accounting for a stream of numbered samples: each sample carries
// a run id and a sequence number that counts up by one within the run (the
// rig's sensor frames and ground truth by seq, its commands by frame_seq).
// One implementation for every reader that counts what a best-effort stream
// lost: the server's frame intake, the rig monitor, xvert_listen.
//
// Rules, in the order Add applies them:
//   - The first sample ever may be in the middle of a run (a reader that
//     joins late): nothing before it is counted; joined_at_seq() says where.
//   - Within the run, a number above the highest so far counts the numbers
//     it skips as missing. One at or below it, inside the window of the last
//     kWindow numbers, is a duplicate if it came before, else a late sample
//     that fills a gap (missing goes down by one, reordered up by one). One
//     below the window, or below the run's first number, is reordered: there
//     is no telling more.
//   - A new run id whose number carries on above the old run's highest, the
//     old id plus one, is the next repetition of a soak (the protocol lets
//     the seqs carry on): the numbers it skips across the boundary are
//     missing. Any other new run starts its own numbering at 0: its first
//     number is how many of its samples were missed.
//   - A sample of the run before the current one (a late straggler across a
//     run boundary) is reordered and changes nothing else.
// So received = (the numbers seen once) + duplicates, and, for a stream read
// from its start, highest + 1 = received - duplicates + missing over runs
// that carry on.
//
// Memory: a 4096-bit window inline (512 B), nothing allocated. Threads: not
// synchronised; one thread adds. Add is real-time safe: O(1) except after a
// jump, when it clears at most kWindow bits.
#pragma once

#include <bitset>
#include <cstdint>

namespace xvert::rt {

class SequenceTracker {
 public:
  static constexpr std::uint64_t kWindow = 4096;

  enum class Arrival : std::uint8_t {
    kFirst,      // the first sample ever
    kNext,       // the highest so far plus one
    kAfterGap,   // above the highest plus one: numbers skipped
    kNewRun,     // the first of a new run (after the first ever)
    kLateFill,   // below the highest, never seen: a gap filled
    kDuplicate,  // seen before
    kReordered,  // too old to tell (below the window, the run's first, or of the run before)
  };

  Arrival Add(std::uint32_t run_id, std::uint64_t seq) {
    ++received_;
    if (!started_) {
      started_ = true;
      joined_at_seq_ = static_cast<std::int64_t>(seq);
      Restart(run_id, seq);
      return Arrival::kFirst;
    }
    if (run_id != run_id_) {
      if (had_previous_ && run_id == previous_run_id_) {
        ++reordered_;
        return Arrival::kReordered;
      }
      const bool carries_on = run_id == run_id_ + 1u && seq > max_;
      previous_run_id_ = run_id_;
      had_previous_ = true;
      ++runs_;
      if (carries_on) {
        run_id_ = run_id;
        first_ = seq;
        Advance(seq);
      } else {
        missing_ += seq;
        Restart(run_id, seq);
      }
      return Arrival::kNewRun;
    }
    if (seq > max_) {
      const bool next = seq == max_ + 1;
      Advance(seq);
      return next ? Arrival::kNext : Arrival::kAfterGap;
    }
    if (max_ - seq >= kWindow || seq < floor_) {
      ++reordered_;
      return Arrival::kReordered;
    }
    if (seen_.test(seq % kWindow)) {
      ++duplicates_;
      return Arrival::kDuplicate;
    }
    seen_.set(seq % kWindow);
    ++reordered_;
    --missing_;
    return Arrival::kLateFill;
  }

  bool started() const { return started_; }
  std::uint64_t received() const { return received_; }
  std::uint64_t missing() const { return missing_; }
  std::uint64_t duplicates() const { return duplicates_; }
  std::uint64_t reordered() const { return reordered_; }
  // Runs seen (1 after the first sample).
  std::uint32_t runs() const { return started_ ? runs_ : 0; }
  std::uint32_t run_id() const { return run_id_; }
  // The current run's first number seen and its highest.
  std::uint64_t first_seq() const { return first_; }
  std::uint64_t max_seq() const { return max_; }
  // The first sample's number (-1 before any).
  std::int64_t joined_at_seq() const { return joined_at_seq_; }

 private:
  void Restart(std::uint32_t run_id, std::uint64_t seq) {
    run_id_ = run_id;
    first_ = floor_ = max_ = seq;
    seen_.reset();
    seen_.set(seq % kWindow);
  }
  // seq > max_: the numbers between are missing, their bits cleared.
  void Advance(std::uint64_t seq) {
    missing_ += seq - max_ - 1;
    if (seq - max_ > kWindow) {
      seen_.reset();
    } else {
      for (std::uint64_t s = max_ + 1; s < seq; ++s) seen_.reset(s % kWindow);
    }
    seen_.set(seq % kWindow);
    max_ = seq;
  }

  bool started_ = false, had_previous_ = false;
  std::uint32_t run_id_ = 0, previous_run_id_ = 0, runs_ = 1;
  std::uint64_t first_ = 0, floor_ = 0, max_ = 0;
  std::uint64_t received_ = 0, missing_ = 0, duplicates_ = 0, reordered_ = 0;
  std::int64_t joined_at_seq_ = -1;
  std::bitset<kWindow> seen_;
};

}  // namespace xvert::rt
