// The tracking metrics (62)-(63) of the flight from its ground truth, as
// the publisher thread takes it: of the whole run, or of each repetition of
// a repeating maneuver (each a new flight, with its own record; their
// totals in RepetitionStats). The record is bounded by the run's length, or
// by one repetition: reserved at construction, its capacity kept from one
// repetition to the next, so that nothing is allocated after the first.
//
// The sample of step k pairs the attitude before the step with the
// reference of frame k itself, and the time of the step within its
// repetition (the run's own time when the maneuver does not repeat),
// exactly as the batch loop has them: the state after step k against the
// reference of step k + 1 would be off by one. A lost ground-truth sample
// (a gap in seq) leaves the flight without metrics. Ground contact between
// the end of the climb and the landing is contact in flight.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "node.hpp"

namespace xvert::sim::node {

class TrackingRecorder {
 public:
  TrackingRecorder(const RtLoop& loop, const NodeOptions& o);

  // From the thread that calls Add: ComputeMetrics' own buffers are
  // faulted in now, from that thread's heap, not at the end of the first
  // repetition; after warm-up the resident size stays flat.
  void Prefault();

  // A repetition flown to its end.
  struct RepetitionEnd {
    std::uint64_t index = 0;  // 1, 2, ...
    bool valid = false;       // with its metrics
    TrackingMetrics metrics;
    bool touched = false;     // ground contact in flight
  };
  // The ground truth after step s.seq; true when it ends a repetition
  // (*end then says how it went).
  bool Add(const StatePod& s, RepetitionEnd* end);

  const RepetitionStats& repetitions() const { return reps_; }
  // The run's metrics (a maneuver that does not repeat, when the record
  // covers the metric window) and the repetitions, into *r.
  void Finish(NodeResult* r);

 private:
  // The record covers the metric window, without a gap.
  bool Covered() const;
  TrackingMetrics Compute() const;
  void EndRepetition(RepetitionEnd* end);
  void Clear();

  const bool repeat_;
  const std::uint64_t rep_steps_;
  const std::size_t n_steps_;
  const double dt_s_;
  const double metric_start_s_, metric_end_s_;
  const double flight_from_s_, flight_to_s_;
  std::vector<double> t_;
  std::vector<std::array<double, 4>> q_, q_ref_;
  std::vector<std::array<double, 3>> u_;
  std::array<double, 4> last_q_{M_SQRT1_2, 0.0, M_SQRT1_2, 0.0};  // resting on the tail
  bool touched_ = false;
  bool gap_ = false;
  RepetitionStats reps_;
};

}  // namespace xvert::sim::node
