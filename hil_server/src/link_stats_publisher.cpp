#include "link_stats_publisher.hpp"

#include <cinttypes>
#include <cstdio>

#include "xvert/dds/latency_summary.hpp"

namespace xvert::hil {

namespace {

void PrintStatusLine(const msg::LinkStats& m, std::uint64_t rejected, const rt::LatencySummary& w, double jitter_ns) {
  std::fprintf(stderr,
               "[hil] frames %" PRIu64 "  on time %" PRIu64 "  late %" PRIu64 "  lost %" PRIu64 "  dup %" PRIu64
               "  ooo %" PRIu64 "  rejected %" PRIu64 "  reboots %" PRIu64 "  rtt p50 %.0f us p99 %.0f us  jitter %.1f us\n",
               m.frames_sent(), m.replies_on_time(), m.replies_late(), m.replies_lost(), m.replies_duplicate(),
               m.replies_out_of_order(), rejected, m.fc_reboots(), double(w.p50_ns) * 1e-3,
               double(w.p99_ns) * 1e-3, jitter_ns * 1e-3);
}

}  // namespace

bool LinkStatsPublisher::Due(std::int64_t now_ns) {
  if (now_ns < next_ns_) return false;
  next_ns_ = now_ns + period_ns_;  // after a stall, no burst of catch-up publishes
  return true;
}

void LinkStatsPublisher::Publish(const LinkSession& session, std::uint64_t rejected, const ServerTime& server_time) {
  const LinkCounters t = session.totals();
  const LinkMonitor& monitor = session.monitor();
  msg::LinkStats m;
  m.run_id(session.run_id());
  m.frames_sent(t.frames_sent);
  m.replies_on_time(t.on_time);
  m.replies_late(t.late);
  m.replies_lost(t.lost);
  m.replies_duplicate(t.duplicate);
  m.replies_out_of_order(t.out_of_order);
  m.rejected_packets(rejected);
  m.fc_reboots(t.reboots);
  m.jitter_ns(monitor.jitter_ns());
  m.rtt_window(dds::ToMsg(rtt_window_.Summary()));
  m.rtt_total(dds::ToMsg(session.rtt_total().Summary()));
  m.fc_proc_total(dds::ToMsg(session.fc_total().Summary()));
  m.network_total(dds::ToMsg(session.network_total().Summary()));
  m.server_downlink_total(dds::ToMsg(server_time.downlink().Summary()));
  m.server_uplink_total(dds::ToMsg(server_time.uplink().Summary()));
  writer_.Write(m);
  if (progress_) PrintStatusLine(m, rejected, rtt_window_.Summary(), monitor.jitter_ns());
  rtt_window_.Reset();
}

}  // namespace xvert::hil
