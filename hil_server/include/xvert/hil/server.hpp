// The HIL server: the bridge between the simulator's DDS topics and the
// flight controller's link (UDP, or CAN / CAN FD: fc_link.hpp), timing every
// exchange.
//
//   downlink thread  SensorFrame (DDS) -> Downlink datagram -> FC
//   uplink thread    FC -> Uplink datagram -> ActuatorCommand + FcTelemetry
//                    (DDS); the LinkMonitor classifies each reply; frames
//                    without a reply get the missing-reply policy; link
//                    statistics go out once a second
//   log thread       one CSV row per exchange (latency log)
//
// Bad input (a datagram that does not decode, from another address, of the
// wrong size, from another run) is dropped, counted by reason and named in a
// log line; it never reaches the simulator and never stops the loop.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>

#include "xvert/dds/participant.hpp"
#include "xvert/hil/fc_link.hpp"
#include "xvert/hil/link_monitor.hpp"
#include "xvert/link/protocol.hpp"
#include "xvert/link/udp_transport.hpp"
#include "xvert/rt/latency_histogram.hpp"

namespace xvert::hil {

// What the server sends the simulator for a frame whose reply is lost.
enum class MissingPolicy : std::uint8_t {
  kHold,   // nothing: the simulator holds the last command (zero-order hold)
  kHover,  // elevons centred, both throttles at the hover trim
  kCut     // elevons centred, throttle cut
};
const char* ToString(MissingPolicy p);
bool ParsePolicy(const std::string& s, MissingPolicy* p);

struct ServerOptions {
  dds::DdsConfig dds;
  FcTransport transport = FcTransport::kUdp;
  link::UdpConfig udp;             // transport udp: local bind and the FC's address
  link::CanConfig can;             // transport can: interface, base id, classic or FD
  std::string candump_log_path;    // transport can: every frame, candump -l format; empty: none
  LinkMonitorConfig monitor;
  MissingPolicy policy = MissingPolicy::kHold;
  bool reliable_streams = false;   // frames and commands RELIABLE, for lockstep runs (dds::Qos::kLockstep)
  float hover_tau = 0.8316f;       // tau_t0 of the trim, for kHover
  std::string latency_log_path;    // CSV, one row per exchange; empty: none
  // Soak runs: the latency log rotates (latency_log.csv.1 ... .keep, each
  // starting with the same '#' line and header) at this size or age
  // (0: never), keeping the newest `latency_log_keep` rotated files.
  std::uint64_t latency_log_max_bytes = 0;
  double latency_log_max_age_s = 0.0;
  int latency_log_keep = 4;
  // Soak summaries every this many seconds (0: none): a text line on stderr
  // and a JSON line in summary_jsonl_path (may be empty), each with the
  // window's and the whole run's counts and RTT percentiles and the RSS.
  double summary_every_s = 0.0;
  std::string summary_jsonl_path;
  // Named in the latency log's first line, so that a tool reading the log
  // (hil_tune) can refuse one from another rig or loop rate.
  std::string rig_name;
  double rate_hz = 0.0;
  std::string report_json_path;
  double duration_s = 0.0;         // 0: until stopped
  double stats_period_s = 1.0;
  int cpu = -1;                    // pin the server's threads
  // > 0: the downlink and uplink threads (not DDS's, not the log thread) run
  // SCHED_FIFO at this priority, so that on a loaded machine a compiler or a
  // neighbour does not sit between a frame and its downlink, or a reply and
  // its command. No mlockall. Refused (e.g. without CAP_SYS_NICE): they stay
  // SCHED_OTHER, and the report says so.
  int fifo_priority = 0;
  int dds_priority = 0;   // the DDS threads' SCHED_FIFO priority (0: SCHED_OTHER), rig loop.dds_priority
  bool progress = true;
  // Where the log lines go (bad input, reboots, new runs): written by the
  // log thread, never by the real-time threads. Null: stderr.
  std::FILE* log_stream = nullptr;
};

struct ServerResult {
  bool ok = false;
  std::string error;
  bool dds_priority_granted = false;  // the DDS threads run SCHED_FIFO at dds_priority
  LinkCounters link;
  double jitter_ns = 0.0;
  rt::LatencySummary rtt, fc_time, network, dds_hop_out;
  // The server's own time, measured on its clock per exchange:
  //   server_downlink  SensorFrame taken from DDS -> its downlink handed to
  //                    the kernel (sendto returned)
  //   server_uplink    the reply's receive stamp (the kernel's, as for the
  //                    round trip) -> its command handed to DDS
  //                    (DataWriter::write returned); forwarded replies only
  rt::LatencySummary server_downlink, server_uplink;
  // Their parts, each measured, adding up to the whole exchange by exchange:
  //   downlink = code (take -> sendto called) + sendto (inside the kernel's
  //              sendto; on loopback it also runs the receiver's side)
  //   uplink   = wake (receive stamp -> recvmsg returned: the kernel's
  //              delivery and the thread's wake-up) + code (recvmsg returned
  //              -> DataWriter::write called) + write (inside DDS's write)
  // The two code parts are the server's own processing; the others are the
  // kernel's and the middleware's, which the server's code does not decide.
  rt::LatencySummary server_downlink_code, server_downlink_sendto, server_uplink_wake, server_uplink_code,
      server_uplink_write;
  // Rejected replies by reason (drivers/PROTOCOL.md, "What each side does
  // on every error", names them): decode_errors indexed by
  // link::DecodeError (a datagram larger than an uplink is `too long`),
  // rejected_source, wrong_run.
  std::array<std::uint64_t, link::kDecodeErrorCount> decode_errors{};
  std::uint64_t rejected_source = 0;
  std::uint64_t wrong_run = 0;        // replies for another simulator run
  std::uint64_t log_lines = 0;        // log lines written
  std::uint64_t log_lines_dropped = 0;  // log lines lost to a full queue
  std::uint64_t failsafe_commands = 0;
  std::uint64_t commands_published = 0;
  std::uint64_t unpaired_runs = 0;    // runs whose first command went before the command writer paired with the simulator
  std::uint64_t send_failed = 0;
  std::uint64_t runs = 0;             // simulator runs seen (run_id changes)
  std::uint64_t log_rows = 0;
  std::uint64_t log_dropped = 0;      // latency-log rows lost to a full queue (a stalled disk)
  std::uint64_t log_rotations = 0;
  std::int64_t joined_at_seq = -1;     // the first frame taken was this one of a run in progress (-1: none)
  std::uint64_t log_write_lost = 0;   // latency-log rows whose write failed (a full disk): counted, undone
  std::uint64_t log_rows_on_disk = 0; // rows in the log and its rotated files still kept
  std::string log_write_error;        // the first write failure's reason
  std::uint64_t summary_lines_lost = 0;  // soak summary lines whose write failed
  std::uint64_t telemetry_written = 0;   // FcTelemetry samples written (only while a reader is matched)
  std::uint64_t telemetry_dropped = 0;   // ... not handed to DDS: the telemetry queue was full (a stalled DDS)
  // Rows lost anywhere between the link and the files (full queue, failed
  // write), or summary lines lost: the run is then not complete, and the
  // server's exit status says so.
  bool lost_rows() const { return log_dropped > 0 || log_write_lost > 0 || summary_lines_lost > 0; }
  std::uint64_t frames_taken = 0;     // SensorFrames taken from DDS
  std::uint64_t frames_missed = 0;    // SensorFrames never taken: gaps in a run's seq (best-effort DDS hop)
  std::uint64_t summaries = 0;        // soak summary windows written
  std::uint64_t sensors_clamped = 0;  // frames with a sensor beyond the wire format's range
  FcTransport transport = FcTransport::kUdp;
  std::string link_description;       // FcLink::Describe()
  std::uint64_t rejected_fragments = 0;  // CAN: frames the reassembly rejected (see can)
  CanLinkStats can;                   // CAN only: frames, reassembly by cause, candump log
  std::string placement;              // of the downlink and uplink threads, e.g. "SCHED_FIFO 70, cpu 0"
  double cpu_seconds = 0.0;           // process CPU time over the run
  double wall_seconds = 0.0;
};

ServerResult RunServer(const ServerOptions& o, const std::atomic<bool>* stop);
std::string FormatServerReport(const ServerOptions& o, const ServerResult& r);
std::string ServerReportJson(const ServerOptions& o, const ServerResult& r);

}  // namespace xvert::hil
