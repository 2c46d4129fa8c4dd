#include "exchange_loop.hpp"

#include <algorithm>
#include <cstdio>

#include "emulator_report.hpp"
#include "loop_thread.hpp"
#include "m0_time.hpp"
#include "xvert/link/can_link.hpp"
#include "xvert/rt/clock.hpp"
#include "xvert/rt/run_metadata.hpp"

namespace xvert::emulator {
namespace {

constexpr std::size_t kRxCapacity = 2048;

unsigned long long U(std::uint64_t v) { return static_cast<unsigned long long>(v); }

bool ParseCanBase(const std::string& text, std::uint32_t* base) {
  std::size_t used = 0;
  unsigned long b = 0;
  try {
    b = std::stoul(text, &used, 0);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !link::IsValidCanBaseId(static_cast<std::uint32_t>(b))) return false;
  *base = static_cast<std::uint32_t>(b);
  return true;
}

}  // namespace

bool MakeLinkConfig(const EmulatorOptions& o, link::MessageLinkConfig* c) {
  c->side = link::LinkSide::kFc;
  if (!link::ParseTransport(o.transport, &c->transport)) {
    std::fprintf(stderr, "xvert_fc_emulator: --transport '%s' must be udp or can\n", o.transport.c_str());
    return false;
  }
  c->udp.bind_address = o.bind;
  c->udp.bind_port = o.port;
  c->udp.peer_address = o.server;
  c->udp.peer_port = 0;  // Send answers the source of the downlink
  c->udp.kernel_timestamps = !o.user_rx_timestamps;
  c->can = o.can;
  c->can.kernel_timestamps = !o.user_rx_timestamps;
  if (c->transport == link::LinkTransport::kCan && !ParseCanBase(o.can_base, &c->can.base_id)) {
    std::fprintf(stderr, "xvert_fc_emulator: --can-base-id '%s' must be an even id at most 0x7FE\n", o.can_base.c_str());
    return false;
  }
  return true;
}

int ExchangeLoop::Run() {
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
               U(summary_.lines_lost()));
  return 4;
}

bool ExchangeLoop::Open() {
  std::string err;
  link_ = link::MessageLink::Open(cfg_, &err);
  if (!link_) std::fprintf(stderr, "xvert_fc_emulator: %s\n", err.c_str());
  return link_ != nullptr;
}

void ExchangeLoop::PrintStartLine() const {
  char where[160];
  if (can()) {
    std::snprintf(where, sizeof where, "CAN %s (%s, downlink id 0x%03X, uplink id 0x%03X)", cfg_.can.interface.c_str(),
                  cfg_.can.fd ? "FD" : "classic", link::CanDownlinkId(cfg_.can.base_id),
                  link::CanUplinkId(cfg_.can.base_id));
  } else {
    std::snprintf(where, sizeof where, "%s:%d, accepting %s", o_.bind.c_str(), link_->local_port(),
                  o_.server.empty() ? "any source" : o_.server.c_str());
  }
  std::printf("xvert_fc_emulator: %s, gains %s (config %s), listening on %s, boot_id 0x%08x, "
              "proc delay %lld us + jitter [0, %lld) us%s, %s%s\n",
              ctrl::ToString(s_.kind), o_.cfg.gains_path.c_str(), s_.config_hash.c_str(), where, fc_.boot_id(),
              static_cast<long long>(o_.proc_delay_us), static_cast<long long>(o_.proc_jitter_us),
              M0TableNote(s_.m0_time).c_str(),
              grant_.fifo ? ("SCHED_FIFO " + std::to_string(grant_.priority)).c_str() : "SCHED_OTHER",
              grant_.pinned ? (", CPU " + std::to_string(grant_.cpu)).c_str() : "");
  std::fflush(stdout);
}

bool ExchangeLoop::OpenSummary() {
  static char buffer[8192];  // the JSON lines' stdio buffer, so that no write allocates one
  if (o_.summary_every_s > 0.0 && !o_.summary_jsonl.empty() &&
      !summary_.Open(o_.summary_jsonl, buffer, sizeof buffer)) {
    std::fprintf(stderr, "xvert_fc_emulator: --summary-jsonl '%s': cannot open for writing\n", o_.summary_jsonl.c_str());
    return false;
  }
  summary_ns_ = static_cast<std::int64_t>(o_.summary_every_s * 1e9);
  return true;
}

