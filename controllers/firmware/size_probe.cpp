// Flash/RAM size probe for the portable flight-control library on the
// Arduino Nano 33 IoT (ATSAMD21G18A, Cortex-M0+, no FPU).
//
// Not the flight firmware: a bare-metal image (vector table, Reset_Handler,
// main) that links xvert::ctrl::FlightController with everything it pulls in
// (soft-float, libm), so that scripts/firmware_size.sh can measure what the
// flight code costs on the target before the sensor, servo and W5500 drivers
// are added. Inputs are read from, and outputs written to, volatile objects so
// the compiler can keep nothing constant and drop nothing. The controller
// kind is volatile too, so BNC, NDI and INDI all stay linked.
//
// Built by scripts/firmware_size.sh with controllers/firmware/samd21g18a.ld.
// On a host compiler (no __arm__) the same file builds a small self-check
// that Configure() accepts the probe's parameters for all three controllers,
// so the size measured is that of a configured controller.

#include <cstdint>

#include "probe_params.hpp"
#include "xvert/ctrl/flight_controller.hpp"

namespace {

using xvert::ctrl::ControllerKind;
using xvert::ctrl::FlightController;
using xvert::ctrl::FlightControllerOutput;
using xvert::ctrl::FlightControllerParams;
using xvert::ctrl::Reference;
using xvert::ctrl::Sensors;


// Inputs: [acc x y z, gyr x y z, sonar] and [u, w x y z, pd, q w x y z].
// Initial values: at rest in hover (body x up), 1 m above the ground.
volatile float g_z[7] = {9.8065f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 1.0f};
volatile float g_ref[9] = {0.0f, 0.0f, 0.0f, 0.0f, -1.0f, 0.70710678f, 0.0f, 0.70710678f, 0.0f};
volatile std::uint8_t g_kind = static_cast<std::uint8_t>(ControllerKind::kIndi);
// Outputs: actuators, u, estimated q and thrust demand; the configuration error.
volatile float g_out[13];
const char* volatile g_config_error = nullptr;

FlightController g_fc;

Sensors ReadSensors() {
  Sensors z;
  z.acc_mps2 = {g_z[0], g_z[1], g_z[2]};
  z.gyr_radps = {g_z[3], g_z[4], g_z[5]};
  z.sonar_m = g_z[6];
  return z;
}

Reference ReadReference() {
  Reference r;
  r.u_mps = g_ref[0];
  r.w_radps = {g_ref[1], g_ref[2], g_ref[3]};
  r.pd_m = g_ref[4];
  r.q = {g_ref[5], g_ref[6], g_ref[7], g_ref[8]};
  return r;
}

void WriteOutput(const FlightControllerOutput& o) {
  g_out[0] = o.actuators.delta_right_rad;
  g_out[1] = o.actuators.delta_left_rad;
  g_out[2] = o.actuators.tau_right;
  g_out[3] = o.actuators.tau_left;
  g_out[4] = o.u.delta_a_rad;
  g_out[5] = o.u.delta_e_rad;
  g_out[6] = o.u.tau_r;
  g_out[7] = o.u.tau_t;
  g_out[8] = o.estimate.q.w;
  g_out[9] = o.estimate.q.x;
  g_out[10] = o.estimate.q.y;
  g_out[11] = o.estimate.q.z;
  g_out[12] = o.thrust_demand_n;
}

}  // namespace

#if defined(__arm__)

int main() {
  g_config_error = g_fc.Configure(xvert::firmware::ProbeParams(static_cast<ControllerKind>(g_kind)));
  g_fc.Reset({g_ref[5], g_ref[6], g_ref[7], g_ref[8]}, g_z[6]);
  for (;;) {
    WriteOutput(g_fc.Step(ReadSensors(), ReadReference()));
  }
}

// ---------------------------------------------------------------------------
// Minimal start-up: vector table and Reset_Handler (no clock set-up: the core
// runs from the 1 MHz OSC8M after reset, which is enough for a size probe).

extern "C" {
// From samd21g18a.ld.
extern std::uint32_t _sidata;
extern std::uint32_t _sdata;
extern std::uint32_t _edata;
extern std::uint32_t _sbss;
extern std::uint32_t _ebss;
extern std::uint32_t _estack;
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();

[[noreturn]] void Reset_Handler();
[[noreturn]] void Default_Handler();
}

[[noreturn]] void Default_Handler() {
  for (;;) __asm volatile("bkpt #0");
}

[[noreturn]] void Reset_Handler() {
  // .data from its load image in flash, .bss to zero.
  const std::uint32_t* src = &_sidata;
  for (std::uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (std::uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0u;
  // C++ static constructors (-nostartfiles: nobody else runs them).
  for (auto** f = __preinit_array_start; f < __preinit_array_end; ++f) (**f)();
  for (auto** f = __init_array_start; f < __init_array_end; ++f) (**f)();
  main();
  for (;;) __asm volatile("" ::: "memory");
}

namespace {

using Handler = void (*)();

// ARMv6-M exceptions, then the 29 peripheral interrupts of the SAMD21
// (PM, SYSCTRL, WDT, RTC, EIC, NVMCTRL, DMAC, USB, EVSYS, SERCOM0-5,
// TCC0-2, TC3-7, ADC, AC, DAC, PTC, I2S, AC1).
struct VectorTable {
  const void* initial_sp;
  Handler reset;
  Handler nmi;
  Handler hard_fault;
  Handler reserved_4_10[7];
  Handler svcall;
  Handler reserved_12_13[2];
  Handler pendsv;
  Handler systick;
  Handler irq[29];
};

constexpr VectorTable MakeVectorTable() {
  VectorTable t{};
  t.initial_sp = &_estack;
  t.reset = Reset_Handler;
  t.nmi = Default_Handler;
  t.hard_fault = Default_Handler;
  t.svcall = Default_Handler;
  t.pendsv = Default_Handler;
  t.systick = Default_Handler;
  for (Handler& h : t.irq) h = Default_Handler;
  return t;
}

__attribute__((section(".isr_vector"), used)) constinit const VectorTable g_vector_table =
    MakeVectorTable();

}  // namespace

#else  // host self-check

#include <cmath>
#include <cstdio>

int main() {
  const ControllerKind kinds[] = {ControllerKind::kBnc, ControllerKind::kNdi, ControllerKind::kIndi};
  for (ControllerKind kind : kinds) {
    FlightController fc;
    if (const char* e = fc.Configure(xvert::firmware::ProbeParams(kind))) {
      std::printf("size_probe: Configure() rejected parameter '%s' for %s\n", e, xvert::ctrl::ToString(kind));
      return 1;
    }
    fc.Reset({g_ref[5], g_ref[6], g_ref[7], g_ref[8]}, g_z[6]);
    for (int k = 0; k < 400; ++k) WriteOutput(fc.Step(ReadSensors(), ReadReference()));
    for (const volatile float& v : g_out) {
      if (!std::isfinite(v)) {
        std::printf("size_probe: %s produced a non-finite output\n", xvert::ctrl::ToString(kind));
        return 1;
      }
    }
  }
  std::printf("size_probe: Configure() ok and 2 s of hover finite for BNC, NDI and INDI\n");
  return 0;
}

#endif
