// xvert_fc_emulator: the flight controller of the HITL rig emulated on
// Linux. The same portable code as the Nano 33 IoT firmware
// (xvert::ctrl::FlightController) behind the same FC-link protocol
// (xvert/link/protocol.hpp, drivers/PROTOCOL.md) over UDP, or over CAN / CAN
// FD with --transport can (frames as drivers/PROTOCOL.md, "CAN mapping"
// prescribes: the downlink reassembled, the reply fragmented), so that hil_server
// and rt_sim can run HITL without the board, and so that the board's
// behaviour on the link (echoes, counters, boot_id, drops) has a reference.
//
// Per datagram (over CAN: per reassembled downlink, stamped with the kernel's
// receive time of its last fragment), as the firmware does
// (controllers/arduino/xvert_fc/xvert_fc.ino):
//   1. decode; on any DecodeError drop it, count it by reason, do not reply;
//   2.-3. the exchange every FC of the rig shares (xvert/fc/exchange.hpp): on
//      the first valid frame of a new run_id, Reset(q_hover, sonar_m);
//      FlightController::Step(z, y_ref); the reply's fields;
//   4. optionally wait so that receive-to-send mimics the Cortex-M0+ and the
//      W5500 (--proc-delay-us D, --proc-jitter-us J: D + U[0, J), seeded;
//      --m0-time TABLE adds the modelled Cortex-M0+ time of the same step of
//      the benchmark flight, from the table scripts/firmware_cycles.sh
//      writes: frame n of a run waits for the time of the flight's step n);
//   5. fc_proc_ns = now - the datagram's receive timestamp (the kernel's
//      SO_TIMESTAMPNS stamp unless --user-rx-timestamps), measured just
//      before encoding and sending;
//   6. reply to the source of that datagram (over CAN: on the uplink id,
//      fragment headers carrying echo_seq mod 8); loop_counter +1 per reply.
// boot_id is random and non-zero at start; the first reply after a boot has
// the estimator_reset flag. --reboot-after N simulates a reboot after every
// N replies since the last boot (test aid): new boot_id, loop_counter back
// to 0, estimator and controller Reset, the run forgotten.
//
// Threads: one. The receive loop runs on the main thread, optionally as
// SCHED_FIFO (--fifo PRIO) and pinned (--cpu C). It never allocates after
// start-up; it writes to stderr only on the first drop of each kind and on a
// newly rejected source (rare, and off with --quiet). The summary line and
// the stats JSON are written after the loop ends (--duration, SIGINT or
// SIGTERM).
//
// The program is a composition: its options (emulator_options.hpp), what
// they name loaded and checked (emulator_setup.hpp), the board
// (emulated_fc.hpp) with its processing-delay model (processing_delay.hpp,
// m0_time.hpp), and the exchange loop over the FC's side of the two-sided
// link, UDP or CAN (exchange_loop.hpp), which reports (emulator_report.hpp,
// soak_summary.hpp).
#include <cstdint>
#include <cstdio>

#include <CLI/CLI.hpp>

#include "emulated_fc.hpp"
#include "emulator_options.hpp"
#include "emulator_setup.hpp"
#include "exchange_loop.hpp"

namespace {

namespace emu = xvert::emulator;

emu::EmulatedFc::Options FcOptions(const emu::EmulatorOptions& o, const emu::EmulatorSetup& s) {
  emu::EmulatedFc::Options fo;
  fo.delay.m0_time = s.m0_time.enabled() ? &s.m0_time : nullptr;
  fo.delay.proc_delay_ns = o.proc_delay_us * 1000;
  fo.delay.proc_jitter_ns = o.proc_jitter_us * 1000;
  fo.delay.seed = o.seed;
  fo.reboot_after = o.reboot_after;
  fo.reboot_downtime_ns = static_cast<std::int64_t>(o.reboot_downtime_ms * 1e6);
  fo.quiet = o.quiet;
  return fo;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Emulated X-Vert flight controller: the portable FlightController behind the FC-link protocol over UDP"};
  emu::EmulatorOptions o = emu::DefaultEmulatorOptions(XVERT_SOURCE_DIR);
  emu::DeclareEmulatorOptions(app, &o);
  CLI11_PARSE(app, argc, argv);

  emu::EmulatorSetup setup;
  if (!emu::LoadEmulatorSetup(o, &setup)) return 2;
  emu::EmulatedFc fc(setup.params, FcOptions(o, setup));
  if (fc.config_error() != nullptr) {
    std::fprintf(stderr, "xvert_fc_emulator: %s: Configure() rejects parameter '%s'\n", o.cfg.gains_path.c_str(),
                 fc.config_error());
    return 2;
  }
  xvert::link::MessageLinkConfig link;
  if (!emu::MakeLinkConfig(o, &link)) return 2;
  emu::ExchangeLoop loop(fc, o, setup, link);
  return loop.Run();
}
