// The pieces every link report prints (hil_server's, xvert_can_replay's):
// a latency summary as a text line and as JSON, the CAN reassembly counters
// likewise. One spelling, so that reports from the live link and from a
// replayed log read the same.
#pragma once

#include <string>

#include "xvert/link/can_mapping.hpp"
#include "xvert/rt/latency_histogram.hpp"
#include "xvert/rt/latency_json.hpp"

namespace xvert::hil {

// "  <name padded>  n ...  min ...  p50 ... [us]\n"
std::string LatencyLine(const char* name, const rt::LatencySummary& s);
// A distribution's JSON object, the project's one form (xvert/rt/latency_json.hpp).
using rt::LatencyJson;

std::string ReassemblyText(const link::Reassembler::Counters& c);
std::string ReassemblyJson(const link::Reassembler::Counters& c);

}  // namespace xvert::hil
