#include "uplink_path.hpp"

#include "xvert/rt/clock.hpp"

namespace xvert::hil {

void UplinkPath::OnMessage(const FcLink::Message& dg, const std::uint8_t* bytes) {
  link::Uplink u{};
  if (!Check(dg, bytes, &u)) return;
  const LinkMonitor::Result r = p_.session.monitor().OnReply(u, dg.rx_mono_ns);
  if (r.reboot) p_.lines.Printf("[hil] flight controller rebooted (boot id %u), resynchronised", u.boot_id);
  if (r.cls == ReplyClass::kUnknown) {
    rejections_.Note(RejectionLog::kReasonUnknown,
                     "[hil] dropped %zu-byte uplink from %s: unknown (seq %u never sent in this run, or long gone)",
                     dg.wire_len, dg.source, u.echo_seq);
  }
  if (r.first) {
    p_.stats.RecordRtt(r.rtt_ns);
    p_.soak.RecordRtt(r.rtt_ns);
  }
  // Forward the command of a frame's first reply, unless a newer frame has
  // already been answered (the simulator would ignore it anyway).
  if (r.first && !r.out_of_order) Forward(u, dg);
  p_.rows.Push({u.run_id, u.echo_seq, static_cast<std::int64_t>(u.echo_send_time_ns), dg.rx_mono_ns, r.rtt_ns,
                r.fc_ns, r.network_ns, u.boot_id, static_cast<std::uint8_t>(r.cls), r.out_of_order,
                dg.kernel_timestamp});
}

bool UplinkPath::Check(const FcLink::Message& dg, const std::uint8_t* bytes, link::Uplink* u) {
  // A datagram larger than an uplink is `too long` (PROTOCOL.md), with its
  // real size: the transport reads with MSG_TRUNC.
  const link::DecodeError e = dg.truncated || dg.wire_len > link::kUplinkSize
                                  ? link::DecodeError::kTooLong
                                  : link::DecodeUplink(bytes, dg.len, u);
  if (e != link::DecodeError::kOk) {
    ++decode_errors_[static_cast<size_t>(e)];
    rejections_.Note(static_cast<size_t>(e), "[hil] dropped %zu-byte uplink from %s: %s", dg.wire_len, dg.source,
                     link::ToString(e));
    return false;
  }
  if (!p_.session.have_run() || u->run_id != p_.session.run_id()) {
    ++wrong_run_;
    rejections_.Note(RejectionLog::kReasonWrongRun,
                     "[hil] dropped %zu-byte uplink from %s: wrong run (run id %u, current run %u, seq %u)",
                     dg.wire_len, dg.source, u->run_id, p_.session.run_id(), u->echo_seq);
    return false;
  }
  return true;
}

void UplinkPath::Forward(const link::Uplink& u, const FcLink::Message& dg) {
  const std::int64_t write_ns = rt::MonotonicNs();
  p_.commands.Publish(u.run_id, u.echo_seq, msg::COMMAND_FC, u.delta_right_rad, u.delta_left_rad, u.tau_right,
                      u.tau_left);
  const std::int64_t written_ns = rt::MonotonicNs();  // write() returned
  // The three parts add up to the whole, exchange by exchange.
  p_.time.AddUplink(dg.rx_mono_ns, dg.returned_mono_ns, write_ns, written_ns);
  p_.telemetry.Push(u);
}

std::uint64_t UplinkPath::rejected() const {
  std::uint64_t n = wrong_run_;
  for (auto e : decode_errors_) n += e;
  return n;
}

void UplinkPath::Count(ServerResult* r) const {
  r->decode_errors = decode_errors_;
  r->wrong_run = wrong_run_;
}

}  // namespace xvert::hil
