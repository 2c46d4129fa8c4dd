// --transport udp (the default): the emulator's exchange loop over one UDP
// socket, bound to --bind:--port and accepting datagrams from --server only
// ('' : any source). Each datagram from it is the FC's (EmulatedFc::Handle),
// answered to its source, timed from its kernel receive stamp (SO_TIMESTAMPNS)
// unless --user-rx-timestamps. A rejected source is one line on stderr, the
// first time only (none with --quiet). With --summary-every-s S a soak
// summary every S seconds and a final one (soak_summary.hpp).
//
// Run(): open the socket, install the stop handlers, place the thread
// (loop_thread.hpp), the start-up line (not with --quiet), the loop until
// --duration, SIGINT or SIGTERM, the exit summary and the stats JSON. Its
// exit status: 0; 1 when the stats JSON cannot be written; 2 when the
// socket or the summary file cannot be opened; 4 when soak summary lines
// were lost to failed writes. The loop is real-time safe:
// it never allocates; it writes to stderr only on the first drop of each
// kind and on a newly rejected source, and the soak lines into a
// preallocated stdio buffer.
#pragma once

#include <memory>
#include <string>

#include "emulated_fc.hpp"
#include "emulator_options.hpp"
#include "emulator_setup.hpp"
#include "soak_summary.hpp"
#include "xvert/link/udp_transport.hpp"
#include "xvert/rt/realtime.hpp"

namespace xvert::emulator {

class UdpExchangeLoop {
 public:
  UdpExchangeLoop(EmulatedFc& fc, const EmulatorOptions& o, const EmulatorSetup& s) : fc_(fc), o_(o), s_(s) {}

  int Run();

 private:
  bool Open();
  void PrintStartLine() const;
  bool OpenSummary();
  void Loop();
  void PrintSummary() const;
  int WriteJson() const;

  EmulatedFc& fc_;
  const EmulatorOptions& o_;
  const EmulatorSetup& s_;
  std::unique_ptr<link::UdpTransport> udp_;
  rt::RealtimeGrant grant_;
  std::string rt_note_;
  SoakSummary summary_;
  std::int64_t summary_ns_ = 0;  // --summary-every-s (0: no summaries)
  double elapsed_s_ = 0.0;
};

}  // namespace xvert::emulator
