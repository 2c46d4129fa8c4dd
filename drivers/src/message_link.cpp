// The two-sided link over UDP or CAN: see message_link.hpp.
#include "xvert/link/message_link.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>

#include "xvert/link/can_link.hpp"
#include "xvert/link/candump_recorder.hpp"
#include "xvert/rt/clock.hpp"

namespace xvert::link {

const char* ToString(LinkTransport t) {
  switch (t) {
    case LinkTransport::kUdp: return "udp";
    case LinkTransport::kCan: return "can";
  }
  return "?";
}

bool ParseTransport(const std::string& s, LinkTransport* t) {
  if (s == "udp") *t = LinkTransport::kUdp;
  else if (s == "can") *t = LinkTransport::kCan;
  else return false;
  return true;
}

namespace {

void FormatSource(const sockaddr_in& a, char* out, std::size_t cap) {
  const std::uint32_t ip = ntohl(a.sin_addr.s_addr);
  std::snprintf(out, cap, "%u.%u.%u.%u:%u", ip >> 24, (ip >> 16) & 0xFFu, (ip >> 8) & 0xFFu, ip & 0xFFu,
                static_cast<unsigned>(ntohs(a.sin_port)));
}

// Both sides alike: the FC side's Send goes to the last valid source
// (UdpConfig::peer_port 0), the server's to the FC.
class UdpMessageLink final : public MessageLink {
 public:
  UdpMessageLink(std::unique_ptr<UdpTransport> t, const UdpConfig& c, LinkSide side)
      : udp_(std::move(t)), cfg_(c), side_(side) {}

  bool Send(const std::uint8_t* msg, std::size_t len, std::uint32_t) override { return udp_->Send(msg, len); }
  bool WaitReadable(std::int64_t timeout_ns) override { return udp_->WaitReadable(timeout_ns); }
  bool Receive(std::uint8_t* buf, std::size_t cap, Message* out) override {
    UdpTransport::Datagram dg{};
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
    UdpTransport::RejectNote n{};
    if (!udp_->TakeRejectNote(&n)) return false;
    std::snprintf(out->source, sizeof out->source, "%s", n.source);
    std::snprintf(out->expected, sizeof out->expected, "%s", n.expected);
    out->wire_len = n.wire_len;
    out->overflow = n.overflow;
    return true;
  }
  MessageLinkCounters counters() const override {
    const UdpTransport::Counters c = udp_->counters();
    MessageLinkCounters r;
    r.sent = c.sent;
    r.send_failed = c.send_failed;
    r.received = c.received;
    r.rejected_source = c.rejected_source;
    r.udp = c;
    return r;
  }
  std::string Describe() const override {
    if (side_ == LinkSide::kFc) return "UDP bound to " + cfg_.bind_address + ":" + std::to_string(udp_->local_port());
    return "UDP " + cfg_.peer_address + ":" + std::to_string(cfg_.peer_port);
  }
  int local_port() const override { return udp_->local_port(); }

 private:
  std::unique_ptr<UdpTransport> udp_;
  UdpConfig cfg_;
  LinkSide side_;
};

// The server sends on the downlink id and takes the uplink's frames; the FC
// the reverse.
class CanMessageLink final : public MessageLink {
 public:
  CanMessageLink(std::unique_ptr<CanTransport> t, const MessageLinkConfig& c)
      : can_(std::move(t)),
        cfg_(c.can),
        server_(c.side == LinkSide::kServer),
        send_id_(server_ ? CanDownlinkId(c.can.base_id) : CanUplinkId(c.can.base_id)),
        receive_id_(server_ ? CanUplinkId(c.can.base_id) : CanDownlinkId(c.can.base_id)),
        receive_(server_ ? CanDirection::kUplink : CanDirection::kDownlink),
        rx_(c.can.base_id, /*take_downlink=*/!server_, /*take_uplink=*/server_) {}

  ~CanMessageLink() override { Finish(); }

  // Opens the log and starts its thread (set-up, may allocate).
  bool StartLog(const std::string& path, const std::string& iface, std::string* error) {
    log_ = CandumpRecorder::Open(path, iface, error);
    return log_ != nullptr;
  }

