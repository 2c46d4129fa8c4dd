// The server's own time, whole session, measured on its clock exchange by
// exchange, and its parts, which add up to the whole exchange by exchange
// (ServerResult names them):
//   downlink = code (take -> sendto called) + sendto (inside the kernel's
//              sendto)                             measured by DownlinkPath
//   uplink   = wake (reply's receive stamp -> recvmsg returned) + code
//              (recvmsg returned -> DataWriter::write called) + write
//              (inside DDS's write)                measured by UplinkPath
// The two code parts are the server's own processing; the others are the
// kernel's and the middleware's.
//
// Threads: the uplink thread only. Real-time safe.
#pragma once

#include <cstdint>

#include "xvert/hil/server.hpp"
#include "xvert/rt/latency_histogram.hpp"

namespace xvert::hil {

class ServerTime {
 public:
  // One frame's downlink: sendto returned - taken, and the part inside sendto.
  void AddDownlink(std::int64_t total_ns, std::int64_t sendto_ns) {
    downlink_.Record(total_ns);
    downlink_code_.Record(total_ns - sendto_ns);
    downlink_sendto_.Record(sendto_ns);
  }
  // One forwarded reply: its receive stamp, recvmsg returned, write called,
  // write returned.
  void AddUplink(std::int64_t rx_ns, std::int64_t returned_ns, std::int64_t write_ns, std::int64_t written_ns) {
    uplink_.Record(written_ns - rx_ns);
    uplink_wake_.Record(returned_ns - rx_ns);
    uplink_code_.Record(write_ns - returned_ns);
    uplink_write_.Record(written_ns - write_ns);
  }

  const rt::LatencyHistogram& downlink() const { return downlink_; }
  const rt::LatencyHistogram& uplink() const { return uplink_; }
  // The server_downlink* and server_uplink* summaries into r.
  void Summarise(ServerResult* r) const;

 private:
  rt::LatencyHistogram downlink_, uplink_, downlink_code_, downlink_sendto_, uplink_wake_, uplink_code_,
      uplink_write_;
};

}  // namespace xvert::hil
