#include "link_session.hpp"

namespace xvert::hil {

bool LinkSession::OnSent(std::uint32_t run_id, std::uint32_t seq, std::int64_t send_ns, std::uint32_t* previous) {
  bool ended_one = false;
  if (!have_run_ || run_id != run_id_) {
    // A new simulator run: start its statistics afresh.
    if (have_run_) {
      // The previous run's frames can no longer be answered: settle them
      // (lost, no failsafe: that run is over), and keep its statistics.
      monitor_->Expire(INT64_MAX, [](std::uint32_t) {});
      previous_runs_ += monitor_->counters();
      rtt_all_.Merge(monitor_->rtt());
      fc_all_.Merge(monitor_->fc_time());
      network_all_.Merge(monitor_->network());
      *previous = run_id_;
      ended_one = true;
    }
    monitor_ = std::make_unique<LinkMonitor>(cfg_);
    run_id_ = run_id;
    have_run_ = true;
    ++runs_;
  }
  monitor_->OnSent(seq, send_ns);
  return ended_one;
}

LinkCounters LinkSession::totals() const {
  LinkCounters t = previous_runs_;
  t += monitor_->counters();
  return t;
}

namespace {

rt::LatencyHistogram Merged(const rt::LatencyHistogram& finished, const rt::LatencyHistogram& current) {
  rt::LatencyHistogram h = finished;
  h.Merge(current);
  return h;
}

}  // namespace

rt::LatencyHistogram LinkSession::rtt_total() const { return Merged(rtt_all_, monitor_->rtt()); }
rt::LatencyHistogram LinkSession::fc_total() const { return Merged(fc_all_, monitor_->fc_time()); }
rt::LatencyHistogram LinkSession::network_total() const { return Merged(network_all_, monitor_->network()); }

void LinkSession::Close(ServerResult* r) {
  previous_runs_ += monitor_->counters();
  r->link = previous_runs_;
  r->jitter_ns = monitor_->jitter_ns();
  rtt_all_.Merge(monitor_->rtt());
  fc_all_.Merge(monitor_->fc_time());
  network_all_.Merge(monitor_->network());
  r->rtt = rtt_all_.Summary();
  r->fc_time = fc_all_.Summary();
  r->network = network_all_.Summary();
  r->runs = runs_;
}

}  // namespace xvert::hil
