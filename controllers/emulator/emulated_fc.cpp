#include "emulated_fc.hpp"

#include <cstdio>

namespace xvert::emulator {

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
                 dg.wire_len, dg.source != nullptr && dg.source[0] != '\0' ? dg.source : "the link",
                 link::ToString(e));
  }
}

}  // namespace xvert::emulator
