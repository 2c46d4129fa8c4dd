// What xvert_fc_emulator says when its loop has ended: the tail every exit
// summary line shares (processing-time percentiles, boots, run resets, the
// run's length), the drops by reason, and the stats JSON (--stats-json):
// the run's configuration lines, the FC's counters, the link's counters in
// UdpTransport::Counters' terms (over CAN the CAN transport's, mapped), the
// modelled M0+ times applied and the processing-time percentiles.
// A DecodeError's label is its ToString with spaces and dashes as
// underscores ("too short" -> "too_short"), so that labels follow the codec.
#pragma once

#include <string>

#include "emulated_fc.hpp"
#include "emulator_options.hpp"
#include "emulator_setup.hpp"
#include "xvert/link/udp_transport.hpp"

namespace xvert::emulator {

std::string ReasonKey(link::DecodeError e);

// "too_short 2, bad_magic 1": the reasons that dropped any ("" when none).
std::string DropList(const EmulatedFc::Stats& s);

// "proc p50 .. us p99 .. us max .. us, N boot(s), N run reset(s), T s" and
// the notes on an interruption and on the M0+ times, with the newline.
std::string SummaryTail(const EmulatedFc::Stats& s, double elapsed_s, bool interrupted);

// The stats JSON's lines on the run's configuration, up to the --m0-time
// table's; udp_bind: the UDP socket's "address:port" (its lines on the
// vehicle, the socket and the server), null over CAN.
std::string ConfigJson(const EmulatorOptions& o, const EmulatorSetup& s, const std::string* udp_bind);

// Writes the stats JSON to path: 0, or 1 with a line on stderr when it
// cannot.
int WriteStatsJson(const std::string& path, const std::string& config_json, const EmulatedFc& fc,
                   const link::UdpTransport::Counters& c, double elapsed_s, bool interrupted);

}  // namespace xvert::emulator