  bool Send(const std::uint8_t* msg, std::size_t len, std::uint32_t seq) override {
    CanFrame frames[kCanMaxFragments];
    const std::size_t n = Fragment(msg, len, send_id_, static_cast<std::uint8_t>(seq & kCanSeqMask), cfg_.fd, frames,
                                   kCanMaxFragments);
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
    CanFrame f;
    std::int64_t t = 0;
    bool kernel = false;
    while (can_->Receive(&f, &t, &kernel)) {
      const std::int64_t returned = rt::MonotonicNs();
      if (log_) log_->PushReceived(f, t);
      if (rx_.Push(f) != receive_) continue;
      const std::size_t n = CanMessageReceiver::MessageSize(receive_);
      out->truncated = n > cap;
      out->len = std::min(n, cap);
      out->wire_len = n;
      std::snprintf(out->source, sizeof out->source, "CAN %s id 0x%03X", cfg_.interface.c_str(), receive_id_);
      std::memcpy(buf, rx_.message(receive_), out->len);
      ++received_;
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
                  send_id_);
    std::snprintf(out->expected, sizeof out->expected, "id 0x%03X", receive_id_);
    out->wire_len = 0;
    out->overflow = false;
    return true;
  }

  MessageLinkCounters counters() const override {
    MessageLinkCounters r;
    r.sent = sent_.load(std::memory_order_relaxed);
    r.send_failed = send_failed_.load(std::memory_order_relaxed);
    r.received = received_;
    const CanTransport::Counters c = can_->counters();
    const CanMessageReceiver::Counters m = rx_.counters();
    const Reassembler::Counters& reassembly = server_ ? m.uplink : m.downlink;
    r.rejected_source = m.foreign_id;
    r.rejected_fragments = RejectedFragments(reassembly);
    r.can.frames_sent = c.sent;
    r.can.frames_send_failed = c.send_failed;
    r.can.frames_received = c.received;
    r.can.receive_errors = c.receive_errors;
    r.can.foreign_id = m.foreign_id;
    r.can.reassembly = reassembly;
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
    std::snprintf(ids, sizeof ids, ", ids 0x%03X/0x%03X", CanDownlinkId(cfg_.base_id), CanUplinkId(cfg_.base_id));
    return "CAN " + cfg_.interface + (cfg_.fd ? " FD" : " classic") + ids;
  }

 private:
  std::unique_ptr<CanTransport> can_;
  CanConfig cfg_;
  const bool server_;
  const std::uint32_t send_id_, receive_id_;
  const CanDirection receive_;
  CanMessageReceiver rx_;        // receiving thread only
  bool foreign_noted_ = false;   // receiving thread only
  std::uint64_t received_ = 0;   // receiving thread only
  std::atomic<std::uint64_t> sent_{0}, send_failed_{0};
  std::unique_ptr<CandumpRecorder> log_;
};

}  // namespace

std::unique_ptr<MessageLink> MessageLink::Open(const MessageLinkConfig& c, std::string* error) {
  std::string err;
  if (c.transport == LinkTransport::kUdp) {
    auto udp = UdpTransport::Open(c.udp, &err);
    if (!udp) {
      *error = err;
      return nullptr;
    }
    return std::make_unique<UdpMessageLink>(std::move(udp), c.udp, c.side);
  }
  if (!IsValidCanBaseId(c.can.base_id)) {
    char b[96];
    std::snprintf(b, sizeof b, "CAN %s: base id 0x%X must be even and at most 0x7FE", c.can.interface.c_str(),
                  c.can.base_id);
    *error = b;
    return nullptr;
  }
  auto can = CanTransport::Open(c.can, &err);
  if (!can) {
    *error = err;
    return nullptr;
  }
  auto l = std::make_unique<CanMessageLink>(std::move(can), c);
  if (!c.candump_log_path.empty() &&
      !l->StartLog(c.candump_log_path, c.candump_iface.empty() ? c.can.interface : c.candump_iface, error)) {
    return nullptr;
  }
  return l;
}

}  // namespace xvert::link
