// The FC link over UDP or CAN: see fc_link.hpp.
#include "xvert/hil/fc_link.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>

#include "xvert/hil/candump_recorder.hpp"
#include "xvert/link/can_link.hpp"
#include "xvert/rt/clock.hpp"

namespace xvert::hil {

const char* ToString(FcTransport t) {
  switch (t) {
    case FcTransport::kUdp: return "udp";
    case FcTransport::kCan: return "can";
  }
  return "?";
}

bool ParseTransport(const std::string& s, FcTransport* t) {
  if (s == "udp") *t = FcTransport::kUdp;
  else if (s == "can") *t = FcTransport::kCan;
  else return false;
  return true;
}

namespace {

void FormatSource(const sockaddr_in& a, char* out, std::size_t cap) {
  const std::uint32_t ip = ntohl(a.sin_addr.s_addr);
  std::snprintf(out, cap, "%u.%u.%u.%u:%u", ip >> 24, (ip >> 16) & 0xFFu, (ip >> 8) & 0xFFu, ip & 0xFFu,
                static_cast<unsigned>(ntohs(a.sin_port)));
}

class UdpFcLink final : public FcLink {
 public:
  explicit UdpFcLink(std::unique_ptr<link::UdpTransport> t, const link::UdpConfig& c) : udp_(std::move(t)), cfg_(c) {}

  bool Send(const std::uint8_t* msg, std::size_t len, std::uint32_t) override { return udp_->Send(msg, len); }
  bool WaitReadable(std::int64_t timeout_ns) override { return udp_->WaitReadable(timeout_ns); }
  bool Receive(std::uint8_t* buf, std::size_t cap, Message* out) override {
    link::UdpTransport::Datagram dg{};
    if (!udp_->Receive(buf, cap, &dg)) return false;
    out->len = dg.len;
    out->wire_len = dg.wire_len;
    FormatSource(dg.source, out->source, sizeof out->source);
    out->rx_mono_ns = dg.rx_mono_ns;
    out->returned_mono_ns = dg.returned_mono_ns;
    out->kernel_timestamp = dg.kernel_timestamp;
    out->truncated = dg.truncated;
    return true;
  }
  bool TakeRejectNote(RejectNote* out) override {
    link::UdpTransport::RejectNote n{};
    if (!udp_->TakeRejectNote(&n)) return false;
    std::snprintf(out->source, sizeof out->source, "%s", n.source);
    std::snprintf(out->expected, sizeof out->expected, "%s", n.expected);
    out->wire_len = n.wire_len;
    out->overflow = n.overflow;
    return true;
  }
  FcLinkCounters counters() const override {
    const link::UdpTransport::Counters c = udp_->counters();
    FcLinkCounters r;
    r.sent = c.sent;
    r.send_failed = c.send_failed;
    r.rejected_source = c.rejected_source;
    return r;
  }
  std::string Describe() const override {
    return "UDP " + cfg_.peer_address + ":" + std::to_string(cfg_.peer_port);
  }

 private:
  std::unique_ptr<link::UdpTransport> udp_;
  link::UdpConfig cfg_;
};

class CanFcLink final : public FcLink {
 public:
  CanFcLink(std::unique_ptr<link::CanTransport> t, const FcLinkConfig& c)
      : can_(std::move(t)), cfg_(c.can), rx_(c.can.base_id, /*take_downlink=*/false, /*take_uplink=*/true) {}

  ~CanFcLink() override { Finish(); }

  // Opens the log and starts its thread (set-up, may allocate).
  bool StartLog(const std::string& path, const std::string& iface, std::string* error) {
    log_ = CandumpRecorder::Open(path, iface, error);
    return log_ != nullptr;
  }

  bool Send(const std::uint8_t* msg, std::size_t len, std::uint32_t seq) override {
    link::CanFrame frames[link::kCanMaxFragments];
    const std::size_t n = link::Fragment(msg, len, link::CanDownlinkId(cfg_.base_id),
                                         static_cast<std::uint8_t>(seq & link::kCanSeqMask), cfg_.fd, frames,
                                         link::kCanMaxFragments);
    bool ok = n > 0;
    for (std::size_t i = 0; i < n && ok; ++i) {
      // A frame refused (ENOBUFS) leaves the message incomplete: the FC's
      // reassembly drops it and the server counts the frame lost; sending
      // the rest would only load the bus.
      ok = can_->Send(frames[i]);
      if (ok && log_) log_->PushSent(frames[i], rt::MonotonicNs());
    }
    (ok ? sent_ : send_failed_).fetch_add(1, std::memory_order_relaxed);
    return ok;
  }

