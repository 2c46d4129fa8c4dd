#include "uplink_thread.hpp"

#include <algorithm>
#include <array>

#include "xvert/rt/clock.hpp"
#include "xvert/rt/realtime.hpp"

namespace xvert::hil {

UplinkThread::UplinkThread(const ServerOptions& o, ServerEndpoints& ep, DownlinkPath& downlink, LogLines& lines,
                           LatencyLogWriter& rows, SoakSummary& soak)
    : o_(o),
      fc_(*ep.fc),
      downlink_(downlink),
      lines_(lines),
      rows_(rows),
      soak_(soak),
      session_(o.monitor),
      commands_(*ep.commands, lines),
      stats_(*ep.link_stats, o.stats_period_s, o.progress),
      telemetry_(*ep.telemetry, o.dds_priority),
      policy_(o.policy, o.hover_tau),
      uplink_({.session = session_,
               .commands = commands_,
               .telemetry = telemetry_,
               .time = time_,
               .rows = rows,
               .lines = lines,
               .stats = stats_,
               .soak = soak}) {}

void UplinkThread::Run(const std::atomic<bool>* stop, std::int64_t start_ns) {
  // The log thread was made before, and stays SCHED_OTHER.
  placement_ = LinkScheduling{o_.fifo_priority, o_.cpu}.Enter();
  std::array<std::uint8_t, 2048> rx{};
  stats_.Start(rt::MonotonicNs());
  const std::int64_t max_wait_ns = std::max<std::int64_t>(
      1'000'000, std::min<std::int64_t>(20'000'000, o_.monitor.lost_after_ns / 4));
  while (!ShouldStop(stop, start_ns)) {
    Wait(max_wait_ns);
    DrainSent();
    FcLink::Message dg{};
    while (fc_.Receive(rx.data(), rx.size(), &dg)) {
      DrainSent();
      uplink_.OnMessage(dg, rx.data());
    }
    uplink_.NoteNewSources(fc_);
    OnClock(rt::MonotonicNs());
  }
}

bool UplinkThread::ShouldStop(const std::atomic<bool>* stop, std::int64_t start_ns) const {
  if (stop && stop->load(std::memory_order_relaxed)) return true;
  return o_.duration_s > 0.0 && double(rt::MonotonicNs() - start_ns) * 1e-9 >= o_.duration_s;
}

// For a reply, or until the first of what is due (the class comment).
void UplinkThread::Wait(std::int64_t max_wait_ns) {
  const LinkMonitor& m = session_.monitor();
  const std::int64_t now = rt::MonotonicNs();
  std::int64_t wake = std::min(now + max_wait_ns, m.NextExpiryNs());
  wake = std::min(wake, policy_.NextDueNs(m));
  if (session_.have_run()) wake = std::min(wake, stats_.next_due_ns());
  wake = std::min(wake, soak_.next_due_ns());
  fc_.WaitReadable(std::max<std::int64_t>(0, wake - now));
}

void UplinkThread::DrainSent() {
  SentFrame s;
  while (downlink_.PopSent(&s)) {
    std::uint32_t previous = 0;
    if (session_.OnSent(s.run_id, s.seq, s.send_ns, &previous))
      lines_.Printf("[hil] new simulator run %u (previous %u)", s.run_id, previous);
    commands_.OnFrameSent(s.run_id, s.seq, s.frame_mono_ns, s.writer);
  }
  DownlinkTime t{};
  while (downlink_.PopTime(&t)) time_.AddDownlink(t.total_ns, t.sendto_ns);
}

void UplinkThread::OnClock(std::int64_t now_ns) {
  // The missing-reply policy acts when a reply is due late, before the
  // frame is declared lost.
  policy_.Act(now_ns, session_.monitor(), session_.run_id(), commands_);
  session_.monitor().Expire(now_ns, [this](std::uint32_t seq) {
    rows_.Push({session_.run_id(), seq, 0, 0, 0, 0, 0, session_.monitor().boot_id(), LatencyRow::kLostClass, false,
                false});
  });
  if (stats_.Due(now_ns) && session_.have_run()) PublishStats();
  if (soak_.Due(now_ns)) WriteSummary(false);
}

void UplinkThread::PublishStats() { stats_.Publish(session_, fc_.counters().rejected() + uplink_.rejected(), time_); }

void UplinkThread::WriteSummary(bool final_window) {
  if (!soak_.enabled()) return;
  const std::int64_t now = rt::MonotonicNs();
  SoakTotals t;
  t.link = session_.totals();
  t.frames_taken = downlink_.taken().taken();
  t.frames_missed = downlink_.taken().missed();
  t.log_rows = rows_.rows();
  t.rtt = session_.rtt_total().Summary();
  t.jitter_ns = session_.monitor().jitter_ns();
  t.commands_published = commands_.published();
  t.log_dropped = rows_.dropped();
  t.log_rotations = rows_.rotations();
  soak_.Write(final_window, now, t);
}

void UplinkThread::Finish() {
  DrainSent();
  if (session_.have_run()) PublishStats();
  telemetry_.Stop();
}

void UplinkThread::Close(ServerResult* r) {
  WriteSummary(true);
  soak_.Close();
  session_.Close(r);
  if (o_.fifo_priority > 0) rt::ReturnToNormal();
  r->placement = LinkScheduling::Describe(downlink_.placement(), placement_);
  time_.Summarise(r);
  uplink_.Count(r);
  r->failsafe_commands = policy_.failsafe_commands();
  r->commands_published = commands_.published();
  r->unpaired_runs = commands_.unpaired_runs();
  r->log_dropped = rows_.dropped();
  r->summaries = soak_.written();
  r->summary_lines_lost = soak_.lines_lost();
  r->telemetry_written = telemetry_.written();
  r->telemetry_dropped = telemetry_.dropped();
}

}  // namespace xvert::hil
