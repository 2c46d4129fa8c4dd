#include "xvert/hil/server.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <memory>
#include <sstream>
#include <thread>

#include "xvert/msg/topics.hpp"
#include "xvert/rt/clock.hpp"
#include "xvert/rt/process_memory.hpp"
#include "xvert/rt/realtime.hpp"
#include "xvert/rt/rotating_file.hpp"
#include "xvert/rt/stop_signal.hpp"
#include "xvert/rt/run_metadata.hpp"
#include "xvert/rt/spsc_queue.hpp"
#include "xvert/hil/report_text.hpp"
#include "xvert_msgs.h"

namespace xvert::hil {

const char* ToString(MissingPolicy p) {
  switch (p) {
    case MissingPolicy::kHold: return "hold";
    case MissingPolicy::kHover: return "hover";
    case MissingPolicy::kCut: return "cut";
  }
  return "?";
}

bool ParsePolicy(const std::string& s, MissingPolicy* p) {
  if (s == "hold") *p = MissingPolicy::kHold;
  else if (s == "hover") *p = MissingPolicy::kHover;
  else if (s == "cut") *p = MissingPolicy::kCut;
  else return false;
  return true;
}

namespace {

using std::chrono::milliseconds;

// Downlink thread -> uplink thread: a frame about to go out.
struct SentRecord {
  std::uint32_t run_id;
  std::uint32_t seq;
  std::int64_t send_ns;        // server clock, also on the wire
  std::int64_t frame_mono_ns;  // the simulator's send time of the frame
};

// Uplink thread -> log thread: one exchange.
struct LogRecord {
  std::uint32_t run_id;
  std::uint32_t seq;
  std::int64_t send_ns;
  std::int64_t rx_ns;  // 0 when lost
  std::int64_t rtt_ns;
  std::int64_t fc_ns;
  std::int64_t network_ns;
  std::uint32_t boot_id;
  std::uint8_t cls;    // ReplyClass, or kLostClass
  bool out_of_order;
  bool kernel_timestamp;
};
constexpr std::uint8_t kLostClass = 0xff;


double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

msg::LatencySummary ToMsg(const rt::LatencySummary& s) {
  msg::LatencySummary m;
  m.count(s.count);
  m.min_ns(s.min_ns);
  m.p50_ns(s.p50_ns);
  m.p90_ns(s.p90_ns);
  m.p99_ns(s.p99_ns);
  m.p999_ns(s.p999_ns);
  m.max_ns(s.max_ns);
  return m;
}

// A log line, formatted on a real-time thread and written by the log thread.
struct LogLine {
  char text[240];
};

// Bad input: the first kLoggedPerReason rejections of each reason are
// logged, then one note says that further ones are not (they are counted).
constexpr std::uint64_t kLoggedPerReason = 5;

// The reasons the server logs rejections by: every DecodeError, then these.
constexpr std::size_t kReasonWrongRun = link::kDecodeErrorCount;
constexpr std::size_t kReasonUnknown = link::kDecodeErrorCount + 1;
constexpr std::size_t kReasonCount = link::kDecodeErrorCount + 2;
const char* ReasonName(std::size_t r) {
  if (r == kReasonWrongRun) return "wrong run";
  if (r == kReasonUnknown) return "unknown";
  return link::ToString(static_cast<link::DecodeError>(r));
}

}  // namespace

ServerResult RunServer(const ServerOptions& o, const std::atomic<bool>* stop) {
  ServerResult res;
  const std::int64_t t_start = rt::MonotonicNs();
  const double cpu_start = CpuSeconds();
  rt::PinCurrentThread(o.cpu);  // every thread created from here on inherits it

  std::string err;
  FcLinkConfig link_cfg;
  link_cfg.transport = o.transport;
  link_cfg.udp = o.udp;
  link_cfg.can = o.can;
  link_cfg.candump_log_path = o.candump_log_path;
  std::unique_ptr<FcLink> transport = FcLink::Open(link_cfg, &err);
  if (!transport) {
    res.error = "FC link: " + err;
    return res;
  }
  // Fast DDS's threads inherit this thread's scheduling while the
  // participant and its endpoints are made (rt::ScopedFifo).
  auto dds_fifo = std::make_unique<rt::ScopedFifo>(o.dds_priority);
  res.dds_priority_granted = o.dds_priority > 0 && dds_fifo->granted();
  auto participant = dds::Participant::Create(o.dds, &err);
  if (!participant) {
    res.error = "DDS participant: " + err;
    return res;
  }
  const dds::Qos stream_qos = o.reliable_streams ? dds::Qos::kLockstep : dds::Qos::kPeriodic;
  auto frames = participant->MakeReader<msg::SensorFrame>(msg::topic::kSensorFrame, stream_qos, &err);
  auto commands =
      frames ? participant->MakeWriter<msg::ActuatorCommand>(msg::topic::kActuatorCommand, stream_qos, &err)
             : nullptr;
  auto telemetry =
      commands ? participant->MakeWriter<msg::FcTelemetry>(msg::topic::kFcTelemetry, dds::Qos::kPeriodic, &err)
               : nullptr;
  auto link_stats =
      telemetry ? participant->MakeWriter<msg::LinkStats>(msg::topic::kLinkStats, dds::Qos::kStats, &err) : nullptr;
  if (!link_stats) {
    res.error = "DDS endpoints: " + err;
    return res;
  }
  dds_fifo.reset();
  rt::RotatingFile log;
  if (!o.latency_log_path.empty()) {
    // One comment line of metadata, then the header (readers that take '#'
    // as a comment, e.g. pandas' comment='#', skip the first); every rotated
    // file starts with both.
    char meta[512];
    std::snprintf(meta, sizeof meta, "# xvert latency log v1; rig %s; partition %s; rate_hz %g; late_ms %g; lost_ms %g\n",
                  o.rig_name.empty() ? "-" : o.rig_name.c_str(), o.dds.partition.c_str(), o.rate_hz,
                  double(o.monitor.late_after_ns) * 1e-6, double(o.monitor.lost_after_ns) * 1e-6);
    rt::RotatingFile::Options lo;
    lo.path = o.latency_log_path;
    lo.max_bytes = o.latency_log_max_bytes;
    lo.max_age_s = o.latency_log_max_age_s;
    lo.keep = o.latency_log_keep;
    lo.preamble = std::string(meta) +
                  "run_id,seq,send_ns,rx_ns,rtt_ns,fc_ns,network_ns,class,out_of_order,boot_id,kernel_timestamp\n";
    if (!log.Open(lo, &err)) {
      res.error = err;
      return res;
    }
  }
  std::FILE* summary_jsonl = nullptr;
  if (o.summary_every_s > 0.0 && !o.summary_jsonl_path.empty()) {
    summary_jsonl = std::fopen(o.summary_jsonl_path.c_str(), "w");
    if (!summary_jsonl) {
      res.error = o.summary_jsonl_path + ": cannot open for writing";
      return res;
    }
  }

  auto sent_q = std::make_unique<rt::SpscQueue<SentRecord, 8192>>();
  auto log_q = std::make_unique<rt::SpscQueue<LogRecord, 16384>>();
  // Downlink thread -> uplink thread: each frame's server-downlink time,
  // and the part of it spent in sendto (the rest is the server's code).
  struct DownlinkTime {
    std::int64_t total_ns, sendto_ns;
  };
  auto downlink_time_q = std::make_unique<rt::SpscQueue<DownlinkTime, 1024>>();
  // Uplink thread -> log thread: log lines (only the uplink thread pushes).
  auto line_q = std::make_unique<rt::SpscQueue<LogLine, 256>>();
  std::uint64_t lines_dropped = 0;
  std::FILE* const log_stream = o.log_stream ? o.log_stream : stderr;
  // printf-style into a LogLine, queued for the log thread. No allocation.
  auto log_line = [&](const char* fmt, auto... args) {
    LogLine l;
    std::snprintf(l.text, sizeof l.text, fmt, args...);
    if (!line_q->Push(l)) ++lines_dropped;
  };
  auto should_stop = [&] {
    if (stop && stop->load(std::memory_order_relaxed)) return true;
    return o.duration_s > 0.0 && double(rt::MonotonicNs() - t_start) * 1e-9 >= o.duration_s;
  };

  // What the DDS hop delivered: every frame taken, and the gaps in a run's
  // sequence (frames rt_sim published that never arrived: the periodic
  // streams are best effort). Downlink thread only, but for the counters.
  std::atomic<std::uint64_t> frames_taken{0}, frames_missed{0};
  std::atomic<std::int64_t> joined_at_seq{-1};
  std::uint32_t taken_run = 0;
  std::uint64_t taken_next = 0;
  bool taken_any = false;
  auto count_taken = [&](std::uint32_t rid, std::uint64_t seq) {
    frames_taken.fetch_add(1, std::memory_order_relaxed);
    const bool new_run = !taken_any || rid != taken_run;
    // Frames this server should have taken and did not. The first frame it
    // ever takes may be in the middle of a run (a restarted server joins
    // the simulator's run where it is): the frames before it were not its
    // own, and the report says where it joined. A soak's next repetition is
    // the next run id with the seqs carrying on: a gap across the boundary
    // is missed frames. Any other new run counts from its seq 0.
    std::uint64_t missed = 0;
    if (!taken_any) {
      if (seq > 0) joined_at_seq.store(static_cast<std::int64_t>(seq), std::memory_order_relaxed);
    } else if (new_run) {
      missed = rid == taken_run + 1u && seq >= taken_next ? seq - taken_next : seq;
    } else if (seq > taken_next) {
      missed = seq - taken_next;
    }
    if (missed > 0) frames_missed.fetch_add(missed, std::memory_order_relaxed);
    if (new_run || seq >= taken_next) {
      taken_run = rid;
      taken_next = seq + 1;
      taken_any = true;
    }
  };

  // Downlink: every frame out to the FC.
  rt::LatencyHistogram dds_hop_out;
  std::uint64_t sent_dropped = 0, sensors_clamped = 0;
  // The link threads' scheduling (ServerOptions::fifo_priority): each of
  // them calls this first; the downlink thread's grant is reported.
  auto enter_link_thread = [&o]() -> std::string {
    if (o.fifo_priority <= 0) return std::string("SCHED_OTHER") + (o.cpu >= 0 ? ", cpu " + std::to_string(o.cpu) : "");
    rt::RealtimeRequest req;
    req.priority = o.fifo_priority;
    req.cpu = o.cpu;
    req.lock_memory = false;
    req.prefault_stack_bytes = 64 * 1024;
    const rt::RealtimeGrant g = rt::EnterRealtime(req);
    std::string p = g.fifo ? "SCHED_FIFO " + std::to_string(g.priority) : std::string("SCHED_OTHER");
    if (g.pinned) p += ", cpu " + std::to_string(g.cpu);
    if (!g.note.empty()) p += " (" + g.note + ")";
    return p;
  };
  // The downlink runs on DDS's own receive thread (Reader::OnData): the
  // frame goes out to the FC from the thread that received it, one thread
  // hop and one wake-up less per frame than a thread waiting on the reader.
  // That thread enters the link threads' scheduling on its first frame (a
  // second receive thread, e.g. UDP beside shared memory, on its own).
  std::string downlink_placement;
  std::array<pthread_t, 4> downlink_threads{};
  std::size_t downlink_thread_count = 0;
  msg::SensorFrame f;
  std::array<std::uint8_t, link::kDownlinkSize> buf{};
  auto on_frames = [&] {
    const pthread_t self = pthread_self();
    bool known = false;
    for (std::size_t i = 0; i < downlink_thread_count; ++i) known = known || pthread_equal(downlink_threads[i], self);
    if (!known && downlink_thread_count < downlink_threads.size()) {
      downlink_threads[downlink_thread_count++] = self;
      const std::string p = enter_link_thread();
      if (downlink_placement.empty()) downlink_placement = p;
    }
    while (frames->Take(&f)) {
      const std::int64_t taken_ns = rt::MonotonicNs();  // the reader handed the sample over
      count_taken(f.run_id(), f.seq());
      dds_hop_out.Record(taken_ns - static_cast<std::int64_t>(f.send_mono_ns()));
      link::Downlink d{};
      d.flags = f.sonar_timeout() ? 1u : 0u;
      d.run_id = f.run_id();
      d.seq = static_cast<std::uint32_t>(f.seq());
      // The sensors saturate where the wire format's ranges end (a noisy
      // sonar just above the ground can read slightly negative; a hard
      // ground contact can exceed 16 g): clamp as the real sensors would,
      // and count it, rather than send a frame the FC must reject.
      bool clamped = false;
      auto clamp = [&clamped](float v, float lo, float hi) {
        const float c = v < lo ? lo : (v > hi ? hi : v);
        clamped = clamped || c != v;
        return c;
      };
      for (int i = 0; i < 3; ++i) {
        d.acc_mps2[i] = clamp(f.acc_mps2()[static_cast<size_t>(i)], -link::kAccLimitMps2, link::kAccLimitMps2);
        d.gyr_radps[i] = clamp(f.gyr_radps()[static_cast<size_t>(i)], -link::kGyrLimitRadps, link::kGyrLimitRadps);
        d.w_ref_radps[i] = f.w_ref_radps()[static_cast<size_t>(i)];
      }
      d.sonar_m = clamp(f.sonar_m(), link::kSonarMinM, link::kSonarMaxM);
      if (clamped) ++sensors_clamped;
      d.u_ref_mps = f.u_ref_mps();
      d.pd_ref_m = f.pd_ref_m();
      for (int i = 0; i < 4; ++i) d.q_ref[i] = f.q_ref()[static_cast<size_t>(i)];
      d.send_time_ns = static_cast<std::uint64_t>(rt::MonotonicNs());
      const std::size_t n = link::EncodeDownlink(d, buf.data(), buf.size());
      // Announce the frame before it goes out, so that its reply can never
      // be seen before the frame is.
      if (!sent_q->Push({d.run_id, d.seq, static_cast<std::int64_t>(d.send_time_ns),
                         static_cast<std::int64_t>(f.send_mono_ns())})) {
        ++sent_dropped;
        continue;
      }
      const std::int64_t send_ns = rt::MonotonicNs();
      if (transport->Send(buf.data(), n, d.seq)) {
        // Dropped (not blocked) if the uplink thread is behind: the
        // distribution then misses a sample, the link goes on.
        const std::int64_t sent_ns = rt::MonotonicNs();
        (void)downlink_time_q->Push({sent_ns - taken_ns, sent_ns - send_ns});
      }
    }
  };

  // Log writer.
  std::atomic<std::uint64_t> log_rows{0}, log_rotations{0}, log_lines{0};
  std::atomic<bool> uplink_done{false};  // no more log lines after this
  std::thread logger([&] {
    LogRecord r;
    LogLine line;
    char row[256];
    for (;;) {
      const bool finishing = uplink_done.load(std::memory_order_acquire);
      bool any = false;
      while (line_q->Pop(&line)) {
        any = true;
        std::fputs(line.text, log_stream);
        std::fputc('\n', log_stream);
        log_lines.fetch_add(1, std::memory_order_relaxed);
      }
      if (any) std::fflush(log_stream);
      while (log_q->Pop(&r)) {
        any = true;
        if (!log.is_open()) continue;
        const char* cls = r.cls == kLostClass ? "lost" : ToString(static_cast<ReplyClass>(r.cls));
        const int n = std::snprintf(row, sizeof row, "%u,%u,%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64
                                    ",%s,%d,%u,%d\n", r.run_id, r.seq, r.send_ns, r.rx_ns, r.rtt_ns, r.fc_ns,
                                    r.network_ns, cls, r.out_of_order ? 1 : 0, r.boot_id, r.kernel_timestamp ? 1 : 0);
        if (n > 0 && log.Write(row, std::min(sizeof row - 1, static_cast<std::size_t>(n)))) {
          log_rows.fetch_add(1, std::memory_order_relaxed);
        } else if (log.records_lost() == 1) {
          // Said once, live (this thread writes the log stream itself); the
          // report and the exit status say the rest.
          std::fprintf(log_stream, "[hil] latency log: ROWS ARE BEING LOST: %s\n", log.last_error().c_str());
          std::fflush(log_stream);
        }
        log_rotations.store(log.rotations(), std::memory_order_relaxed);
      }
      if (finishing && !any) break;
      if (!any) std::this_thread::sleep_for(milliseconds(20));
    }
  });

  // Uplink: replies, classification, commands, statistics. This thread owns
  // the monitor.
  auto monitor = std::make_unique<LinkMonitor>(o.monitor);
  LinkCounters previous_runs{};
  rt::LatencyHistogram rtt_all, fc_all, network_all, rtt_window;
  // The server's time, whole session, and its parts: the server's code, the
  // kernel's sendto, the reply's delivery and wake-up, DDS's write.
  rt::LatencyHistogram server_downlink, server_uplink, downlink_code, downlink_sendto, uplink_wake, uplink_code,
      uplink_write;
  // Rejections logged so far, by reason (ReasonName); across runs.
  std::array<std::uint64_t, kReasonCount> rejections_seen{};
  auto log_rejection = [&](std::size_t reason, const char* fmt, auto... args) {
    const std::uint64_t n = ++rejections_seen[reason];
    if (n > kLoggedPerReason) return;
    log_line(fmt, args...);
    if (n == kLoggedPerReason)
      log_line("[hil] further %s rejections not logged (counted in the report)", ReasonName(reason));
  };
  std::uint32_t run_id = 0;
  bool have_run = false;
  std::array<std::int64_t, LinkMonitor::kWindow> frame_mono{};
  std::array<std::uint32_t, LinkMonitor::kWindow> frame_mono_seq{};
  // The samples are made once and reused: constructing a generated type
  // re-registers every type object of the IDL (fastddsgen 2.x puts
  // registerxvert_msgsTypes() in each constructor), map look-ups by string
  // that cost more than the write itself.
  msg::ActuatorCommand command_msg;
  msg::FcTelemetry telemetry_msg;
  auto publish_command = [&](std::uint32_t rid, std::uint32_t seq, msg::CommandSource src, float dr, float dl,
                             float tr, float tl) {
    command_msg.run_id(rid);
    command_msg.frame_seq(seq);
    const size_t slot = seq % LinkMonitor::kWindow;
    command_msg.frame_send_mono_ns(frame_mono_seq[slot] == seq ? static_cast<std::uint64_t>(frame_mono[slot]) : 0);
    command_msg.source(src);
    command_msg.delta_right_rad(dr);
    command_msg.delta_left_rad(dl);
    command_msg.tau_right(tr);
    command_msg.tau_left(tl);
    command_msg.delta_a_rad(0.5f * (dr - dl));
    command_msg.delta_e_rad(0.5f * (dr + dl));
    command_msg.tau_r(0.5f * (tr - tl));
    command_msg.tau_t(0.5f * (tr + tl));
    command_msg.send_mono_ns(static_cast<std::uint64_t>(rt::MonotonicNs()));
    if (commands->Write(command_msg)) ++res.commands_published;
  };
  auto drain_sent = [&] {
    SentRecord s;
    while (sent_q->Pop(&s)) {
      if (!have_run || s.run_id != run_id) {
        // A new simulator run: start its statistics afresh.
        if (have_run) {
          // The previous run's frames can no longer be answered: settle them
          // (lost, no failsafe: that run is over), and keep its statistics.
          monitor->Expire(INT64_MAX, [](std::uint32_t) {});
          previous_runs += monitor->counters();
          rtt_all.Merge(monitor->rtt());
          fc_all.Merge(monitor->fc_time());
          network_all.Merge(monitor->network());
          log_line("[hil] new simulator run %u (previous %u)", s.run_id, run_id);
        }
        monitor = std::make_unique<LinkMonitor>(o.monitor);
        run_id = s.run_id;
        have_run = true;
        ++res.runs;
      }
      monitor->OnSent(s.seq, s.send_ns);
      frame_mono[s.seq % LinkMonitor::kWindow] = s.frame_mono_ns;
      frame_mono_seq[s.seq % LinkMonitor::kWindow] = s.seq;
    }
    DownlinkTime dl{};
    while (downlink_time_q->Pop(&dl)) {
      server_downlink.Record(dl.total_ns);
      downlink_code.Record(dl.total_ns - dl.sendto_ns);
      downlink_sendto.Record(dl.sendto_ns);
    }
  };
  auto publish_stats = [&] {
    const LinkCounters& c = monitor->counters();
    msg::LinkStats m;
    m.run_id(run_id);
    m.frames_sent(previous_runs.frames_sent + c.frames_sent);
    m.replies_on_time(previous_runs.on_time + c.on_time);
    m.replies_late(previous_runs.late + c.late);
    m.replies_lost(previous_runs.lost + c.lost);
    m.replies_duplicate(previous_runs.duplicate + c.duplicate);
    m.replies_out_of_order(previous_runs.out_of_order + c.out_of_order);
    std::uint64_t rejected = transport->counters().rejected() + res.wrong_run;
    for (auto e : res.decode_errors) rejected += e;
    m.rejected_packets(rejected);
    m.fc_reboots(previous_runs.reboots + c.reboots);
    m.jitter_ns(monitor->jitter_ns());
    rt::LatencyHistogram rtt_total = rtt_all;
    rtt_total.Merge(monitor->rtt());
    rt::LatencyHistogram fc_total = fc_all;
    fc_total.Merge(monitor->fc_time());
    rt::LatencyHistogram net_total = network_all;
    net_total.Merge(monitor->network());
    m.rtt_window(ToMsg(rtt_window.Summary()));
    m.rtt_total(ToMsg(rtt_total.Summary()));
    m.fc_proc_total(ToMsg(fc_total.Summary()));
    m.network_total(ToMsg(net_total.Summary()));
    m.server_downlink_total(ToMsg(server_downlink.Summary()));
    m.server_uplink_total(ToMsg(server_uplink.Summary()));
    link_stats->Write(m);
    if (o.progress) {
      const rt::LatencySummary w = rtt_window.Summary();
      std::fprintf(stderr,
                   "[hil] frames %" PRIu64 "  on time %" PRIu64 "  late %" PRIu64 "  lost %" PRIu64 "  dup %" PRIu64
                   "  ooo %" PRIu64 "  rejected %" PRIu64 "  reboots %" PRIu64 "  rtt p50 %.0f us p99 %.0f us  jitter %.1f us\n",
                   m.frames_sent(), m.replies_on_time(), m.replies_late(), m.replies_lost(), m.replies_duplicate(),
                   m.replies_out_of_order(), rejected, m.fc_reboots(), double(w.p50_ns) * 1e-3,
                   double(w.p99_ns) * 1e-3, monitor->jitter_ns() * 1e-3);
    }
    rtt_window.Reset();
  };

  // Soak summaries: the window since the previous one beside the whole run.
  rt::LatencyHistogram rtt_summary;
  const auto summary_period_ns = static_cast<std::int64_t>(o.summary_every_s * 1e9);
  std::int64_t next_summary = t_start + summary_period_ns, last_summary = t_start;
  LinkCounters summary_prev{};
  std::uint64_t summary_prev_taken = 0, summary_prev_missed = 0, summary_prev_commands = 0, summary_prev_rows = 0,
                summary_prev_log_dropped = 0;
  auto write_summary = [&](bool final_window) {
    if (summary_period_ns <= 0) return;
    const std::int64_t now = rt::MonotonicNs();
    LinkCounters t = previous_runs;
    t += monitor->counters();
    const std::uint64_t taken = frames_taken.load(std::memory_order_relaxed);
    const std::uint64_t missed = frames_missed.load(std::memory_order_relaxed);
    const std::uint64_t rows = log_rows.load(std::memory_order_relaxed);
    rt::LatencyHistogram rtt_total = rtt_all;
    rtt_total.Merge(monitor->rtt());
    const rt::LatencySummary w = rtt_summary.Summary(), a = rtt_total.Summary();
    const rt::ProcessMemory mem = rt::ReadProcessMemory();
    const LinkCounters& p = summary_prev;
    std::fprintf(stderr,
                 "[hil] summary %" PRIu64 "%s: %.0f s, frames %" PRIu64 " (total %" PRIu64 "): on time %" PRIu64
                 " late %" PRIu64 " lost %" PRIu64 " (total answered %" PRIu64 " + lost %" PRIu64 " + outstanding %" PRIu64
                 " of %" PRIu64 ") | rtt [us] window p50 %.0f p99 %.0f p99.9 %.0f max %.0f, total p99 %.0f max %.0f | "
                 "jitter %.1f us | RSS %.1f MiB\n",
                 res.summaries, final_window ? " (final)" : "", double(now - last_summary) * 1e-9,
                 t.frames_sent - p.frames_sent, t.frames_sent, t.on_time - p.on_time, t.late - p.late, t.lost - p.lost,
                 t.on_time + t.late, t.lost, t.outstanding, t.frames_sent, double(w.p50_ns) * 1e-3,
                 double(w.p99_ns) * 1e-3, double(w.p999_ns) * 1e-3, double(w.max_ns) * 1e-3, double(a.p99_ns) * 1e-3,
                 double(a.max_ns) * 1e-3, monitor->jitter_ns() * 1e-3, double(mem.rss_kib) / 1024.0);
    if (summary_jsonl) {
      auto counts = [&](const LinkCounters& c, const LinkCounters& b, std::uint64_t tk, std::uint64_t ms,
                        std::uint64_t cm, std::uint64_t rw, std::uint64_t ld) {
        std::ostringstream os;
        os << "\"frames_taken\": " << tk << ", \"frames_missed\": " << ms << ", \"frames_sent\": "
           << c.frames_sent - b.frames_sent << ", \"on_time\": " << c.on_time - b.on_time << ", \"late\": "
           << c.late - b.late << ", \"lost\": " << c.lost - b.lost << ", \"duplicate\": " << c.duplicate - b.duplicate
           << ", \"out_of_order\": " << c.out_of_order - b.out_of_order << ", \"after_loss\": "
           << c.after_loss - b.after_loss << ", \"unknown\": " << c.unknown - b.unknown << ", \"reboots\": "
           << c.reboots - b.reboots << ", \"commands_published\": " << cm << ", \"log_rows\": " << rw
           << ", \"log_dropped\": " << ld;
        return os.str();
      };
      const std::uint64_t log_dropped = res.log_dropped;
      std::ostringstream os;
      os.precision(9);
      os << "{\"process\": \"hil_server\", \"type\": \"summary\", \"index\": " << res.summaries
         << ", \"final\": " << (final_window ? "true" : "false") << ", \"unix_s\": " << std::fixed
         << double(rt::RealtimeNs()) * 1e-9 << std::defaultfloat
         << ", \"elapsed_s\": " << double(now - t_start) * 1e-9 << ", \"window_s\": "
         << double(now - last_summary) * 1e-9 << ", \"rss_kib\": " << mem.rss_kib << ", \"hwm_kib\": " << mem.hwm_kib
         << ", \"jitter_ns\": " << monitor->jitter_ns() << ", \"log_rotations\": " << log_rotations.load(std::memory_order_relaxed)
         << ", \"window\": {"
         << counts(t, p, taken - summary_prev_taken, missed - summary_prev_missed,
                   res.commands_published - summary_prev_commands, rows - summary_prev_rows,
                   log_dropped - summary_prev_log_dropped)
         << ", \"rtt\": " << LatencyJson(w) << "}, \"total\": {"
         << counts(t, LinkCounters{}, taken, missed, res.commands_published, rows, log_dropped)
         << ", \"outstanding\": " << t.outstanding << ", \"rtt\": " << LatencyJson(a) << "}}\n";
      std::fputs(os.str().c_str(), summary_jsonl);
      std::fflush(summary_jsonl);
    }
    ++res.summaries;
    last_summary = now;
    summary_prev = t;
    summary_prev_taken = taken;
    summary_prev_missed = missed;
    summary_prev_commands = res.commands_published;
    summary_prev_rows = rows;
    summary_prev_log_dropped = res.log_dropped;
    rtt_summary.Reset();
  };

  // The downlink from here (after the log thread was made: this thread may
  // take the first frames itself, and enter the link threads' scheduling).
  frames->OnData(on_frames);
  // The uplink thread is this one; the log thread was made before, and
  // stays SCHED_OTHER.
  const std::string uplink_placement = enter_link_thread();
  std::array<std::uint8_t, 2048> rx{};
  const auto stats_period_ns = static_cast<std::int64_t>(o.stats_period_s * 1e9);
  std::int64_t next_stats = rt::MonotonicNs() + stats_period_ns;
  // Wake for a reply, or when something is due: a frame's loss deadline,
  // the statistics, a summary; at the latest after max_wait_ns, so that the
  // frames sent meanwhile are known (their loss deadlines lie lost_after
  // ahead) and a stop request is seen. Not a 1 ms poll: at 200 Hz the
  // replies wake the thread, and it sleeps between them.
  const std::int64_t max_wait_ns = std::max<std::int64_t>(
      1'000'000, std::min<std::int64_t>(20'000'000, o.monitor.lost_after_ns / 4));
  while (!should_stop()) {
    {
      const std::int64_t now = rt::MonotonicNs();
      std::int64_t wake = std::min(now + max_wait_ns, monitor->NextExpiryNs());
      if (o.policy != MissingPolicy::kHold) wake = std::min(wake, monitor->NextOverdueNs());
      if (have_run) wake = std::min(wake, next_stats);
      if (summary_period_ns > 0) wake = std::min(wake, next_summary);
      transport->WaitReadable(std::max<std::int64_t>(0, wake - now));
    }
    drain_sent();
    FcLink::Message dg{};
    while (transport->Receive(rx.data(), rx.size(), &dg)) {
      drain_sent();
      link::Uplink u{};
      // A datagram larger than an uplink is `too long` (PROTOCOL.md), with
      // its real size: the transport reads with MSG_TRUNC.
      const link::DecodeError e = dg.truncated || dg.wire_len > link::kUplinkSize
                                      ? link::DecodeError::kTooLong
                                      : link::DecodeUplink(rx.data(), dg.len, &u);
      if (e != link::DecodeError::kOk) {
        ++res.decode_errors[static_cast<size_t>(e)];
        log_rejection(static_cast<size_t>(e), "[hil] dropped %zu-byte uplink from %s: %s", dg.wire_len, dg.source,
                      link::ToString(e));
        continue;
      }
      if (!have_run || u.run_id != run_id) {
        ++res.wrong_run;
        log_rejection(kReasonWrongRun,
                      "[hil] dropped %zu-byte uplink from %s: wrong run (run id %u, current run %u, seq %u)",
                      dg.wire_len, dg.source, u.run_id, run_id, u.echo_seq);
        continue;
      }
      const LinkMonitor::Result r = monitor->OnReply(u, dg.rx_mono_ns);
      if (r.reboot) log_line("[hil] flight controller rebooted (boot id %u), resynchronised", u.boot_id);
      if (r.cls == ReplyClass::kUnknown) {
        log_rejection(kReasonUnknown,
                      "[hil] dropped %zu-byte uplink from %s: unknown (seq %u never sent in this run, or long gone)",
                      dg.wire_len, dg.source, u.echo_seq);
      }
      if (r.first) {
        rtt_window.Record(r.rtt_ns);
        rtt_summary.Record(r.rtt_ns);
      }
      // Forward the command of a frame's first reply, unless a newer frame
      // has already been answered (the simulator would ignore it anyway).
      if (r.first && !r.out_of_order) {
        const std::int64_t write_ns = rt::MonotonicNs();
        publish_command(u.run_id, u.echo_seq, msg::COMMAND_FC, u.delta_right_rad, u.delta_left_rad, u.tau_right,
                        u.tau_left);
        const std::int64_t written_ns = rt::MonotonicNs();  // write() returned
        // The three parts add up to the whole, exchange by exchange.
        server_uplink.Record(written_ns - dg.rx_mono_ns);
        uplink_wake.Record(dg.returned_mono_ns - dg.rx_mono_ns);
        uplink_code.Record(write_ns - dg.returned_mono_ns);
        uplink_write.Record(written_ns - write_ns);
        telemetry_msg.run_id(u.run_id);
        telemetry_msg.frame_seq(u.echo_seq);
        telemetry_msg.boot_id(u.boot_id);
        telemetry_msg.loop_counter(u.loop_counter);
        telemetry_msg.fc_proc_ns(u.fc_proc_ns);
        telemetry_msg.q_est({u.q_est[0], u.q_est[1], u.q_est[2], u.q_est[3]});
        telemetry_msg.u_est_mps(u.u_est_mps);
        telemetry_msg.pd_est_m(u.pd_est_m);
        // Best effort and volatile: a reader that matches later gets
        // nothing older anyway, so without one there is nothing to write.
        if (telemetry->matched() > 0) telemetry->Write(telemetry_msg);
      }
      if (!log_q->Push({u.run_id, u.echo_seq, static_cast<std::int64_t>(u.echo_send_time_ns), dg.rx_mono_ns,
                         r.rtt_ns, r.fc_ns, r.network_ns, u.boot_id, static_cast<std::uint8_t>(r.cls), r.out_of_order,
                         dg.kernel_timestamp}))
        ++res.log_dropped;
    }
    // Each new rejected source once (the transport remembers which it saw).
    FcLink::RejectNote note;
    while (transport->TakeRejectNote(&note)) {
      if (note.overflow)
        log_line("[hil] dropped %zu-byte uplink from %s: rejected source (expected %s); more than %zu sources "
                 "rejected: further new sources counted, not logged",
                 note.wire_len, note.source, note.expected, link::UdpTransport::kRememberedRejects);
      else
        log_line("[hil] dropped %zu-byte uplink from %s: rejected source (expected %s); further datagrams from it "
                 "counted, not logged",
                 note.wire_len, note.source, note.expected);
    }
    const std::int64_t now = rt::MonotonicNs();
    // The missing-reply policy acts when a reply is due late (one period:
    // the simulator's next period has begun without the command), not when
    // the frame is declared lost. Its fallback is open loop: a fixed
    // throttle (hover) or none (cut), elevons centred.
    monitor->Overdue(now, [&](std::uint32_t seq) {
      if (o.policy == MissingPolicy::kHold) return;
      ++res.failsafe_commands;
      const float tau = o.policy == MissingPolicy::kHover ? o.hover_tau : 0.0f;
      publish_command(run_id, seq, msg::COMMAND_FAILSAFE, 0.0f, 0.0f, tau, tau);
    });
    monitor->Expire(now, [&](std::uint32_t seq) {
      if (!log_q->Push({run_id, seq, 0, 0, 0, 0, 0, monitor->boot_id(), kLostClass, false, false})) ++res.log_dropped;
    });
    if (now >= next_stats) {
      next_stats = now + stats_period_ns;  // after a stall, no burst of catch-up publishes
      if (have_run) publish_stats();
    }
    if (summary_period_ns > 0 && now >= next_summary) {
      next_summary += summary_period_ns;  // on the grid from the start: windows of equal length
      if (next_summary <= now) next_summary = now + summary_period_ns;
      write_summary(false);
    }
  }
  frames->OnData({});  // returns once a frame in progress has gone out
  drain_sent();
  if (have_run) publish_stats();
  uplink_done.store(true, std::memory_order_release);
  logger.join();
  res.log_rotations = log.rotations();
  res.log_write_lost = log.records_lost();
  res.log_rows_on_disk = log.records_on_disk();
  if (log.records_lost() > 0) res.log_write_error = log.last_error();
  log.Close();
  write_summary(true);
  if (summary_jsonl) std::fclose(summary_jsonl);

  previous_runs += monitor->counters();
  res.link = previous_runs;
  res.jitter_ns = monitor->jitter_ns();
  rtt_all.Merge(monitor->rtt());
  fc_all.Merge(monitor->fc_time());
  network_all.Merge(monitor->network());
  res.rtt = rtt_all.Summary();
  res.fc_time = fc_all.Summary();
  res.network = network_all.Summary();
  res.dds_hop_out = dds_hop_out.Summary();
  if (o.fifo_priority > 0) rt::ReturnToNormal();
  if (downlink_placement.empty()) downlink_placement = uplink_placement;  // no frame came
  res.placement = downlink_placement == uplink_placement
                      ? downlink_placement
                      : "downlink " + downlink_placement + ", uplink " + uplink_placement;
  res.server_downlink = server_downlink.Summary();
  res.server_uplink = server_uplink.Summary();
  res.server_downlink_code = downlink_code.Summary();
  res.server_downlink_sendto = downlink_sendto.Summary();
  res.server_uplink_wake = uplink_wake.Summary();
  res.server_uplink_code = uplink_code.Summary();
  res.server_uplink_write = uplink_write.Summary();
  res.log_lines = log_lines.load();
  res.log_lines_dropped = lines_dropped;
  transport->Finish();  // the candump log, if any, is complete from here
  const FcLinkCounters link_counters = transport->counters();
  res.rejected_source = link_counters.rejected_source;
  res.send_failed = link_counters.send_failed + sent_dropped;
  res.transport = o.transport;
  res.link_description = transport->Describe();
  res.rejected_fragments = link_counters.rejected_fragments;
  res.can = link_counters.can;
  res.log_rows = log_rows.load();
  res.frames_taken = frames_taken.load();
  res.frames_missed = frames_missed.load();
  res.joined_at_seq = joined_at_seq.load();
  res.sensors_clamped = sensors_clamped;
  res.wall_seconds = double(rt::MonotonicNs() - t_start) * 1e-9;
  res.cpu_seconds = CpuSeconds() - cpu_start;
  res.ok = true;
  return res;
}

namespace {

std::string FormatCanLinkStats(const CanLinkStats& c) {
  std::ostringstream os;
  os << "  CAN frames sent " << c.frames_sent << " (refused " << c.frames_send_failed;
  if (c.last_send_errno != 0) os << ", last: " << std::strerror(c.last_send_errno);
  os << "), received " << c.frames_received << " (receive errors " << c.receive_errors
     << ", downlink id from another sender " << c.foreign_id << ")\n";
  os << "  CAN reassembly of the replies: " << ReassemblyText(c.uplink) << "\n";
  return os.str();
}

std::string CanLinkStatsJson(const CanLinkStats& c) {
  std::ostringstream os;
  os << "{\"frames_sent\": " << c.frames_sent << ", \"frames_send_failed\": " << c.frames_send_failed
     << ", \"frames_received\": " << c.frames_received << ", \"receive_errors\": " << c.receive_errors
     << ", \"foreign_id\": " << c.foreign_id << ", \"uplink_reassembly\": " << ReassemblyJson(c.uplink)
     << ", \"candump_log_lines\": " << c.log_lines << ", \"candump_log_dropped\": " << c.log_dropped
     << ", \"candump_log_failed\": " << c.log_failed << "}";
  return os.str();
}

// JSON key of a DecodeError: its ToString name (PROTOCOL.md) with spaces and
// dashes as underscores ("non-finite float" -> "non_finite_float"), as the
// emulator's stats JSON spells it.
std::string ReasonKey(link::DecodeError e) {
  std::string k = link::ToString(e);
  for (char& ch : k) {
    if (ch == ' ' || ch == '-') ch = '_';
  }
  return k;
}

}  // namespace

std::string FormatServerReport(const ServerOptions& o, const ServerResult& r) {
  std::ostringstream os;
  const LinkCounters& c = r.link;
  const std::string fc = r.link_description.empty()
                             ? "UDP " + o.udp.peer_address + ":" + std::to_string(o.udp.peer_port)
                             : r.link_description;
  os << "hil_server report: FC over " << fc << ", policy for a lost reply: "
     << ToString(o.policy) << ", late after " << double(o.monitor.late_after_ns) * 1e-6 << " ms, lost after "
     << double(o.monitor.lost_after_ns) * 1e-6 << " ms, " << r.runs << " simulator run(s)\n";
  os << "  frames sent " << c.frames_sent << ": replies on time " << c.on_time << ", late " << c.late << ", lost "
     << c.lost << ", still outstanding " << c.outstanding << "; duplicate " << c.duplicate << ", out of order "
     << c.out_of_order << ", after loss " << c.after_loss << ", unknown " << c.unknown << ", FC reboots "
     << c.reboots << "\n";
  os << "  rejected: rejected source " << r.rejected_source << ", wrong run " << r.wrong_run;
  for (size_t i = 1; i < r.decode_errors.size(); ++i) {
    if (r.decode_errors[i]) os << ", " << link::ToString(static_cast<link::DecodeError>(i)) << " " << r.decode_errors[i];
  }
  os << "; failsafe commands " << r.failsafe_commands << ", send failures " << r.send_failed
     << ", frames with sensors clamped to the wire ranges " << r.sensors_clamped << "\n";
  if (r.transport == FcTransport::kCan) os << FormatCanLinkStats(r.can);
  if (!o.candump_log_path.empty())
    os << "  candump log: " << o.candump_log_path << " (" << r.can.log_lines << " frames, " << r.can.log_dropped
       << " dropped for a full queue, " << r.can.log_failed << " write failures)\n";
  os << "  [us]\n";
  os << LatencyLine("DDS hop out (rt_sim send -> server take)", r.dds_hop_out);
  os << LatencyLine("FC link round trip (send -> reply receive)", r.rtt);
  os << LatencyLine("FC processing (its receive -> send)", r.fc_time);
  os << LatencyLine("network (round trip - FC processing)", r.network);
  os << LatencyLine("server downlink (DDS take -> sendto returned)", r.server_downlink);
  os << LatencyLine("  server code (take -> sendto called)", r.server_downlink_code);
  os << LatencyLine("  kernel (inside sendto)", r.server_downlink_sendto);
  os << LatencyLine("server uplink (reply stamp -> command written)", r.server_uplink);
  os << LatencyLine("  kernel (stamp -> recvmsg returned)", r.server_uplink_wake);
  os << LatencyLine("  server code (recvmsg -> write called)", r.server_uplink_code);
  os << LatencyLine("  DDS (inside DataWriter::write)", r.server_uplink_write);
  os << "  link threads: " << r.placement << "; DDS threads: "
     << (r.dds_priority_granted ? "SCHED_FIFO " + std::to_string(o.dds_priority)
                                : std::string(o.dds_priority > 0 ? "SCHED_OTHER (SCHED_FIFO refused)" : "SCHED_OTHER"))
     << "\n";
  char b[160];
  std::snprintf(b, sizeof b, "  RFC 3550 jitter of the round trip %.1f us; CPU %.2f s over %.1f s (%.2f %% of one core)\n",
                r.jitter_ns * 1e-3, r.cpu_seconds, r.wall_seconds,
                r.wall_seconds > 0 ? 100.0 * r.cpu_seconds / r.wall_seconds : 0.0);
  os << b;
  if (!o.latency_log_path.empty())
    os << "  latency log: " << o.latency_log_path << " (" << r.log_rows << " rows written, " << r.log_rows_on_disk
       << " on disk, " << r.log_dropped << " dropped for a full queue, " << r.log_write_lost << " lost to failed writes"
       << (r.log_write_error.empty() ? "" : " (" + r.log_write_error + ")") << ", " << r.log_rotations
       << " rotations)" << (r.lost_rows() ? ": ROWS LOST" : "") << "\n";
  os << "  frames taken from DDS " << r.frames_taken << ", missed (gaps in the sequence) " << r.frames_missed;
  if (r.joined_at_seq > 0) os << "; joined the simulator's run at frame " << r.joined_at_seq << " (the frames before were not this server's)";
  os << "\n";
  return os.str();
}

std::string ServerReportJson(const ServerOptions& o, const ServerResult& r) {
  const LinkCounters& c = r.link;
  std::ostringstream os;
  os << "{\n  \"transport\": \"" << ToString(r.transport) << "\",\n  \"policy\": \"" << ToString(o.policy)
     << "\",\n  \"runs\": " << r.runs
     << ",\n  \"frames_sent\": " << c.frames_sent << ",\n  \"on_time\": " << c.on_time << ",\n  \"late\": " << c.late
     << ",\n  \"lost\": " << c.lost << ",\n  \"outstanding\": " << c.outstanding << ",\n  \"duplicate\": " << c.duplicate
     << ",\n  \"out_of_order\": " << c.out_of_order << ",\n  \"after_loss\": " << c.after_loss
     << ",\n  \"unknown\": " << c.unknown << ",\n  \"reboots\": " << c.reboots
     << ",\n  \"rejected_source\": " << r.rejected_source << ",\n  \"wrong_run\": " << r.wrong_run
     << ",\n  \"decode_errors\": {";
  for (size_t i = 1; i < r.decode_errors.size(); ++i)
    os << (i > 1 ? ", " : "") << "\"" << ReasonKey(static_cast<link::DecodeError>(i)) << "\": " << r.decode_errors[i];
  os << "},\n  \"failsafe_commands\": " << r.failsafe_commands << ",\n  \"commands_published\": "
     << r.commands_published << ",\n  \"send_failed\": " << r.send_failed << ",\n  \"jitter_ns\": " << r.jitter_ns
     << ",\n  \"dds_hop_out\": " << LatencyJson(r.dds_hop_out) << ",\n  \"rtt\": " << LatencyJson(r.rtt)
     << ",\n  \"fc_time\": " << LatencyJson(r.fc_time) << ",\n  \"network\": " << LatencyJson(r.network)
     << ",\n  \"server_downlink\": " << LatencyJson(r.server_downlink)
     << ",\n  \"server_downlink_code\": " << LatencyJson(r.server_downlink_code)
     << ",\n  \"server_downlink_sendto\": " << LatencyJson(r.server_downlink_sendto)
     << ",\n  \"server_uplink\": " << LatencyJson(r.server_uplink)
     << ",\n  \"server_uplink_wake\": " << LatencyJson(r.server_uplink_wake)
     << ",\n  \"server_uplink_code\": " << LatencyJson(r.server_uplink_code)
     << ",\n  \"server_uplink_write\": " << LatencyJson(r.server_uplink_write)
     << ",\n  \"placement\": " << rt::JsonQuote(r.placement)
     << ",\n  \"dds_priority\": " << (r.dds_priority_granted ? o.dds_priority : 0) << ",\n  \"cpu_seconds\": " << r.cpu_seconds << ",\n  \"wall_seconds\": " << r.wall_seconds
     << ",\n  \"log_rows\": " << r.log_rows << ",\n  \"log_dropped\": " << r.log_dropped
     << ",\n  \"log_write_lost\": " << r.log_write_lost << ",\n  \"log_rows_on_disk\": " << r.log_rows_on_disk
     << ",\n  \"log_write_error\": " << rt::JsonQuote(r.log_write_error)
     << ",\n  \"rows_lost\": " << (r.lost_rows() ? "true" : "false")
     << ",\n  \"log_rotations\": " << r.log_rotations << ",\n  \"log_lines\": " << r.log_lines
     << ",\n  \"log_lines_dropped\": " << r.log_lines_dropped << ",\n  \"frames_taken\": " << r.frames_taken
     << ",\n  \"frames_missed\": " << r.frames_missed << ",\n  \"joined_at_seq\": " << r.joined_at_seq << ",\n  \"summaries\": " << r.summaries
     << ",\n  \"summary_every_s\": " << o.summary_every_s;
  if (r.transport == FcTransport::kCan) os << ",\n  \"can\": " << CanLinkStatsJson(r.can);
  os << ",\n  \"metadata\": " << rt::ToJson(rt::CollectRunMetadata()) << "\n}\n";
  return os.str();
}

}  // namespace xvert::hil
