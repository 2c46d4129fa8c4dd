// The processor-in-the-loop flight controller: the portable flight code and
// the FC-link protocol, cross-compiled for the Cortex-M0 of QEMU's
// `microbit` machine (nRF51822), with the board's W5500 and UDP replaced by
// the UART and COBS framing (xvert/link/cobs.hpp). xvert_pil_bridge maps the
// rig's UDP datagrams to these frames and back, one frame per datagram.
//
// Per frame, what the sketch (controllers/arduino/xvert_fc/xvert_fc.ino)
// does per datagram:
//   bytes up to the 0x00 delimiter -> CobsDecode -> DecodeDownlink
//   -> xvert::fc::Exchange (new run_id: Reset; FlightController::Step; the
//      reply's fields) -> EncodeUplink -> CobsEncode -> bytes + 0x00.
// A frame that does not unstuff or does not decode is dropped, counted by
// reason and not answered. fc_proc_ns is TIMER0 (1 MHz) from the frame's
// delimiter to just before the reply's first byte (1 us resolution, at
// least 1), on QEMU's virtual clock: with -icount the instructions the step
// took at the shift's rate, without it the host time QEMU took.
//
// The parameters are compiled in (xvert_fc_params.hpp from
// xvert_gen_fc_params, found on the include path: one image per
// controller, as the board has one). Built by scripts/pil_image.sh.
#include <cstddef>
#include <cstdint>

#include "nrf51.hpp"
#include "xvert/ctrl/flight_controller.hpp"
#include "xvert/fc/exchange.hpp"
#include "xvert/link/cobs.hpp"
#include "xvert/link/protocol.hpp"
#include "xvert_fc_params.hpp"

namespace ctrl = xvert::ctrl;
namespace xfc = xvert::fc;
namespace xlink = xvert::link;
namespace nrf51 = xvert::pil::nrf51;

namespace {

// One byte more than the largest message, so an oversized one is seen as such.
constexpr std::size_t kRxCapacity = xlink::kMaxMessageSize + 1;
constexpr std::size_t kFrameCapacity = xlink::CobsMaxEncodedSize(kRxCapacity);

// Firmware state: one struct, no other mutable globals (as the sketch).
struct State {
  ctrl::FlightController fc;
  const char* config_error = nullptr;
  xfc::ExchangeState exchange;
  xlink::CobsFrameCollector<kFrameCapacity> collector;
  std::uint32_t frames = 0;
  std::uint32_t bad_frames = 0;  // did not unstuff (or longer than any message)
  std::uint32_t drops[xlink::kDecodeErrorCount] = {};
  std::uint8_t rx[kRxCapacity];
  std::uint8_t tx[xlink::kUplinkSize];
  std::uint8_t tx_frame[xlink::CobsMaxEncodedSize(xlink::kUplinkSize)];
};
State g;

// A random, non-zero boot_id, different at every power-on.
std::uint32_t MakeBootId() {
  std::uint32_t id = 0;
  while (id == 0) id = nrf51::rng::Word();
  return id;
}

void HandleFrame(std::uint32_t t_rx_us) {
  ++g.frames;
  const long n = xlink::CobsDecode(g.collector.frame(), g.collector.size(), g.rx, sizeof g.rx);
  if (n < 0) {
    ++g.bad_frames;
    return;
  }
  xlink::Downlink d;
  const auto len = static_cast<std::size_t>(n);
  const xlink::DecodeError e =
      len > xlink::kMaxMessageSize ? xlink::DecodeError::kTooLong : xlink::DecodeDownlink(g.rx, len, &d);
  if (e != xlink::DecodeError::kOk) {
    ++g.drops[static_cast<std::size_t>(e)];
    return;
  }

  xlink::Uplink u;
  xfc::Exchange(g.fc, g.exchange, d, &u);

  std::uint32_t proc_us = nrf51::timer0::NowUs() - t_rx_us;
  if (proc_us == 0) proc_us = 1;  // 0 would read as "not measured"
  u.fc_proc_ns = proc_us < 4294967u ? proc_us * 1000u : 0xFFFFFFFFu;
  const std::size_t m = xlink::EncodeUplink(u, g.tx, sizeof g.tx);
  const std::size_t f = xlink::CobsEncode(g.tx, m, g.tx_frame, sizeof g.tx_frame);
  for (std::size_t i = 0; i < f; ++i) nrf51::uart::Write(g.tx_frame[i]);
  nrf51::uart::Write(xlink::kCobsDelimiter);
}

}  // namespace

int main() {
  nrf51::uart::Init();
  nrf51::timer0::Init();
  g.config_error = g.fc.Configure(xvert::fc_params::kFlightControllerParams);
  xfc::Boot(g.fc, g.exchange, MakeBootId());
  for (;;) {
    const std::uint8_t b = nrf51::uart::Read();
    if (!g.collector.Push(b)) continue;
    const std::uint32_t t_rx_us = nrf51::timer0::NowUs();
    // Parameters refused: never answer (the server sees a dead FC).
    if (g.config_error != nullptr) continue;
    HandleFrame(t_rx_us);
  }
}