  bool WaitReadable(std::int64_t timeout_ns) override { return can_->WaitReadable(timeout_ns); }

  bool Receive(std::uint8_t* buf, std::size_t cap, Message* out) override {
    link::CanFrame f;
    std::int64_t t = 0;
    bool kernel = false;
    while (can_->Receive(&f, &t, &kernel)) {
      const std::int64_t returned = rt::MonotonicNs();
      if (log_) log_->PushReceived(f, t);
      if (rx_.Push(f) != link::CanDirection::kUplink) continue;
      const std::size_t n = link::kUplinkSize;
      out->truncated = n > cap;
      out->len = std::min(n, cap);
      out->wire_len = n;
      std::snprintf(out->source, sizeof out->source, "CAN %s id 0x%03X", cfg_.interface.c_str(),
                    link::CanUplinkId(cfg_.base_id));
      std::memcpy(buf, rx_.message(link::CanDirection::kUplink), out->len);
      out->rx_mono_ns = t;
      out->returned_mono_ns = returned;
      out->kernel_timestamp = kernel;
      return true;
    }
    return false;
  }

  bool TakeRejectNote(RejectNote* out) override {
    if (foreign_noted_ || rx_.counters().foreign_id == 0) return false;
    foreign_noted_ = true;
    std::snprintf(out->source, sizeof out->source, "CAN %s id 0x%03X (another sender)", cfg_.interface.c_str(),
                  link::CanDownlinkId(cfg_.base_id));
    std::snprintf(out->expected, sizeof out->expected, "id 0x%03X", link::CanUplinkId(cfg_.base_id));
    out->wire_len = 0;
    out->overflow = false;
    return true;
  }

  FcLinkCounters counters() const override {
    FcLinkCounters r;
    r.sent = sent_.load(std::memory_order_relaxed);
    r.send_failed = send_failed_.load(std::memory_order_relaxed);
    const link::CanTransport::Counters c = can_->counters();
    const link::CanMessageReceiver::Counters m = rx_.counters();
    r.rejected_source = m.foreign_id;
    r.rejected_fragments = link::RejectedFragments(m.uplink);
    r.can.frames_sent = c.sent;
    r.can.frames_send_failed = c.send_failed;
    r.can.frames_received = c.received;
    r.can.receive_errors = c.receive_errors;
    r.can.foreign_id = m.foreign_id;
    r.can.uplink = m.uplink;
    r.can.last_send_errno = can_->last_send_errno();
    if (log_) {
      r.can.log_lines = log_->lines();
      r.can.log_dropped = log_->dropped();
      r.can.log_failed = log_->failed();
    }
    return r;
  }

  void Finish() override {
    if (log_) log_->Finish();
  }

  std::string Describe() const override {
    char ids[48];
    std::snprintf(ids, sizeof ids, ", ids 0x%03X/0x%03X", link::CanDownlinkId(cfg_.base_id),
                  link::CanUplinkId(cfg_.base_id));
    return "CAN " + cfg_.interface + (cfg_.fd ? " FD" : " classic") + ids;
  }

 private:
  std::unique_ptr<link::CanTransport> can_;
  link::CanConfig cfg_;
  link::CanMessageReceiver rx_;  // receiving thread only
  bool foreign_noted_ = false;   // receiving thread only
  std::atomic<std::uint64_t> sent_{0}, send_failed_{0};
  std::unique_ptr<CandumpRecorder> log_;
};

}  // namespace

std::unique_ptr<FcLink> FcLink::Open(const FcLinkConfig& c, std::string* error) {
  std::string err;
  if (c.transport == FcTransport::kUdp) {
    auto udp = link::UdpTransport::Open(c.udp, &err);
    if (!udp) {
      *error = err;
      return nullptr;
    }
    return std::make_unique<UdpFcLink>(std::move(udp), c.udp);
  }
  if (!link::IsValidCanBaseId(c.can.base_id)) {
    char b[96];
    std::snprintf(b, sizeof b, "CAN %s: base id 0x%X must be even and at most 0x7FE", c.can.interface.c_str(),
                  c.can.base_id);
    *error = b;
    return nullptr;
  }
  auto can = link::CanTransport::Open(c.can, &err);
  if (!can) {
    *error = err;
    return nullptr;
  }
  auto l = std::make_unique<CanFcLink>(std::move(can), c);
  if (!c.candump_log_path.empty() &&
      !l->StartLog(c.candump_log_path, c.candump_iface.empty() ? c.can.interface : c.candump_iface, error)) {
    return nullptr;
  }
  return l;
}

}  // namespace xvert::hil
