#include "udp_exchange_loop.hpp"

#include <algorithm>
#include <cstdio>

#include "emulator_report.hpp"
#include "loop_thread.hpp"
#include "xvert/rt/clock.hpp"
#include "xvert/rt/run_metadata.hpp"

namespace xvert::emulator {
namespace {

constexpr std::size_t kRxCapacity = 2048;

}  // namespace

int UdpExchangeLoop::Run() {
  if (!Open()) return 2;
  InstallStopHandlers();
  grant_ = PlaceLoopThread(o_.fifo, o_.cpu, &rt_note_);
  if (!o_.quiet) PrintStartLine();
  if (!OpenSummary()) return 2;
  Loop();
  if (grant_.fifo) rt::ReturnToNormal();
  if (summary_ns_ > 0) summary_.Write(fc_, true);
  summary_.Close();
  PrintSummary();
  const int status = o_.stats_json.empty() ? 0 : WriteJson();
  if (status != 0 || summary_.lines_lost() == 0) return status;
  std::fprintf(stderr, "xvert_fc_emulator: %llu soak summary lines were lost to failed writes\n",
               static_cast<unsigned long long>(summary_.lines_lost()));
  return 4;
}

bool UdpExchangeLoop::Open() {
  link::UdpConfig uc;
  uc.bind_address = o_.bind;
  uc.bind_port = o_.port;
  uc.peer_address = o_.server;
  uc.peer_port = 0;
  uc.kernel_timestamps = !o_.user_rx_timestamps;
  std::string err;
  udp_ = link::UdpTransport::Open(uc, &err);
  if (!udp_) std::fprintf(stderr, "xvert_fc_emulator: %s\n", err.c_str());
  return udp_ != nullptr;
}

void UdpExchangeLoop::PrintStartLine() const {
  std::printf("xvert_fc_emulator: %s, gains %s (config %s), listening on %s:%u, accepting %s, boot_id 0x%08x, "
              "proc delay %lld us + jitter [0, %lld) us%s, %s%s\n",
              ctrl::ToString(s_.kind), o_.cfg.gains_path.c_str(), s_.config_hash.c_str(), o_.bind.c_str(),
              static_cast<unsigned>(udp_->local_port()), o_.server.empty() ? "any source" : o_.server.c_str(),
              fc_.boot_id(), static_cast<long long>(o_.proc_delay_us), static_cast<long long>(o_.proc_jitter_us),
              M0TableNote(s_.m0_time).c_str(),
              grant_.fifo ? ("SCHED_FIFO " + std::to_string(grant_.priority)).c_str() : "SCHED_OTHER",
              grant_.pinned ? (", CPU " + std::to_string(grant_.cpu)).c_str() : "");
  std::fflush(stdout);
}

bool UdpExchangeLoop::OpenSummary() {
  static char buffer[8192];  // the JSON lines' stdio buffer, so that no write allocates one
  if (o_.summary_every_s > 0.0 && !o_.summary_jsonl.empty() &&
      !summary_.Open(o_.summary_jsonl, buffer, sizeof buffer)) {
    std::fprintf(stderr, "xvert_fc_emulator: --summary-jsonl '%s': cannot open for writing\n", o_.summary_jsonl.c_str());
    return false;
  }
  summary_ns_ = static_cast<std::int64_t>(o_.summary_every_s * 1e9);
  return true;
}

void UdpExchangeLoop::Loop() {
  const std::int64_t t0 = rt::MonotonicNs();
  summary_.Start(t0);
  std::int64_t next_summary = t0 + summary_ns_;
  const std::int64_t end = RunEndNs(t0, o_.duration_s);
  std::uint8_t buf[kRxCapacity];
  link::UdpTransport::Datagram dg;
  std::uint64_t rejects_seen = 0;
  while (!StopRequested()) {
    const std::int64_t now = rt::MonotonicNs();
    if (now >= end) break;
    if (summary_ns_ > 0 && now >= next_summary) {
      next_summary = std::max(next_summary + summary_ns_, now + 1);
      summary_.Write(fc_, false);
      fc_.ResetWindow();
    }
    const std::int64_t wait_ns = std::min(kPollNs, end - now);
    if (!udp_->WaitReadable(summary_ns_ > 0 ? std::min(wait_ns, std::max<std::int64_t>(next_summary - now, 1)) : wait_ns))
      continue;
    while (udp_->Receive(buf, sizeof buf, &dg)) fc_.Handle(*udp_, buf, dg);
    const std::uint64_t rejects = udp_->counters().rejected_source;
    if (rejects != rejects_seen) {
      if (!o_.quiet && rejects_seen == 0) std::fprintf(stderr, "xvert_fc_emulator: %s\n", udp_->last_reject().c_str());
      rejects_seen = rejects;
    }
  }
  elapsed_s_ = static_cast<double>(rt::MonotonicNs() - t0) * 1e-9;
}

void UdpExchangeLoop::PrintSummary() const {
  const EmulatedFc::Stats& s = fc_.stats();
  const link::UdpTransport::Counters c = udp_->counters();
  const std::string drops = DropList(s);
  std::printf("xvert_fc_emulator: %llu datagrams, %llu valid, %llu replies, %llu dropped%s%s%s, %llu rejected source, "
              "%llu send failed, %s",
              static_cast<unsigned long long>(s.datagrams), static_cast<unsigned long long>(s.valid),
              static_cast<unsigned long long>(s.replies), static_cast<unsigned long long>(s.drops_total()),
              drops.empty() ? "" : " (", drops.c_str(), drops.empty() ? "" : ")",
              static_cast<unsigned long long>(c.rejected_source), static_cast<unsigned long long>(s.send_failed),
              SummaryTail(s, elapsed_s_, StopRequested()).c_str());
  std::fflush(stdout);
}

int UdpExchangeLoop::WriteJson() const {
  const std::string bind = o_.bind + ":" + std::to_string(udp_->local_port());
  const std::string config = ConfigJson(o_, s_, &bind) +
                             "  \"sched_fifo\": " + (grant_.fifo ? "true" : "false") + ",\n" +
                             "  \"priority\": " + std::to_string(grant_.priority) + ",\n" +
                             "  \"cpu\": " + std::to_string(grant_.pinned ? grant_.cpu : -1) + ",\n" +
                             "  \"memory_locked\": " + (grant_.memory_locked ? "true" : "false") + ",\n" +
                             "  \"realtime_note\": " + rt::JsonQuote(rt_note_) + ",\n";
  return WriteStatsJson(o_.stats_json, config, fc_, udp_->counters(), elapsed_s_, StopRequested());
}

}  // namespace xvert::emulator
