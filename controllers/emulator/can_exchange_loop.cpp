#include "can_exchange_loop.hpp"

#include <algorithm>
#include <cstdio>

#include "emulator_report.hpp"
#include "loop_thread.hpp"
#include "m0_time.hpp"
#include "xvert/rt/clock.hpp"
#include "xvert/rt/run_metadata.hpp"

namespace xvert::emulator {
namespace {

unsigned long long U(std::uint64_t v) { return static_cast<unsigned long long>(v); }

}  // namespace

bool MakeCanConfig(const EmulatorOptions& o, link::CanConfig* c) {
  std::size_t used = 0;
  unsigned long base = 0;
  try {
    base = std::stoul(o.can_base, &used, 0);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != o.can_base.size() || !link::IsValidCanBaseId(static_cast<std::uint32_t>(base))) {
    std::fprintf(stderr, "xvert_fc_emulator: --can-base-id '%s' must be an even id at most 0x7FE\n", o.can_base.c_str());
    return false;
  }
  *c = o.can;
  c->base_id = static_cast<std::uint32_t>(base);
  c->kernel_timestamps = !o.user_rx_timestamps;
  return true;
}

int CanExchangeLoop::Run() {
  if (!Open()) return 2;
  InstallStopHandlers();
  std::string note;
  grant_ = PlaceLoopThread(o_.fifo, o_.cpu, &note);
  if (!o_.quiet) PrintStartLine();
  Loop();
  if (grant_.fifo) rt::ReturnToNormal();
  PrintSummary();
  return o_.stats_json.empty() ? 0 : WriteJson();
}

bool CanExchangeLoop::Open() {
  std::string err;
  bus_ = link::CanTransport::Open(can_, &err);
  if (!bus_) std::fprintf(stderr, "xvert_fc_emulator: %s\n", err.c_str());
  return bus_ != nullptr;
}

void CanExchangeLoop::PrintStartLine() const {
  std::printf("xvert_fc_emulator: over CAN %s (%s, downlink id 0x%03X, uplink id 0x%03X), boot_id 0x%08x%s\n",
              can_.interface.c_str(), can_.fd ? "FD" : "classic", link::CanDownlinkId(can_.base_id),
              link::CanUplinkId(can_.base_id), fc_.boot_id(), M0TableNote(s_.m0_time).c_str());
  std::fflush(stdout);
}

bool CanExchangeLoop::SendReply(const std::uint8_t* tx, std::size_t n, std::uint32_t echo_seq) {
  link::CanFrame frames[link::kCanMaxFragments];
  const std::size_t k = link::Fragment(tx, n, link::CanUplinkId(can_.base_id),
                                       static_cast<std::uint8_t>(echo_seq & link::kCanSeqMask), can_.fd, frames,
                                       link::kCanMaxFragments);
  for (std::size_t i = 0; i < k; ++i) {
    if (!bus_->Send(frames[i])) {
      ++reply_send_failed_;  // the rest would not make a message: the server counts the frame lost
      return false;
    }
  }
  return k > 0;
}

void CanExchangeLoop::Loop() {
  const auto send = [this](const std::uint8_t* tx, std::size_t n, std::uint32_t echo_seq) {
    return SendReply(tx, n, echo_seq);
  };
  const std::int64_t t0 = rt::MonotonicNs();
  const std::int64_t end = RunEndNs(t0, o_.duration_s);
  link::CanFrame f;
  std::int64_t rx_ns = 0;
  while (!StopRequested()) {
    const std::int64_t now = rt::MonotonicNs();
    if (now >= end) break;
    if (!bus_->WaitReadable(std::min(kPollNs, end - now))) continue;
    while (bus_->Receive(&f, &rx_ns)) {
      if (rx_.Push(f) != link::CanDirection::kDownlink) continue;
      const EmulatedFc::Received m{rx_.message(link::CanDirection::kDownlink), link::kDownlinkSize, link::kDownlinkSize,
                                   false, rx_ns, nullptr};
      fc_.HandleMessage(m, send);
    }
  }
  elapsed_s_ = static_cast<double>(rt::MonotonicNs() - t0) * 1e-9;
}

void CanExchangeLoop::PrintSummary() const {
  const EmulatedFc::Stats& s = fc_.stats();
  const link::CanTransport::Counters cc = bus_->counters();
  const link::CanMessageReceiver::Counters rc = rx_.counters();
  const link::Reassembler::Counters& d = rc.downlink;
  std::printf("xvert_fc_emulator: %llu downlinks, %llu valid, %llu replies, %llu dropped, %llu send failed; CAN frames "
              "received %llu, sent %llu (refused %llu), uplink id from another node %llu; reassembly: complete %llu, "
              "dropped incomplete %llu, duplicate %llu, out of order %llu, bad header %llu, wrong length %llu; %s",
              U(s.datagrams), U(s.valid), U(s.replies), U(s.drops_total()), U(s.send_failed), U(cc.received), U(cc.sent),
              U(cc.send_failed), U(rc.foreign_id), U(d.complete), U(d.dropped_incomplete), U(d.duplicate_fragments),
              U(d.out_of_order_fragments), U(d.bad_header), U(d.wrong_length),
              SummaryTail(s, elapsed_s_, StopRequested()).c_str());
  std::fflush(stdout);
}

int CanExchangeLoop::WriteJson() const {
  const link::CanTransport::Counters cc = bus_->counters();
  const link::CanMessageReceiver::Counters rc = rx_.counters();
  const link::Reassembler::Counters& d = rc.downlink;
  link::UdpTransport::Counters c;
  c.received = cc.received;
  c.rejected_source = rc.foreign_id;
  c.receive_errors = cc.receive_errors;
  c.sent = cc.sent;
  c.send_failed = cc.send_failed;
  char can_json[640];
  std::snprintf(can_json, sizeof can_json,
                "  \"can\": {\"interface\": %s, \"fd\": %s, \"base_id\": %u, \"foreign_id\": %llu, "
                "\"reply_send_failed\": %llu, \"downlink_reassembly\": {\"complete\": %llu, \"dropped_incomplete\": "
                "%llu, \"duplicate_fragments\": %llu, \"out_of_order_fragments\": %llu, \"bad_header\": %llu, "
                "\"wrong_length\": %llu}},\n",
                rt::JsonQuote(can_.interface).c_str(), can_.fd ? "true" : "false", can_.base_id, U(rc.foreign_id),
                U(reply_send_failed_), U(d.complete), U(d.dropped_incomplete), U(d.duplicate_fragments),
                U(d.out_of_order_fragments), U(d.bad_header), U(d.wrong_length));
  const std::string config = ConfigJson(o_, s_, nullptr) + "  \"transport\": \"can\",\n" + can_json +
                             "  \"sched_fifo\": " + (grant_.fifo ? "true" : "false") + ",\n" + "  \"cpu\": " +
                             std::to_string(grant_.pinned ? grant_.cpu : -1) + ",\n";
  return WriteStatsJson(o_.stats_json, config, fc_, c, elapsed_s_, StopRequested());
}

}  // namespace xvert::emulator
