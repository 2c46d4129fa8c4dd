// Start-up of the processor-in-the-loop image on QEMU's `microbit` machine
// (nRF51822, Cortex-M0): the vector table at 0x0 and the reset handler.
//
// Reset_Handler copies .data from flash, zeroes .bss, runs the constructors
// (.preinit_array, .init_array) and calls main(); main() never returns.
// Every other exception (the image enables no interrupt, so only a fault)
// lands in Fault_Handler, which masks interrupts and sleeps (WFI) for
// good: the core stops, QEMU idles, the bridge sees no more replies and the
// server counts the frames lost.
#include <cstdint>

extern "C" {
// From microbit.ld.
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

int main();
[[noreturn]] void Reset_Handler();
[[noreturn]] void Fault_Handler();

[[noreturn]] void Reset_Handler() {
  const std::uint32_t* src = &_sidata;
  for (std::uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (std::uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0u;
  for (auto** f = __preinit_array_start; f < __preinit_array_end; ++f) (**f)();
  for (auto** f = __init_array_start; f < __init_array_end; ++f) (**f)();
  main();
  Fault_Handler();
}

[[noreturn]] void Fault_Handler() {
  __asm volatile("cpsid i" ::: "memory");
  for (;;) __asm volatile("wfi");
}
}  // extern "C"

namespace {

using Handler = void (*)();

// ARMv6-M: the initial SP, then 15 exception vectors (Reset, NMI,
// HardFault, reserved, SVCall, reserved, PendSV, SysTick). The nRF51's 32
// peripheral interrupts are never enabled, so the table stops here.
struct VectorTable {
  const void* initial_sp;
  Handler vectors[15];
};

__attribute__((section(".isr_vector"), used)) constinit const VectorTable g_vector_table = {
    &_estack,
    {Reset_Handler, Fault_Handler, Fault_Handler, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr,
     Fault_Handler, nullptr, nullptr, Fault_Handler, Fault_Handler}};

}  // namespace
