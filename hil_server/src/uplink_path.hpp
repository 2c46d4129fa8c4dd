// The uplink: one message from the FC -> checked -> classified -> the
// command of its frame on DDS, timed; a latency-log row for every reply
// classified.
//
//   checked     it decodes (a message larger than an uplink is `too long`,
//               PROTOCOL.md, with its real size: the transport reads with
//               MSG_TRUNC) and answers the current run; else it is dropped,
//               counted by reason (decode_errors, wrong_run) and logged
//               (RejectionLog): bad input never reaches the simulator and
//               never stops the loop
//   classified  LinkMonitor::OnReply; a reboot is logged, an unknown frame
//               logged as a rejection; a frame's first reply's round trip
//               goes into the status line's and the soak summary's windows
//   forwarded   the command of a frame's first reply, unless a newer frame
//               has already been answered (the simulator would ignore it
//               anyway): the ActuatorCommand, timed (ServerTime: the reply's
//               receive stamp, recvmsg returned, write called, write
//               returned), then the FC's telemetry, handed to its own
//               thread (TelemetryPublisher)
//
// Threads: the uplink thread only.
#pragma once

#include <array>
#include <cstdint>

#include "command_publisher.hpp"
#include "latency_log_writer.hpp"
#include "link_session.hpp"
#include "link_stats_publisher.hpp"
#include "log_lines.hpp"
#include "rejection_log.hpp"
#include "server_time.hpp"
#include "soak_summary.hpp"
#include "telemetry_publisher.hpp"
#include "xvert/dds/participant.hpp"
#include "xvert/hil/fc_link.hpp"
#include "xvert/link/protocol.hpp"
#include "xvert_msgs.h"

namespace xvert::hil {

class UplinkPath {
 public:
  // What a reply reaches; every part outlives the path.
  struct Parts {
    LinkSession& session;
    CommandPublisher& commands;
    TelemetryPublisher& telemetry;
    ServerTime& time;
    LatencyLogWriter& rows;
    LogLines& lines;
    LinkStatsPublisher& stats;
    SoakSummary& soak;
  };
  explicit UplinkPath(const Parts& p) : p_(p), rejections_(p.lines) {}

  // One message the FC link received: dg, and its dg.len bytes.
  void OnMessage(const FcLink::Message& dg, const std::uint8_t* bytes);
  // Newly seen rejected sources, logged once each.
  void NoteNewSources(FcLink& fc) { rejections_.NoteNewSources(fc); }

  // Messages dropped here (not decoded, another run's).
  std::uint64_t rejected() const;
  // decode_errors and wrong_run into r.
  void Count(ServerResult* r) const;

 private:
  bool Check(const FcLink::Message& dg, const std::uint8_t* bytes, link::Uplink* u);
  void Forward(const link::Uplink& u, const FcLink::Message& dg);

  Parts p_;
  RejectionLog rejections_;
  std::array<std::uint64_t, link::kDecodeErrorCount> decode_errors_{};
  std::uint64_t wrong_run_ = 0;
};

}  // namespace xvert::hil
