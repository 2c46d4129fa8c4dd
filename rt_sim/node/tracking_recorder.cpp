#include "tracking_recorder.hpp"

#include <algorithm>

namespace xvert::sim::node {

TrackingRecorder::TrackingRecorder(const RtLoop& loop, const NodeOptions& o)
    : repeat_(loop.simulator().repeats()),
      rep_steps_(static_cast<std::uint64_t>(loop.simulator().repetition_steps())),
      n_steps_(static_cast<size_t>(repeat_ ? loop.simulator().repetition_steps() : loop.total_steps())),
      dt_s_(o.loop.sim.dt_s),
      metric_start_s_(o.loop.sim.maneuver.metric_start_s),
      metric_end_s_(o.loop.sim.maneuver.metric_end_s),
      flight_from_s_(loop.simulator().maneuver().ClimbEndTime()),
      flight_to_s_(o.loop.sim.maneuver.landing_time_s) {
  t_.reserve(n_steps_);
  q_.reserve(n_steps_);
  q_ref_.reserve(n_steps_);
  u_.reserve(n_steps_);
}

void TrackingRecorder::Prefault() {
  if (!repeat_) return;
  t_.resize(n_steps_);
  q_.resize(n_steps_);
  q_ref_.resize(n_steps_);
  u_.resize(n_steps_);
  (void)Compute();
  Clear();
}

bool TrackingRecorder::Add(const StatePod& s, RepetitionEnd* end) {
  const std::uint64_t k_rep = repeat_ ? s.seq % rep_steps_ : s.seq;  // the step within its repetition
  if (k_rep != t_.size()) gap_ = true;  // a ground-truth sample was lost
  const double t_step = repeat_ ? double(k_rep) * dt_s_ : s.sim_time_s - dt_s_;
  if (t_.size() < n_steps_ && !gap_) {
    t_.push_back(t_step);
    q_.push_back(last_q_);
    q_ref_.push_back(s.q_ref);
    u_.push_back({double(s.u_att[0]), double(s.u_att[1]), double(s.u_att[2])});
  }
  last_q_ = s.q;
  if (t_step >= flight_from_s_ && t_step <= flight_to_s_ && s.contacts > 0) touched_ = true;
  if (!repeat_ || k_rep != rep_steps_ - 1) return false;
  EndRepetition(end);
  return true;
}

void TrackingRecorder::EndRepetition(RepetitionEnd* end) {
  end->valid = Covered();
  end->metrics = TrackingMetrics{};
  if (end->valid) {
    const TrackingMetrics m = Compute();
    end->metrics = m;
    ++reps_.valid;
    reps_.rms_q_mean_sum += m.rms_q_mean;
    reps_.mu_mean_sum += m.mu_mean;
    reps_.rms_q_mean_worst = std::max(reps_.rms_q_mean_worst, m.rms_q_mean);
    reps_.mu_mean_worst = std::max(reps_.mu_mean_worst, m.mu_mean);
    reps_.last = m;
  }
  end->touched = touched_;
  if (touched_) ++reps_.ground_contact;
  ++reps_.completed;
  end->index = reps_.completed;
  // A fresh record (the vectors keep their capacity).
  Clear();
  gap_ = false;
  touched_ = false;
}

void TrackingRecorder::Finish(NodeResult* r) {
  if (!repeat_ && Covered()) {
    r->metrics = Compute();
    r->metrics_valid = true;
  }
  r->touched_ground_in_flight = touched_;
  r->repetitions = reps_;
}

bool TrackingRecorder::Covered() const { return !gap_ && !t_.empty() && t_.back() >= metric_end_s_ - 1e-9; }

TrackingMetrics TrackingRecorder::Compute() const {
  return ComputeMetrics(t_, q_, q_ref_, u_, metric_start_s_, metric_end_s_);
}

void TrackingRecorder::Clear() {
  t_.clear();
  q_.clear();
  q_ref_.clear();
  u_.clear();
}

}  // namespace xvert::sim::node
