// The HIL server's link to the flight controller: the server's side
// (link::LinkSide::kServer) of the two-sided message link in drivers/
// (xvert/link/message_link.hpp), whose other side the FC emulator holds.
// The server's threads see only whole messages:
//
//   downlink thread  Send(message, seq)        one encoded Downlink
//   uplink thread    WaitReadable, Receive     one whole Uplink's bytes with
//                                              its receive time, or nothing
//
// so that the classification (LinkMonitor), the histograms, the latency log
// and the decoding and counting of bad input are one code path for UDP and
// CAN. The names below are the server's for the link's types.
#pragma once

#include "xvert/link/message_link.hpp"

namespace xvert::hil {

using FcTransport = link::LinkTransport;
using FcLinkConfig = link::MessageLinkConfig;
using FcLinkCounters = link::MessageLinkCounters;
using CanLinkStats = link::CanLinkStats;
using FcLink = link::MessageLink;
using link::ParseTransport;
using link::ToString;

}  // namespace xvert::hil
