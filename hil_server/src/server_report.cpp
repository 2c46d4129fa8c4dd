#include "xvert/hil/server.hpp"

#include <cstring>
#include <sstream>

#include "xvert/hil/report_text.hpp"
#include "xvert/rt/run_metadata.hpp"

namespace xvert::hil {

namespace {

std::string FormatCanLinkStats(const CanLinkStats& c) {
  std::ostringstream os;
  os << "  CAN frames sent " << c.frames_sent << " (refused " << c.frames_send_failed;
  if (c.last_send_errno != 0) os << ", last: " << std::strerror(c.last_send_errno);
  os << "), received " << c.frames_received << " (receive errors " << c.receive_errors
     << ", downlink id from another sender " << c.foreign_id << ")\n";
  os << "  CAN reassembly of the replies: " << ReassemblyText(c.reassembly) << "\n";
  return os.str();
}

std::string CanLinkStatsJson(const CanLinkStats& c) {
  std::ostringstream os;
  os << "{\"frames_sent\": " << c.frames_sent << ", \"frames_send_failed\": " << c.frames_send_failed
     << ", \"frames_received\": " << c.frames_received << ", \"receive_errors\": " << c.receive_errors
     << ", \"foreign_id\": " << c.foreign_id << ", \"uplink_reassembly\": " << ReassemblyJson(c.reassembly)
     << ", \"candump_log_lines\": " << c.log_lines << ", \"candump_log_dropped\": " << c.log_dropped
     << ", \"candump_log_failed\": " << c.log_failed << "}";
  return os.str();
}

// JSON key of a DecodeError: its ToString name (PROTOCOL.md) with spaces and
// dashes as underscores ("non-finite float" -> "non_finite_float"), as the
// emulator's stats JSON spells it.
std::string ReasonKey(link::DecodeError e) {
  std::string k = link::ToString(e);
  for (char& ch : k) {
    if (ch == ' ' || ch == '-') ch = '_';
  }
  return k;
}

}  // namespace

std::string FormatServerReport(const ServerOptions& o, const ServerResult& r) {
  std::ostringstream os;
  const LinkCounters& c = r.link;
  const std::string fc = r.link_description.empty()
                             ? "UDP " + o.udp.peer_address + ":" + std::to_string(o.udp.peer_port)
                             : r.link_description;
  os << "hil_server report: FC over " << fc << ", policy for a lost reply: "
     << ToString(o.policy) << ", late after " << double(o.monitor.late_after_ns) * 1e-6 << " ms, lost after "
     << double(o.monitor.lost_after_ns) * 1e-6 << " ms, " << r.runs << " simulator run(s)\n";
  os << "  frames sent " << c.frames_sent << ": replies on time " << c.on_time << ", late " << c.late << ", lost "
     << c.lost << ", still outstanding " << c.outstanding << "; duplicate " << c.duplicate << ", out of order "
     << c.out_of_order << ", after loss " << c.after_loss << ", unknown " << c.unknown << ", FC reboots "
     << c.reboots << "\n";
  os << "  rejected: rejected source " << r.rejected_source << ", wrong run " << r.wrong_run;
  for (size_t i = 1; i < r.decode_errors.size(); ++i) {
    if (r.decode_errors[i]) os << ", " << link::ToString(static_cast<link::DecodeError>(i)) << " " << r.decode_errors[i];
  }
  os << "; failsafe commands " << r.failsafe_commands << ", send failures " << r.send_failed;
  if (r.unpaired_runs) os << ", runs whose command writer never paired with the simulator " << r.unpaired_runs;
  os << ", frames with sensors clamped to the wire ranges " << r.sensors_clamped << "\n";
  if (r.transport == FcTransport::kCan) os << FormatCanLinkStats(r.can);
  if (!o.candump_log_path.empty())
    os << "  candump log: " << o.candump_log_path << " (" << r.can.log_lines << " frames, " << r.can.log_dropped
       << " dropped for a full queue, " << r.can.log_failed << " write failures)\n";
  os << "  [us]\n";
  os << LatencyLine("DDS hop out (rt_sim send -> server take)", r.dds_hop_out);
  os << LatencyLine("FC link round trip (send -> reply receive)", r.rtt);
  os << LatencyLine("FC processing (its receive -> send)", r.fc_time);
  os << LatencyLine("network (round trip - FC processing)", r.network);
  os << LatencyLine("server downlink (DDS take -> sendto returned)", r.server_downlink);
  os << LatencyLine("  server code (take -> sendto called)", r.server_downlink_code);
  os << LatencyLine("  kernel (inside sendto)", r.server_downlink_sendto);
  os << LatencyLine("server uplink (reply stamp -> command written)", r.server_uplink);
  os << LatencyLine("  kernel (stamp -> recvmsg returned)", r.server_uplink_wake);
  os << LatencyLine("  server code (recvmsg -> write called)", r.server_uplink_code);
  os << LatencyLine("  DDS (inside DataWriter::write)", r.server_uplink_write);
  os << "  link threads: " << r.placement << "; DDS threads: "
     << (r.dds_priority_granted ? "SCHED_FIFO " + std::to_string(o.dds_priority)
                                : std::string(o.dds_priority > 0 ? "SCHED_OTHER (SCHED_FIFO refused)" : "SCHED_OTHER"))
     << "\n";
  char b[160];
  std::snprintf(b, sizeof b, "  RFC 3550 jitter of the round trip %.1f us; CPU %.2f s over %.1f s (%.2f %% of one core)\n",
                r.jitter_ns * 1e-3, r.cpu_seconds, r.wall_seconds,
                r.wall_seconds > 0 ? 100.0 * r.cpu_seconds / r.wall_seconds : 0.0);
  os << b;
  if (!o.latency_log_path.empty())
    os << "  latency log: " << o.latency_log_path << " (" << r.log_rows << " rows written, " << r.log_rows_on_disk
       << " on disk, " << r.log_dropped << " dropped for a full queue, " << r.log_write_lost << " lost to failed writes"
       << (r.log_write_error.empty() ? "" : " (" + r.log_write_error + ")") << ", " << r.log_rotations
       << " rotations)" << (r.lost_rows() ? ": ROWS LOST" : "") << "\n";
  if (r.summary_lines_lost > 0) os << "  soak summaries: " << r.summary_lines_lost << " lines LOST to failed writes\n";
  if (r.telemetry_dropped > 0)
    os << "  FC telemetry: " << r.telemetry_written << " written, " << r.telemetry_dropped
       << " dropped for a full queue (best effort: a stalled DDS)\n";
  os << "  frames taken from DDS " << r.frames_taken << ", missed (gaps in the sequence) " << r.frames_missed;
  if (r.joined_at_seq > 0) os << "; joined the simulator's run at frame " << r.joined_at_seq << " (the frames before were not this server's)";
  os << "\n";
  return os.str();
}

std::string ServerReportJson(const ServerOptions& o, const ServerResult& r) {
  const LinkCounters& c = r.link;
  std::ostringstream os;
  os << "{\n  \"transport\": \"" << ToString(r.transport) << "\",\n  \"policy\": \"" << ToString(o.policy)
     << "\",\n  \"runs\": " << r.runs
     << ",\n  \"frames_sent\": " << c.frames_sent << ",\n  \"on_time\": " << c.on_time << ",\n  \"late\": " << c.late
     << ",\n  \"lost\": " << c.lost << ",\n  \"outstanding\": " << c.outstanding << ",\n  \"duplicate\": " << c.duplicate
     << ",\n  \"out_of_order\": " << c.out_of_order << ",\n  \"after_loss\": " << c.after_loss
     << ",\n  \"unknown\": " << c.unknown << ",\n  \"reboots\": " << c.reboots
     << ",\n  \"rejected_source\": " << r.rejected_source << ",\n  \"wrong_run\": " << r.wrong_run
     << ",\n  \"decode_errors\": {";
  for (size_t i = 1; i < r.decode_errors.size(); ++i)
    os << (i > 1 ? ", " : "") << "\"" << ReasonKey(static_cast<link::DecodeError>(i)) << "\": " << r.decode_errors[i];
  os << "},\n  \"failsafe_commands\": " << r.failsafe_commands << ",\n  \"commands_published\": "
     << r.commands_published << ",\n  \"unpaired_runs\": " << r.unpaired_runs << ",\n  \"send_failed\": "
     << r.send_failed << ",\n  \"jitter_ns\": " << r.jitter_ns
     << ",\n  \"dds_hop_out\": " << LatencyJson(r.dds_hop_out) << ",\n  \"rtt\": " << LatencyJson(r.rtt)
     << ",\n  \"fc_time\": " << LatencyJson(r.fc_time) << ",\n  \"network\": " << LatencyJson(r.network)
     << ",\n  \"server_downlink\": " << LatencyJson(r.server_downlink)
     << ",\n  \"server_downlink_code\": " << LatencyJson(r.server_downlink_code)
     << ",\n  \"server_downlink_sendto\": " << LatencyJson(r.server_downlink_sendto)
     << ",\n  \"server_uplink\": " << LatencyJson(r.server_uplink)
     << ",\n  \"server_uplink_wake\": " << LatencyJson(r.server_uplink_wake)
     << ",\n  \"server_uplink_code\": " << LatencyJson(r.server_uplink_code)
     << ",\n  \"server_uplink_write\": " << LatencyJson(r.server_uplink_write)
     << ",\n  \"placement\": " << rt::JsonQuote(r.placement)
     << ",\n  \"dds_priority\": " << (r.dds_priority_granted ? o.dds_priority : 0) << ",\n  \"cpu_seconds\": " << r.cpu_seconds << ",\n  \"wall_seconds\": " << r.wall_seconds
     << ",\n  \"log_rows\": " << r.log_rows << ",\n  \"log_dropped\": " << r.log_dropped
     << ",\n  \"log_write_lost\": " << r.log_write_lost << ",\n  \"log_rows_on_disk\": " << r.log_rows_on_disk
     << ",\n  \"log_write_error\": " << rt::JsonQuote(r.log_write_error)
     << ",\n  \"rows_lost\": " << (r.lost_rows() ? "true" : "false")
     << ",\n  \"log_rotations\": " << r.log_rotations << ",\n  \"log_lines\": " << r.log_lines
     << ",\n  \"log_lines_dropped\": " << r.log_lines_dropped << ",\n  \"frames_taken\": " << r.frames_taken
     << ",\n  \"frames_missed\": " << r.frames_missed << ",\n  \"joined_at_seq\": " << r.joined_at_seq << ",\n  \"summaries\": " << r.summaries
     << ",\n  \"summary_lines_lost\": " << r.summary_lines_lost
     << ",\n  \"telemetry_written\": " << r.telemetry_written << ",\n  \"telemetry_dropped\": " << r.telemetry_dropped
     << ",\n  \"summary_every_s\": " << o.summary_every_s;
  if (r.transport == FcTransport::kCan) os << ",\n  \"can\": " << CanLinkStatsJson(r.can);
  os << ",\n  \"metadata\": " << rt::ToJson(rt::CollectRunMetadata()) << "\n}\n";
  return os.str();
}

}  // namespace xvert::hil
