// Cycle probe: the firmware's per-datagram work, bare metal, for the
// instruction-level Cortex-M0+ model controllers/firmware/m0_cycles.py
// (scripts/firmware_cycles.sh).
//
// Not the flight firmware: the same portable objects and flags as
// scripts/firmware_size.sh (-mcpu=cortex-m0plus -mthumb -Os, soft float,
// newlib nano, samd21g18a.ld) around the loop body of
// controllers/arduino/xvert_fc/xvert_fc.ino without the W5500:
//   DecodeDownlink -> xvert::fc::Exchange (new run_id: Reset; Step; the reply) -> EncodeUplink
// with the parameters of one controller from the header xvert_gen_fc_params
// writes (xvert_fc_params.hpp, found on the include path: one ELF per
// controller, as the board has one).
//
// The emulator drives it through four entry points (extern "C", so that the
// tool finds them by name; Reset_Handler calls each once so that
// --gc-sections keeps them):
//   cp_init()        start-up (.data, .bss, constructors), Configure(), Reset()
//   cp_make_frame()  the host side of the link (not timed): encodes cp_in as a
//                    downlink into cp_rx with the project's codec, and decodes
//                    the previous reply into cp_out for the tool's checks
//   cp_step()        TIMED: what the board does with one datagram
//   cp_halt()        the return address the tool gives each call
#include <cstddef>
#include <cstdint>

#include "xvert/ctrl/flight_controller.hpp"
#include "xvert/fc/exchange.hpp"
#include "xvert/link/protocol.hpp"
#include "xvert_fc_params.hpp"

namespace ctrl = xvert::ctrl;
namespace xfc = xvert::fc;
namespace xlink = xvert::link;

extern "C" {

// Inputs of one step, written by the tool before cp_make_frame():
// [acc x y z, gyr x y z, sonar, u_ref, pd_ref, q_ref w x y z].
volatile float cp_in[13];
volatile std::uint32_t cp_in_flags;  // kDownlinkFlag* (sonar timeout)
volatile std::uint32_t cp_in_seq;

// The datagram buffers, as in the sketch (one byte more than the largest message).
std::uint8_t cp_rx[xlink::kMaxMessageSize + 1];
std::uint32_t cp_rx_len;
std::uint8_t cp_tx[xlink::kUplinkSize];
std::uint32_t cp_tx_len;

// Results: the decode status of the last downlink (cp_step) and of the last
// uplink (cp_make_frame), the configuration error, and the previous reply:
// [delta_r, delta_l, tau_r, tau_l, q_est w x y z, u_est, pd_est, flags].
volatile std::uint32_t cp_status[2];
const char* volatile cp_config_error;
volatile float cp_out[12];

void cp_init();
void cp_make_frame();
void cp_step();
void cp_halt();
[[noreturn]] void Reset_Handler();

// From samd21g18a.ld.
extern std::uint32_t _sidata;
extern std::uint32_t _sdata;
extern std::uint32_t _edata;
extern std::uint32_t _sbss;
extern std::uint32_t _ebss;
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
}

namespace {

constexpr std::uint32_t kRunId = 7;

// Firmware state, as FcState in the sketch (without the Ethernet object).
struct State {
  ctrl::FlightController fc;
  xfc::ExchangeState exchange;
  std::uint32_t drops[xlink::kDecodeErrorCount] = {};
};
State g;

}  // namespace

extern "C" {

void cp_init() {
  const std::uint32_t* src = &_sidata;
  for (std::uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (std::uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0u;
  for (auto** f = __preinit_array_start; f < __preinit_array_end; ++f) (**f)();
  for (auto** f = __init_array_start; f < __init_array_end; ++f) (**f)();
  cp_config_error = g.fc.Configure(xvert::fc_params::kFlightControllerParams);
  xfc::Boot(g.fc, g.exchange, 0x5EEDu);
}

void cp_make_frame() {
  if (cp_tx_len != 0) {
    xlink::Uplink u;
    cp_status[1] = static_cast<std::uint32_t>(xlink::DecodeUplink(cp_tx, cp_tx_len, &u));
    cp_out[0] = u.delta_right_rad;
    cp_out[1] = u.delta_left_rad;
    cp_out[2] = u.tau_right;
    cp_out[3] = u.tau_left;
    for (int i = 0; i < 4; ++i) cp_out[4 + i] = u.q_est[i];
    cp_out[8] = u.u_est_mps;
    cp_out[9] = u.pd_est_m;
    cp_out[10] = static_cast<float>(u.flags);
    cp_out[11] = static_cast<float>(u.echo_seq);
  }
  xlink::Downlink d;
  d.flags = static_cast<std::uint16_t>(cp_in_flags);
  d.run_id = kRunId;
  d.seq = cp_in_seq;
  d.send_time_ns = static_cast<std::uint64_t>(cp_in_seq) * 5000000u;
  for (int i = 0; i < 3; ++i) {
    d.acc_mps2[i] = cp_in[i];
    d.gyr_radps[i] = cp_in[3 + i];
  }
  d.sonar_m = cp_in[6];
  d.u_ref_mps = cp_in[7];
  d.pd_ref_m = cp_in[8];
  for (int i = 0; i < 4; ++i) d.q_ref[i] = cp_in[9 + i];
  cp_rx_len = static_cast<std::uint32_t>(xlink::EncodeDownlink(d, cp_rx, sizeof cp_rx));
}

// The sketch's loop() from udp.read() to udp.write(), step for step
// (controllers/arduino/xvert_fc/xvert_fc.ino); fc_proc_ns is a constant here
// (the board reads micros(), a few cycles).
void cp_step() {
  xlink::Downlink d;
  const xlink::DecodeError e = xlink::DecodeDownlink(cp_rx, cp_rx_len, &d);
  cp_status[0] = static_cast<std::uint32_t>(e);
  if (e != xlink::DecodeError::kOk) {
    ++g.drops[static_cast<std::size_t>(e)];
    return;
  }
  xlink::Uplink u;
  xfc::Exchange(g.fc, g.exchange, d, &u);
  u.fc_proc_ns = 1000000u;
  cp_tx_len = static_cast<std::uint32_t>(xlink::EncodeUplink(u, cp_tx, sizeof cp_tx));
}

// The tool stops the emulation when the program counter reaches this
// function (every call returns here); on a real core it would spin.
__attribute__((noinline)) void cp_halt() {
  for (;;) __asm volatile("" ::: "memory");
}

[[noreturn]] void Reset_Handler() {
  cp_init();
  for (;;) {
    cp_make_frame();
    cp_step();
    cp_halt();
  }
}

}  // extern "C"

namespace {

using Handler = void (*)();

// Initial SP and Reset: all the emulator needs (it never takes an exception).
struct VectorTable {
  const void* initial_sp;
  Handler reset;
};
extern "C" std::uint32_t _estack;
__attribute__((section(".isr_vector"), used)) constinit const VectorTable g_vector_table = {&_estack, Reset_Handler};

}  // namespace
