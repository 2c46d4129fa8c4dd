#include "xvert/rt/sequence_tracker.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <initializer_list>

namespace xvert::rt {
namespace {

using A = SequenceTracker::Arrival;

void AddAll(SequenceTracker* t, std::uint32_t run, std::initializer_list<std::uint64_t> seqs) {
  for (std::uint64_t s : seqs) t->Add(run, s);
}

TEST(SequenceTracker, InOrderCountsNothingMissing) {
  SequenceTracker t;
  EXPECT_FALSE(t.started());
  EXPECT_EQ(t.joined_at_seq(), -1);
  EXPECT_EQ(t.runs(), 0u);
  EXPECT_EQ(t.Add(7, 0), A::kFirst);
  for (std::uint64_t s = 1; s < 10000; ++s) ASSERT_EQ(t.Add(7, s), A::kNext);
  EXPECT_EQ(t.received(), 10000u);
  EXPECT_EQ(t.missing(), 0u);
  EXPECT_EQ(t.duplicates(), 0u);
  EXPECT_EQ(t.reordered(), 0u);
  EXPECT_EQ(t.first_seq(), 0u);
  EXPECT_EQ(t.max_seq(), 9999u);
  EXPECT_EQ(t.runs(), 1u);
  EXPECT_EQ(t.joined_at_seq(), 0);
}

TEST(SequenceTracker, AJoinInTheMiddleOfARunCountsNothingBefore) {
  SequenceTracker t;
  EXPECT_EQ(t.Add(3, 2482), A::kFirst);
  EXPECT_EQ(t.Add(3, 2483), A::kNext);
  EXPECT_EQ(t.joined_at_seq(), 2482);
  EXPECT_EQ(t.missing(), 0u);
  // Below the first number: nothing more to tell.
  EXPECT_EQ(t.Add(3, 2481), A::kReordered);
  EXPECT_EQ(t.missing(), 0u);
  EXPECT_EQ(t.reordered(), 1u);
}

TEST(SequenceTracker, GapsLateFillsAndDuplicates) {
  SequenceTracker t;
  AddAll(&t, 1, {0, 1, 2});
  EXPECT_EQ(t.Add(1, 5), A::kAfterGap);  // 3 and 4 skipped
  EXPECT_EQ(t.missing(), 2u);
  EXPECT_EQ(t.Add(1, 4), A::kLateFill);  // 4 came after all
  EXPECT_EQ(t.missing(), 1u);
  EXPECT_EQ(t.reordered(), 1u);
  EXPECT_EQ(t.Add(1, 5), A::kDuplicate);
  EXPECT_EQ(t.Add(1, 4), A::kDuplicate);
  EXPECT_EQ(t.Add(1, 2), A::kDuplicate);
  EXPECT_EQ(t.duplicates(), 3u);
  EXPECT_EQ(t.Add(1, 6), A::kNext);
  EXPECT_EQ(t.received(), 9u);
  // received = numbers seen once + duplicates; highest + 1 = seen once + missing
  EXPECT_EQ(t.received() - t.duplicates() + t.missing(), t.max_seq() + 1);
}

TEST(SequenceTracker, BelowTheWindowIsReorderedNotAFill) {
  SequenceTracker t;
  t.Add(1, 0);
  t.Add(1, 2);  // 1 missing
  t.Add(1, 2 + SequenceTracker::kWindow);
  EXPECT_EQ(t.missing(), 1u + SequenceTracker::kWindow - 1);
  EXPECT_EQ(t.Add(1, 1), A::kReordered);  // too old to tell: still missing
  EXPECT_EQ(t.missing(), 1u + SequenceTracker::kWindow - 1);
  // Inside the window, a fill.
  EXPECT_EQ(t.Add(1, SequenceTracker::kWindow + 1), A::kLateFill);
}

TEST(SequenceTracker, AJumpFartherThanTheWindowForgetsWhatWasSeen) {
  SequenceTracker t;
  AddAll(&t, 1, {0, 1, 2, 3});
  const std::uint64_t far = 10 * SequenceTracker::kWindow;
  EXPECT_EQ(t.Add(1, far), A::kAfterGap);
  EXPECT_EQ(t.missing(), far - 4);
  // Every number in the new window below far was skipped: a fill, not a duplicate.
  EXPECT_EQ(t.Add(1, far - 1), A::kLateFill);
  EXPECT_EQ(t.Add(1, far - SequenceTracker::kWindow + 1), A::kLateFill);
  EXPECT_EQ(t.missing(), far - 6);
}

TEST(SequenceTracker, ANewRunCountsFromItsSeqZero) {
  SequenceTracker t;
  AddAll(&t, 100, {0, 1, 2, 3});
  EXPECT_EQ(t.Add(555, 0), A::kNewRun);  // another simulator run: numbering restarts
  EXPECT_EQ(t.missing(), 0u);
  EXPECT_EQ(t.Add(555, 1), A::kNext);
  EXPECT_EQ(t.Add(9, 40), A::kNewRun);  // a run whose first 40 frames never came
  EXPECT_EQ(t.missing(), 40u);
  EXPECT_EQ(t.runs(), 3u);
  EXPECT_EQ(t.run_id(), 9u);
  EXPECT_EQ(t.first_seq(), 40u);
  // A restart at seq 0 of the next run id is a new run, not a repetition.
  EXPECT_EQ(t.Add(10, 0), A::kNewRun);
  EXPECT_EQ(t.missing(), 40u);
  EXPECT_EQ(t.Add(10, 1), A::kNext);
}

TEST(SequenceTracker, ASoakRepetitionCarriesTheNumbersOn) {
  SequenceTracker t;
  AddAll(&t, 20, {0, 1, 2, 3, 4});
  EXPECT_EQ(t.Add(21, 5), A::kNewRun);  // the next repetition, seqs carrying on
  EXPECT_EQ(t.missing(), 0u);
  EXPECT_EQ(t.Add(22, 9), A::kNewRun);  // 6, 7, 8 lost across the boundary
  EXPECT_EQ(t.missing(), 3u);
  EXPECT_EQ(t.first_seq(), 9u);
  EXPECT_EQ(t.Add(22, 8), A::kLateFill);  // cannot happen on the wire (a seq is one run's), tolerated
  // A straggler of the run before changes nothing but its count.
  EXPECT_EQ(t.Add(21, 6), A::kReordered);
  EXPECT_EQ(t.run_id(), 22u);
  EXPECT_EQ(t.Add(22, 10), A::kNext);
  EXPECT_EQ(t.runs(), 3u);
}

}  // namespace
}  // namespace xvert::rt