void ExchangeLoop::Loop() {
  const auto send = [this](const std::uint8_t* tx, std::size_t n, std::uint32_t echo_seq) {
    return link_->Send(tx, n, echo_seq);
  };
  const std::int64_t t0 = rt::MonotonicNs();
  summary_.Start(t0);
  std::int64_t next_summary = t0 + summary_ns_;
  const std::int64_t end = RunEndNs(t0, o_.duration_s);
  std::uint8_t buf[kRxCapacity];
  link::MessageLink::Message m;
  link::MessageLink::RejectNote note;
  bool rejects_said = false;
  while (!StopRequested()) {
    const std::int64_t now = rt::MonotonicNs();
    if (now >= end) break;
    if (summary_ns_ > 0 && now >= next_summary) {
      next_summary = std::max(next_summary + summary_ns_, now + 1);
      summary_.Write(fc_, false);
      fc_.ResetWindow();
    }
    const std::int64_t wait_ns = std::min(kPollNs, end - now);
    if (!link_->WaitReadable(summary_ns_ > 0 ? std::min(wait_ns, std::max<std::int64_t>(next_summary - now, 1)) : wait_ns))
      continue;
    while (link_->Receive(buf, sizeof buf, &m)) {
      fc_.HandleMessage({buf, m.len, m.wire_len, m.truncated, m.rx_mono_ns, m.source}, send);
    }
    while (link_->TakeRejectNote(&note)) {
      if (!o_.quiet && !rejects_said) {
        std::fprintf(stderr, "xvert_fc_emulator: rejected a %zu-byte message from %s (expecting %s; further ones counted)\n",
                     note.wire_len, note.source, note.expected);
      }
      rejects_said = true;
    }
  }
  elapsed_s_ = static_cast<double>(rt::MonotonicNs() - t0) * 1e-9;
}

void ExchangeLoop::PrintSummary() const {
  const EmulatedFc::Stats& s = fc_.stats();
  const link::MessageLinkCounters c = link_->counters();
  const std::string drops = DropList(s);
  std::printf("xvert_fc_emulator: %llu %s, %llu valid, %llu replies, %llu dropped%s%s%s, %llu rejected source, "
              "%llu send failed, ",
              U(s.datagrams), can() ? "downlinks" : "datagrams", U(s.valid), U(s.replies), U(s.drops_total()),
              drops.empty() ? "" : " (", drops.c_str(), drops.empty() ? "" : ")", U(c.rejected_source),
              U(s.send_failed));
  if (can()) {
    const link::Reassembler::Counters& d = c.can.reassembly;
    std::printf("CAN frames received %llu, sent %llu (refused %llu); reassembly: complete %llu, dropped incomplete %llu, "
                "duplicate %llu, out of order %llu, bad header %llu, wrong length %llu; ",
                U(c.can.frames_received), U(c.can.frames_sent), U(c.can.frames_send_failed), U(d.complete),
                U(d.dropped_incomplete), U(d.duplicate_fragments), U(d.out_of_order_fragments), U(d.bad_header),
                U(d.wrong_length));
  }
  std::printf("%s", SummaryTail(s, elapsed_s_, StopRequested()).c_str());
  std::fflush(stdout);
}

int ExchangeLoop::WriteJson() const {
  const link::MessageLinkCounters c = link_->counters();
  link::UdpTransport::Counters t = c.udp;  // the stats JSON's "transport", in UDP's terms
  std::string config;
  if (can()) {
    t = {};
    t.received = c.can.frames_received;
    t.rejected_source = c.rejected_source;
    t.receive_errors = c.can.receive_errors;
    t.sent = c.can.frames_sent;
    t.send_failed = c.can.frames_send_failed;
    const link::Reassembler::Counters& d = c.can.reassembly;
    char can_json[640];
    std::snprintf(can_json, sizeof can_json,
                  "  \"can\": {\"interface\": %s, \"fd\": %s, \"base_id\": %u, \"foreign_id\": %llu, "
                  "\"reply_send_failed\": %llu, \"downlink_reassembly\": {\"complete\": %llu, \"dropped_incomplete\": "
                  "%llu, \"duplicate_fragments\": %llu, \"out_of_order_fragments\": %llu, \"bad_header\": %llu, "
                  "\"wrong_length\": %llu}},\n",
                  rt::JsonQuote(cfg_.can.interface).c_str(), cfg_.can.fd ? "true" : "false", cfg_.can.base_id,
                  U(c.can.foreign_id), U(c.send_failed), U(d.complete), U(d.dropped_incomplete),
                  U(d.duplicate_fragments), U(d.out_of_order_fragments), U(d.bad_header), U(d.wrong_length));
    config = ConfigJson(o_, s_, nullptr) + "  \"transport\": \"can\",\n" + can_json;
  } else {
    const std::string bind = o_.bind + ":" + std::to_string(link_->local_port());
    config = ConfigJson(o_, s_, &bind);
  }
  config += std::string("  \"sched_fifo\": ") + (grant_.fifo ? "true" : "false") + ",\n" +
            "  \"priority\": " + std::to_string(grant_.priority) + ",\n" +
            "  \"cpu\": " + std::to_string(grant_.pinned ? grant_.cpu : -1) + ",\n" +
            "  \"memory_locked\": " + (grant_.memory_locked ? "true" : "false") + ",\n" +
            "  \"realtime_note\": " + rt::JsonQuote(rt_note_) + ",\n";
  return WriteStatsJson(o_.stats_json, config, fc_, t, elapsed_s_, StopRequested());
}

}  // namespace xvert::emulator
