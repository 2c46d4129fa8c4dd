// Offline replay of a candump log of the FC link (both directions: recorded
// on a rig with `candump -l can0`, or by xvert_hil_server --candump-log):
// the frames go, in file order, through the same reassembly as the live CAN
// link (link::CanMessageReceiver) and the same decoder, and the exchanges
// they rebuild through the same LinkMonitor as the server, so that the
// report has the same round-trip percentiles and the same classes (on time,
// late, lost, duplicate, out of order, after loss, unknown, reboots).
//
// The clock is the log's: a downlink is sent at the stamp of its first
// fragment, a reply arrives at the stamp of its last one (the server's live
// measurement: send stamp before the first frame goes out, kernel stamp of
// the last reply frame). candump stamps with microsecond resolution; a log
// recorded by a third node on the bus sees the bus, not the server's
// socket queues, so its round trips are a few tens of microseconds shorter
// than the server's own. Lateness and loss are decided on the log's time
// (a frame is lost when the log has gone lost_after_ns past its send with
// no reply).
//
// Not real-time (reads a file, allocates): an offline tool.
#pragma once

#include <array>
#include <cstdint>
#include <istream>
#include <string>
#include <vector>

#include "xvert/hil/link_monitor.hpp"
#include "xvert/link/can_link.hpp"
#include "xvert/rt/latency_histogram.hpp"

namespace xvert::hil {

struct CanReplayOptions {
  std::uint32_t base_id = link::kCanDefaultBaseId;
  std::string iface;  // only this interface's lines; "" = all
  LinkMonitorConfig monitor;
};

// One exchange as the replay settled it: answered (first reply) or lost.
struct CanReplayExchange {
  std::uint32_t run_id = 0;
  std::uint32_t seq = 0;
  std::int64_t send_ns = 0;  // the log's stamp of the downlink's first fragment
  std::int64_t rx_ns = 0;    // of the reply's last fragment; 0 when lost
  std::int64_t rtt_ns = 0;
  std::int64_t fc_ns = 0;
  std::uint32_t boot_id = 0;
  bool lost = false;
  ReplyClass cls = ReplyClass::kOnTime;  // when not lost
  bool out_of_order = false;
};

struct CanReplayResult {
  // The log.
  std::uint64_t lines = 0, frames = 0, bad_lines = 0, other_iface = 0, time_steps_back = 0;
  std::vector<std::string> errors;  // the first malformed lines, "NAME:LINE: reason"
  double span_s = 0.0;              // last stamp - first stamp
  // The mapping and the codec.
  link::CanMessageReceiver::Counters can{};
  std::array<std::uint64_t, link::kDecodeErrorCount> downlink_decode_errors{}, uplink_decode_errors{};
  std::uint64_t downlinks = 0, uplinks = 0;
  // The exchanges, as the server classifies them.
  std::uint64_t runs = 0, other_run = 0;
  LinkCounters link;
  double jitter_ns = 0.0;
  rt::LatencySummary rtt, fc_time, network;
  std::vector<CanReplayExchange> exchanges;  // in the order they were settled; duplicates etc. are counted only
};

// name is used in error lines.
CanReplayResult ReplayCandump(std::istream& in, const std::string& name, const CanReplayOptions& o);
std::string FormatCanReplayReport(const std::string& name, const CanReplayOptions& o, const CanReplayResult& r);
std::string CanReplayJson(const CanReplayOptions& o, const CanReplayResult& r);

}  // namespace xvert::hil
