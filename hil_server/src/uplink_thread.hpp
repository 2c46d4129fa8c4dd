// The uplink thread: the thread that called RunServer, once the set-up is
// done and the downlink runs. It owns the classification of the exchanges
// (LinkSession) and everything that follows from a reply or from the
// clock, in this order, round after round until stopped:
//
//   wait     for a reply, or until something is due: a frame's loss
//            deadline, the missing-reply policy, the statistics, a soak
//            summary; at the latest after max_wait (lost_after / 4, within
//            1 ms .. 20 ms), so that the frames sent meanwhile are known
//            (their loss deadlines lie lost_after ahead) and a stop request
//            is seen. Not a 1 ms poll: at 200 Hz the replies wake the
//            thread, and it sleeps between them.
//   drain    the frames the downlink announced (a new run id starts a new
//            run here) and its times; again before each message received
//   receive  every message the FC link holds, through the UplinkPath
//   then     the rejected sources newly seen, the missing-reply policy, the
//            frames now lost (a latency-log row each), link statistics,
//            a soak summary
//
// At the end: Finish once the downlink stopped (its last frames, the last
// statistics); Close once the log thread has written every row (the final
// soak summary, then the results).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "command_publisher.hpp"
#include "downlink_path.hpp"
#include "latency_log_writer.hpp"
#include "link_session.hpp"
#include "link_stats_publisher.hpp"
#include "log_lines.hpp"
#include "missing_reply_policy.hpp"
#include "server_endpoints.hpp"
#include "server_time.hpp"
#include "soak_summary.hpp"
#include "uplink_path.hpp"
#include "xvert/hil/server.hpp"

namespace xvert::hil {

class UplinkThread {
 public:
  UplinkThread(const ServerOptions& o, ServerEndpoints& ep, DownlinkPath& downlink, LogLines& lines,
               LatencyLogWriter& rows, SoakSummary& soak);

  // Enters the link threads' scheduling, then serves until *stop (may be
  // null) or o.duration_s after start_ns.
  void Run(const std::atomic<bool>* stop, std::int64_t start_ns);
  void Finish();
  // The final summary, then this thread's results into r (the link's
  // classification, the server's time, rejections, commands, summaries,
  // the link threads' placement); leaves SCHED_FIFO.
  void Close(ServerResult* r);

 private:
  bool ShouldStop(const std::atomic<bool>* stop, std::int64_t start_ns) const;
  void Wait(std::int64_t max_wait_ns);
  void DrainSent();
  void OnClock(std::int64_t now_ns);
  void PublishStats();
  void WriteSummary(bool final_window);

  const ServerOptions& o_;
  FcLink& fc_;
  DownlinkPath& downlink_;
  LogLines& lines_;
  LatencyLogWriter& rows_;
  SoakSummary& soak_;
  LinkSession session_;
  CommandPublisher commands_;
  ServerTime time_;
  LinkStatsPublisher stats_;
  TelemetryPublisher telemetry_;  // its thread made here, before Run enters SCHED_FIFO
  MissingReplyPolicy policy_;
  UplinkPath uplink_;
  std::string placement_;
};

}  // namespace xvert::hil
