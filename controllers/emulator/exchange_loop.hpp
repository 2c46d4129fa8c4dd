// The emulator's exchange loop, over the FC's side (link::LinkSide::kFc) of
// the two-sided message link the server holds the other side of
// (xvert/link/message_link.hpp): UDP (--transport udp, the default) bound to
// --bind:--port and accepting datagrams from --server only ('' : any
// source), or CAN (--transport can: --can-if, --can-fd, --can-base-id; the
// downlink's frames reassembled, the reply fragmented on the uplink id, the
// fragment headers carrying echo_seq mod 8). Each whole downlink is the
// FC's (EmulatedFc::HandleMessage), timed from its kernel receive stamp
// (SO_TIMESTAMPNS, or the CAN frame's) unless --user-rx-timestamps, and
// answered on the link: over UDP to the downlink's source. A rejected
// source (UDP: another address; CAN: the uplink's id from another node) is
// one line on stderr, the first time only (none with --quiet). With
// --summary-every-s S a soak summary every S seconds and a final one
// (soak_summary.hpp), over either transport.
//
// Run(): open the link, install the stop handlers, place the thread
// (loop_thread.hpp), the start-up line (not with --quiet), the loop until
// --duration, SIGINT or SIGTERM, the exit summary and the stats JSON. Its
// exit status: 0; 1 when the stats JSON cannot be written; 2 when the link
// or the summary file cannot be opened (or a bad --can-base-id); 4 when
// soak summary lines were lost to failed writes. The loop is real-time
// safe: it never allocates; it writes to stderr only on the first drop of
// each kind and on the first rejected source, and the soak lines into a
// preallocated stdio buffer.
#pragma once

#include <memory>
#include <string>

#include "emulated_fc.hpp"
#include "emulator_options.hpp"
#include "emulator_setup.hpp"
#include "soak_summary.hpp"
#include "xvert/link/message_link.hpp"
#include "xvert/rt/realtime.hpp"

namespace xvert::emulator {

// The FC side's link of the options. False, the reason printed, for a bad
// --transport or --can-base-id (an even id at most 0x7FE, in C notation:
// 0x120, 288).
bool MakeLinkConfig(const EmulatorOptions& o, link::MessageLinkConfig* c);

class ExchangeLoop {
 public:
  ExchangeLoop(EmulatedFc& fc, const EmulatorOptions& o, const EmulatorSetup& s, const link::MessageLinkConfig& c)
      : fc_(fc), o_(o), s_(s), cfg_(c) {}

  int Run();

 private:
  bool Open();
  void PrintStartLine() const;
  bool OpenSummary();
  void Loop();
  void PrintSummary() const;
  int WriteJson() const;
  bool can() const { return cfg_.transport == link::LinkTransport::kCan; }

  EmulatedFc& fc_;
  const EmulatorOptions& o_;
  const EmulatorSetup& s_;
  link::MessageLinkConfig cfg_;
  std::unique_ptr<link::MessageLink> link_;
  rt::RealtimeGrant grant_;
  std::string rt_note_;
  SoakSummary summary_;
  std::int64_t summary_ns_ = 0;  // --summary-every-s (0: no summaries)
  double elapsed_s_ = 0.0;
};

}  // namespace xvert::emulator
