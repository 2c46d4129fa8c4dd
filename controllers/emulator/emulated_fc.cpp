#include "emulated_fc.hpp"

#include <arpa/inet.h>

#include <cstdio>
#include <string>

namespace xvert::emulator {
namespace {

std::string FormatSource(const sockaddr_in& a) {
  const std::uint32_t ip = ntohl(a.sin_addr.s_addr);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%u.%u.%u.%u:%u", ip >> 24, (ip >> 16) & 0xFFu, (ip >> 8) & 0xFFu, ip & 0xFFu,
                static_cast<unsigned>(ntohs(a.sin_port)));
  return buf;
}

}  // namespace

EmulatedFc::EmulatedFc(const ctrl::FlightControllerParams& p, const Options& o) : opt_(o), delay_(o.delay) {
  config_error_ = fc_.Configure(p);
  Boot();
}

void EmulatedFc::Boot() {
  std::uint32_t id = 0;
  while (id == 0 || id == state_.boot_id) id = static_cast<std::uint32_t>(entropy_()) ^ static_cast<std::uint32_t>(rt::MonotonicNs());
  fc::Boot(fc_, state_, id);
  if (first_boot_id_ == 0) first_boot_id_ = id;
  replies_since_boot_ = 0;
  run_frame_ = 0;
}

void EmulatedFc::Reboot() {
  Boot();
  ++stats_.boots;
  booting_until_ns_ = rt::MonotonicNs() + opt_.reboot_downtime_ns;
}

void EmulatedFc::Wait(std::int64_t rx_mono_ns) {
  const ProcessingDelay::Target t = delay_.Next(run_frame_);
  ++run_frame_;
  if (t.m0) {
    stats_.m0_ns.Record(t.m0_ns);
    stats_.m0_total_ns += t.m0_ns;
  }
  if (t.wait) ProcessingDelay::WaitUntil(rx_mono_ns + t.ns);
}

void EmulatedFc::Drop(link::DecodeError e, const Received& dg) {
  const auto i = static_cast<std::size_t>(e);
  if (stats_.drops[i]++ == 0 && !opt_.quiet) {
    std::fprintf(stderr, "xvert_fc_emulator: dropped %zu-byte datagram from %s: %s (further ones counted, not printed)\n",
                 dg.wire_len, dg.source != nullptr ? FormatSource(*dg.source).c_str() : "the CAN bus",
                 link::ToString(e));
  }
}

}  // namespace xvert::emulator
