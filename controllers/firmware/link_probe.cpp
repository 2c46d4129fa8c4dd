// FC-link size probe: adds the wire protocol (xvert/link/protocol.hpp) to
// the flight-control size probe (size_probe.cpp), so that
// scripts/firmware_size.sh measures what the firmware's loop costs on the
// Cortex-M0+: DecodeDownlink -> FlightController::Step -> EncodeUplink, as
// in controllers/arduino/xvert_fc/xvert_fc.ino, without the W5500 and
// Ethernet stack.
//
// size_probe.cpp owns main() and the start-up code; this file needs no hook
// in it: its work runs from a static constructor (the C++ start-up calls it
// through .init_array, which the linker script keeps, so nothing here is
// dropped by --gc-sections). It builds a downlink from volatile inputs,
// encodes it, decodes it, steps its own FlightController on the decoded
// frame, encodes the uplink and decodes that again, writing the results to
// volatile outputs. Its FlightController is a second instance beside
// size_probe's (about 0.7 KB of .bss the real firmware, which has one, does
// not carry): the reported RAM errs on the safe side.
//
// On a host compiler (no __arm__) the same constructor is a self-check run
// before size_probe's host main(): both messages must round-trip, the
// controller's outputs must pass the uplink's range checks, and damaged
// frames must be refused; it prints one line and exits 1 if not.
#include <cstdint>

#include "probe_params.hpp"
#include "xvert/ctrl/flight_controller.hpp"
#include "xvert/link/protocol.hpp"

namespace {

using xvert::ctrl::ControllerKind;
using xvert::ctrl::FlightController;
using xvert::ctrl::FlightControllerOutput;
using xvert::ctrl::FlightControllerParams;
namespace link = xvert::link;


// Inputs: [acc x y z, gyr x y z, sonar, u_ref, pd_ref]; hover 1 m above ground.
volatile float g_link_in[9] = {9.8065f, 0.0f, 0.0f, 0.05f, -0.02f, 0.01f, 1.0f, 0.0f, -1.0f};
volatile std::uint32_t g_link_seq = 41;
volatile std::uint64_t g_link_time_ns = 123456789u;
volatile std::uint8_t g_link_kind = static_cast<std::uint8_t>(ControllerKind::kIndi);
// Outputs: the two wire images and the decode results.
volatile std::uint8_t g_link_wire[link::kDownlinkSize + link::kUplinkSize];
volatile std::uint8_t g_link_status[3];

struct LinkProbe {
  FlightController fc;
  const char* failure = nullptr;

  LinkProbe() { Run(); }

  void Run() {
    fc.Configure(xvert::firmware::ProbeParams(static_cast<ControllerKind>(g_link_kind)));

    link::Downlink d;
    d.run_id = 1;
    d.seq = g_link_seq;
    d.send_time_ns = g_link_time_ns;
    for (int i = 0; i < 3; ++i) {
      d.acc_mps2[i] = g_link_in[i];
      d.gyr_radps[i] = g_link_in[3 + i];
    }
    d.sonar_m = g_link_in[6];
    d.u_ref_mps = g_link_in[7];
    d.pd_ref_m = g_link_in[8];

    std::uint8_t down[link::kDownlinkSize];
    const std::size_t nd = link::EncodeDownlink(d, down, sizeof down);
    link::Downlink rx;
    const link::DecodeError ed = link::DecodeDownlink(down, nd, &rx);
    g_link_status[0] = static_cast<std::uint8_t>(ed);
    if (ed != link::DecodeError::kOk) return Fail("the encoded downlink does not decode");

    // The firmware's loop body (xvert_fc.ino), with the same mapping.
    xvert::ctrl::Sensors z;
    z.acc_mps2 = {rx.acc_mps2[0], rx.acc_mps2[1], rx.acc_mps2[2]};
    z.gyr_radps = {rx.gyr_radps[0], rx.gyr_radps[1], rx.gyr_radps[2]};
    z.sonar_m = rx.sonar_m;
    xvert::ctrl::Reference r;
    r.u_mps = rx.u_ref_mps;
    r.w_radps = {rx.w_ref_radps[0], rx.w_ref_radps[1], rx.w_ref_radps[2]};
    r.pd_m = rx.pd_ref_m;
    r.q = {rx.q_ref[0], rx.q_ref[1], rx.q_ref[2], rx.q_ref[3]};
    fc.Reset({rx.q_ref[0], rx.q_ref[1], rx.q_ref[2], rx.q_ref[3]}, rx.sonar_m);
    const FlightControllerOutput out = fc.Step(z, r);

    link::Uplink u;
    u.flags = static_cast<std::uint16_t>(link::kUplinkFlagEstimatorReset |
                                         (out.ground_idle ? link::kUplinkFlagGroundIdle : 0u));
    u.run_id = rx.run_id;
    u.echo_seq = rx.seq;
    u.echo_send_time_ns = rx.send_time_ns;
    u.fc_proc_ns = 1000u;
    u.loop_counter = 0;
    u.boot_id = 0x5EEDu;
    u.delta_right_rad = out.actuators.delta_right_rad;
    u.delta_left_rad = out.actuators.delta_left_rad;
    u.tau_right = out.actuators.tau_right;
    u.tau_left = out.actuators.tau_left;
    u.q_est[0] = out.estimate.q.w;
    u.q_est[1] = out.estimate.q.x;
    u.q_est[2] = out.estimate.q.y;
    u.q_est[3] = out.estimate.q.z;
    u.u_est_mps = out.estimate.u_mps;
    u.pd_est_m = out.estimate.pd_m;
    std::uint8_t up[link::kUplinkSize];
    const std::size_t nu = link::EncodeUplink(u, up, sizeof up);
    link::Uplink back;
    const link::DecodeError eu = link::DecodeUplink(up, nu, &back);
    g_link_status[1] = static_cast<std::uint8_t>(eu);
    for (std::size_t i = 0; i < nd; ++i) g_link_wire[i] = down[i];
    for (std::size_t i = 0; i < nu; ++i) g_link_wire[link::kDownlinkSize + i] = up[i];
    if (eu != link::DecodeError::kOk) return Fail("the controller's uplink does not decode (range check)");
    if (back.echo_seq != d.seq || back.echo_send_time_ns != d.send_time_ns || !back.estimator_reset())
      return Fail("the uplink does not echo the downlink");

    // A damaged frame is refused.
    down[link::downlink_offset::kSonar] ^= 0x01u;
    const link::DecodeError eb = link::DecodeDownlink(down, nd, nullptr);
    g_link_status[2] = static_cast<std::uint8_t>(eb);
    if (eb != link::DecodeError::kBadChecksum) return Fail("a damaged downlink is not refused as bad checksum");
  }

  void Fail(const char* why) { failure = why; }
};

LinkProbe g_link_probe;

}  // namespace

#if !defined(__arm__)

#include <cstdio>
#include <cstdlib>

namespace {

// Runs after g_link_probe's constructor (same file, declared after it).
struct LinkProbeHostCheck {
  LinkProbeHostCheck() {
    if (g_link_probe.failure != nullptr) {
      std::printf("link_probe: %s\n", g_link_probe.failure);
      std::exit(1);
    }
    std::printf("link_probe: downlink and uplink round-trip around a Step; a damaged frame is refused\n");
  }
};

LinkProbeHostCheck g_link_probe_host_check;

}  // namespace

#endif
