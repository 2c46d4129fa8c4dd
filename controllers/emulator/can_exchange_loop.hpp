// --transport can: the emulator's exchange loop over a SocketCAN interface
// (drivers/PROTOCOL.md, "CAN mapping"). The downlink's frames (id base) are
// reassembled; frames of any other id, the uplink id among them (another
// FC on the bus), are counted as foreign, the stats JSON's rejected source.
// Each complete downlink is the FC's (EmulatedFc::HandleMessage), stamped
// with the kernel's receive time of its last fragment, and the reply goes
// out fragmented on the uplink id (base + 1), the fragment headers carrying
// echo_seq mod 8. A fragment the interface refuses ends that reply: the rest
// would not make a message, and the server counts the frame lost. (No soak
// summaries over CAN yet.)
//
// Run(): open the socket, install the stop handlers, place the thread
// (loop_thread.hpp), the start-up line (not with --quiet), the loop until
// --duration, SIGINT or SIGTERM, the exit summary and the stats JSON. Its
// exit status: 0; 1 when the stats JSON cannot be written; 2 when the
// interface cannot be opened. The loop is real-time safe: it never
// allocates.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "emulated_fc.hpp"
#include "emulator_options.hpp"
#include "emulator_setup.hpp"
#include "xvert/link/can_link.hpp"
#include "xvert/link/can_transport.hpp"
#include "xvert/rt/realtime.hpp"

namespace xvert::emulator {

// The CAN link of the options: --can-if, --can-fd, --can-base-id (an even
// id at most 0x7FE, in C notation: 0x120, 288), the kernel's receive stamps
// unless --user-rx-timestamps. False, the reason printed, for a bad base id.
bool MakeCanConfig(const EmulatorOptions& o, link::CanConfig* c);

class CanExchangeLoop {
 public:
  CanExchangeLoop(EmulatedFc& fc, const EmulatorOptions& o, const EmulatorSetup& s, const link::CanConfig& can)
      : fc_(fc), o_(o), s_(s), can_(can), rx_(can.base_id, /*take_downlink=*/true, /*take_uplink=*/false) {}

  int Run();

 private:
  bool Open();
  void PrintStartLine() const;
  void Loop();
  // Puts one encoded reply on the bus; false when no frame or not all of
  // its frames went out. Real-time safe.
  bool SendReply(const std::uint8_t* tx, std::size_t n, std::uint32_t echo_seq);
  void PrintSummary() const;
  int WriteJson() const;

  EmulatedFc& fc_;
  const EmulatorOptions& o_;
  const EmulatorSetup& s_;
  link::CanConfig can_;
  std::unique_ptr<link::CanTransport> bus_;
  link::CanMessageReceiver rx_;
  rt::RealtimeGrant grant_;
  std::uint64_t reply_send_failed_ = 0;
  double elapsed_s_ = 0.0;
};

}  // namespace xvert::emulator
