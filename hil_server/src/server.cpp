#include "xvert/hil/server.hpp"

#include <sys/resource.h>

#include "downlink_path.hpp"
#include "latency_log_writer.hpp"
#include "log_lines.hpp"
#include "log_thread.hpp"
#include "server_endpoints.hpp"
#include "soak_summary.hpp"
#include "uplink_thread.hpp"
#include "xvert/rt/clock.hpp"
#include "xvert/rt/stop_signal.hpp"

namespace xvert::hil {

namespace {

double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

}  // namespace

// The threads, and what each owns (the file comment of server.hpp):
//   downlink  DDS's receive thread: DownlinkPath
//   uplink    this thread, after the set-up: UplinkThread (and its
//             UplinkPath, LinkSession, MissingReplyPolicy, statistics)
//   log       LogThread: the log lines and the latency log
//   telemetry TelemetryPublisher's (made by UplinkThread): the FC's
//             telemetry to DDS
// They hand over through SPSC queues only, made here before any of them
// runs; every part outlives the threads that use it.
ServerResult RunServer(const ServerOptions& o, const std::atomic<bool>* stop) {
  ServerResult res;
  const std::int64_t t_start = rt::MonotonicNs();
  const double cpu_start = CpuSeconds();
  rt::PinCurrentThread(o.cpu);  // every thread created from here on inherits it

  ServerEndpoints ep;
  const bool opened = ep.Open(o, &res.error);
  res.dds_priority_granted = ep.dds_priority_granted;
  if (!opened) return res;
  LatencyLogWriter latency_log;
  if (!latency_log.Open(o, &res.error)) return res;
  SoakSummary soak(o, t_start);
  if (!soak.Open(&res.error)) return res;

  LogLines lines;
  DownlinkPath downlink(*ep.fc, *ep.frames, LinkScheduling{o.fifo_priority, o.cpu});
  LogThread logger(lines, latency_log, o.log_stream ? o.log_stream : stderr);
  UplinkThread uplink(o, ep, downlink, lines, latency_log, soak);
  // The downlink from here (after the log thread was made: this thread may
  // take the first frames itself, and enter the link threads' scheduling).
  ep.frames->OnData([&downlink] { downlink.OnFrames(); });
  uplink.Run(stop, t_start);
  ep.frames->OnData({});  // returns once a frame in progress has gone out
  uplink.Finish();
  logger.Stop();

  latency_log.Close(&res);
  uplink.Close(&res);
  res.log_lines = lines.written();
  res.log_lines_dropped = lines.dropped();
  ep.FinishLink(o, &res);
  res.send_failed += downlink.sent_dropped();  // frames not sent: the uplink thread was behind
  downlink.Count(&res);
  res.wall_seconds = double(rt::MonotonicNs() - t_start) * 1e-9;
  res.cpu_seconds = CpuSeconds() - cpu_start;
  res.ok = true;
  return res;
}

}  // namespace xvert::hil
