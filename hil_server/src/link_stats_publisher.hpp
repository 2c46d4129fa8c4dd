// The link statistics, every stats_period_s (ServerOptions; after a stall
// the next is a period on, no burst of catch-up publishes) once a run has
// begun, and once at the end: a LinkStats sample on DDS (the whole
// session's counts, rejected messages of every kind, the jitter, the round
// trip's summary of the window since the previous sample and of the whole
// session, the FC's and the network's, the server's own time) and, unless
// quiet (progress), the same counts as one live status line on stderr:
//   [hil] frames N  on time N  late N  lost N  dup N  ooo N  rejected N  reboots N  rtt p50 X us p99 X us  jitter X us
// with the window's round trip.
//
// Threads: the uplink thread only.
#pragma once

#include <cstdint>

#include "link_session.hpp"
#include "server_time.hpp"
#include "xvert/dds/participant.hpp"
#include "xvert/rt/latency_histogram.hpp"
#include "xvert_msgs.h"

namespace xvert::hil {

class LinkStatsPublisher {
 public:
  LinkStatsPublisher(dds::Writer<msg::LinkStats>& writer, double period_s, bool progress)
      : writer_(writer), period_ns_(static_cast<std::int64_t>(period_s * 1e9)), progress_(progress) {}

  // The first publication is a period after now_ns.
  void Start(std::int64_t now_ns) { next_ns_ = now_ns + period_ns_; }
  std::int64_t next_due_ns() const { return next_ns_; }
  // True when one is due at now_ns; the next is then a period on.
  bool Due(std::int64_t now_ns);

  // A frame's first reply's round trip, for the window.
  void RecordRtt(std::int64_t rtt_ns) { rtt_window_.Record(rtt_ns); }
  // Publishes (and prints) one; rejected: every message dropped before it
  // reached the classification. Starts the next window.
  void Publish(const LinkSession& session, std::uint64_t rejected, const ServerTime& server_time);

 private:
  dds::Writer<msg::LinkStats>& writer_;
  const std::int64_t period_ns_;
  const bool progress_;
  std::int64_t next_ns_ = 0;
  rt::LatencyHistogram rtt_window_;
};

}  // namespace xvert::hil
