// The classification of the exchanges over the whole session (LinkMonitor,
// link_monitor.hpp): one monitor per simulator run, the finished runs'
// counters and histograms summed.
//
// A new run id in the frames sent starts a new run with its statistics
// afresh. The previous run's frames can no longer be answered: they are
// settled (lost, without a failsafe or a latency-log row: that run is over)
// and its statistics kept.
//
//   totals()        counters of every run so far, the current one's included
//   *_total()       likewise, the histograms
//
// Threads: the uplink thread only (it owns the monitor).
#pragma once

#include <cstdint>
#include <memory>

#include "xvert/hil/link_monitor.hpp"
#include "xvert/hil/server.hpp"
#include "xvert/rt/latency_histogram.hpp"

namespace xvert::hil {

class LinkSession {
 public:
  explicit LinkSession(const LinkMonitorConfig& c) : cfg_(c), monitor_(std::make_unique<LinkMonitor>(c)) {}

  // Frame seq of run run_id went out at send_ns. True when it began a new
  // run after another, whose id is then in *previous.
  bool OnSent(std::uint32_t run_id, std::uint32_t seq, std::int64_t send_ns, std::uint32_t* previous);

  LinkMonitor& monitor() { return *monitor_; }
  const LinkMonitor& monitor() const { return *monitor_; }
  bool have_run() const { return have_run_; }
  std::uint32_t run_id() const { return run_id_; }  // the current run (0 before the first)
  std::uint64_t runs() const { return runs_; }

  LinkCounters totals() const;
  rt::LatencyHistogram rtt_total() const;
  rt::LatencyHistogram fc_total() const;
  rt::LatencyHistogram network_total() const;

  // Ends the session: the current run joins the finished ones, and the
  // whole session's counters, jitter (the current run's) and summaries go
  // into r (link, jitter_ns, rtt, fc_time, network, runs). Once, at the end.
  void Close(ServerResult* r);

 private:
  LinkMonitorConfig cfg_;
  std::unique_ptr<LinkMonitor> monitor_;
  LinkCounters previous_runs_{};
  rt::LatencyHistogram rtt_all_, fc_all_, network_all_;  // the finished runs'
  std::uint32_t run_id_ = 0;
  bool have_run_ = false;
  std::uint64_t runs_ = 0;
};

}  // namespace xvert::hil
