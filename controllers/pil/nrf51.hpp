// The three nRF51822 peripherals the processor-in-the-loop image uses, as
// QEMU's `microbit` machine models them (nRF51 Series Reference Manual v3.0:
// UART 29, TIMER 18, RNG 22; register offsets from there). No interrupt
// handler runs (PRIMASK stays set); the UART's receive interrupt is enabled
// only to wake the core from WFI.
//
//   UART0  0x40002000  the FC link: bytes in (RXD, EVENTS_RXDRDY), bytes out
//                      (TXD, EVENTS_TXDRDY). QEMU ignores BAUDRATE and the
//                      pins: a byte takes no line time; the receive FIFO is
//                      6 bytes and QEMU reads the chardev only while it has
//                      room, so no byte is lost when the loop is busy.
//                      The loop sleeps in WFI until a byte is there: a
//                      vCPU spinning on EVENTS_RXDRDY holds QEMU's global
//                      lock at every read and starves the thread that
//                      refills the FIFO from the socket (measured: 10 to
//                      30 ms per 96-byte frame spinning, see README.md).
//   TIMER0 0x40008000  32-bit, prescaler 4: 1 MHz (the micros() of the
//                      sketch), on QEMU's virtual clock.
//   RNG    0x4000D000  random bytes (boot_id); QEMU's come from the host.
#pragma once

#include <cstdint>

namespace xvert::pil::nrf51 {

inline volatile std::uint32_t& Reg(std::uint32_t addr) { return *reinterpret_cast<volatile std::uint32_t*>(addr); }

// The Cortex-M0's NVIC (ARMv6-M ARM B3.4): set-enable and clear-pending.
namespace nvic {
inline constexpr std::uint32_t kIser = 0xE000E100u, kIcpr = 0xE000E280u;
}

namespace uart {
inline constexpr std::uint32_t kBase = 0x40002000u;
inline constexpr std::uint32_t kTasksStartRx = 0x000, kTasksStartTx = 0x008;
inline constexpr std::uint32_t kEventsRxdRdy = 0x108, kEventsTxdRdy = 0x11C;
inline constexpr std::uint32_t kIntenSet = 0x304, kIntenRxdRdy = 1u << 2;
inline constexpr std::uint32_t kIrq = 2;  // UART0's interrupt number on the nRF51
inline constexpr std::uint32_t kEnable = 0x500, kPselTxd = 0x50C, kPselRxd = 0x514;
inline constexpr std::uint32_t kRxd = 0x518, kTxd = 0x51C, kBaudrate = 0x524;
inline constexpr std::uint32_t kEnableUart = 4;
inline constexpr std::uint32_t kBaud1M = 0x10000000u;
// The micro:bit's USB bridge pins.
inline constexpr std::uint32_t kPinTx = 24, kPinRx = 25;

inline void Init() {
  __asm volatile("cpsid i" ::: "memory");  // pending interrupts only wake WFI
  Reg(kBase + kPselTxd) = kPinTx;
  Reg(kBase + kPselRxd) = kPinRx;
  Reg(kBase + kBaudrate) = kBaud1M;
  Reg(kBase + kEnable) = kEnableUart;
  Reg(kBase + kEventsRxdRdy) = 0;
  Reg(kBase + kEventsTxdRdy) = 0;
  Reg(kBase + kIntenSet) = kIntenRxdRdy;
  Reg(nvic::kIser) = 1u << kIrq;
  Reg(kBase + kTasksStartRx) = 1;
  Reg(kBase + kTasksStartTx) = 1;
}

// Waits for one byte, asleep. The event and the pending interrupt are
// cleared before RXD is read: reading RXD raises both again if more bytes
// wait in the FIFO, and a pending interrupt makes the next WFI return at once.
inline std::uint8_t Read() {
  while (Reg(kBase + kEventsRxdRdy) == 0) __asm volatile("wfi" ::: "memory");
  Reg(kBase + kEventsRxdRdy) = 0;
  Reg(nvic::kIcpr) = 1u << kIrq;
  return static_cast<std::uint8_t>(Reg(kBase + kRxd));
}

// Sends one byte and waits until the UART has taken it.
inline void Write(std::uint8_t b) {
  Reg(kBase + kEventsTxdRdy) = 0;
  Reg(kBase + kTxd) = b;
  while (Reg(kBase + kEventsTxdRdy) == 0) {
  }
}
}  // namespace uart

namespace timer0 {
inline constexpr std::uint32_t kBase = 0x40008000u;
inline constexpr std::uint32_t kTasksStart = 0x000, kTasksClear = 0x00C, kTasksCapture0 = 0x040;
inline constexpr std::uint32_t kMode = 0x504, kBitmode = 0x508, kPrescaler = 0x510, kCc0 = 0x540;
inline constexpr std::uint32_t kModeTimer = 0, kBitmode32 = 3, kPrescaler1MHz = 4;  // 16 MHz / 2^4

inline void Init() {
  Reg(kBase + kMode) = kModeTimer;
  Reg(kBase + kBitmode) = kBitmode32;
  Reg(kBase + kPrescaler) = kPrescaler1MHz;
  Reg(kBase + kTasksClear) = 1;
  Reg(kBase + kTasksStart) = 1;
}

// Microseconds since Init (wraps after 71.6 min, as micros()).
inline std::uint32_t NowUs() {
  Reg(kBase + kTasksCapture0) = 1;
  return Reg(kBase + kCc0);
}
}  // namespace timer0

namespace rng {
inline constexpr std::uint32_t kBase = 0x4000D000u;
inline constexpr std::uint32_t kTasksStart = 0x000, kTasksStop = 0x004, kEventsValRdy = 0x100, kValue = 0x508;

// Four random bytes.
inline std::uint32_t Word() {
  std::uint32_t w = 0;
  Reg(kBase + kTasksStart) = 1;
  for (int i = 0; i < 4; ++i) {
    while (Reg(kBase + kEventsValRdy) == 0) {
    }
    Reg(kBase + kEventsValRdy) = 0;
    w = (w << 8) | (Reg(kBase + kValue) & 0xFFu);
  }
  Reg(kBase + kTasksStop) = 1;
  return w;
}
}  // namespace rng

}  // namespace xvert::pil::nrf51
