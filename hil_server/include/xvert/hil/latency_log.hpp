// Reading what hil_server measured, for the tuning tools: the latency log
// (one CSV row per exchange, written by RunServer) or the final report
// (hil_server.json), turned into the delay the plant feels, a DelayModel
// for the batch closed loop.
//
// The age of the command the plant applies is the frame's DDS hop to the
// server, the server-FC round trip (the log's rtt_ns) and the command's DDS
// hop back. The log holds the middle term for every exchange; the two hops
// are added as one constant (`extra_delay_s`: measured by the server's
// report as dds_hop_out, taken twice, or given by hand). Lost frames become
// the model's loss; late replies keep their (long) delay, as the simulator
// applies them when they come; duplicates and replies to unknown frames
// carry no new command and are left out.
//
// Host-only; reading errors throw LatencyLogError, one line naming the file,
// the line and what is wrong.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "xvert/sim/delay_model.hpp"

namespace xvert::hil {

class LatencyLogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The log's first line: "# xvert latency log v1; rig R; partition P;
// rate_hz F; late_ms F; lost_ms F".
struct LatencyLogMeta {
  std::string rig;
  std::string partition;
  double rate_hz = 0.0;
  double late_ms = 0.0;
  double lost_ms = 0.0;
};

struct LatencyLogData {
  std::string path;
  LatencyLogMeta meta;
  std::vector<double> rtt_s;    // answered exchanges (on time and late), first replies
  std::uint64_t rows = 0;
  std::uint64_t on_time = 0, late = 0, lost = 0, duplicate = 0, after_loss = 0, unknown = 0, out_of_order = 0;
  std::uint64_t runs = 0;       // distinct run ids
  double send_period_s = 0.0;   // median spacing of consecutive frames (rate check)

  double loss_fraction() const {
    const double sent = static_cast<double>(rtt_s.size() + lost);
    return sent > 0.0 ? static_cast<double>(lost) / sent : 0.0;
  }
};

// Reads and checks the whole log. Throws LatencyLogError on a missing or
// empty file, a missing or malformed metadata line, a wrong header, a row
// with the wrong number of fields or a field that is not a number, or a log
// without a single answered exchange.
LatencyLogData ReadLatencyLog(const std::string& path);

// One log out of several files of one run: hil_server's rotated logs
// (latency_log.csv, .1, .2, ...; --latency-log-max-mb), each with its own
// metadata line and header. Throws LatencyLogError when their rig or loop
// rate differ. The send period is the median of the files'.
LatencyLogData MergeLatencyLogs(const std::vector<LatencyLogData>& parts);

// What the tuning run expects of the log; an empty rig or a zero rate is
// not checked.
struct LatencyLogExpect {
  std::string rig;
  double rate_hz = 0.0;
};
// Throws LatencyLogError when the log is from another rig, was written at
// another loop rate (its metadata or its frames' spacing, 10 % tolerance),
// or lost so much that no model can be drawn from it (>= 50 %).
void CheckLatencyLog(const LatencyLogData& log, const LatencyLogExpect& expect);

// The empirical model: each answered exchange's rtt plus extra_delay_s,
// resampled; the lost fraction as the loss.
sim::DelayModel DelayModelFromLog(const LatencyLogData& log, double extra_delay_s);

// The server's final report (hil_server.json): its rtt percentiles become a
// piecewise-linear quantile function, sampled at 1000 points (an
// approximation of the log's empirical model for when only the report was
// kept), lost / frames_sent the loss. `dds_hop_out_p50_s` receives the
// report's median DDS hop (for extra_delay_s). Throws LatencyLogError on a
// report that does not parse or lacks the fields.
sim::DelayModel DelayModelFromServerReport(const std::string& path, double extra_delay_s,
                                           double* dds_hop_out_p50_s = nullptr);

}  // namespace xvert::hil
