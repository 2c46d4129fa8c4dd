// Soak summaries (ServerOptions::summary_every_s; 0: none): every period,
// on the grid from the start (windows of equal length; after a stall the
// grid skips ahead), and once more at the end (final). Each is a text line
// on stderr and, with summary_jsonl_path, a JSON line there, with the
// window's (since the previous summary) and the whole run's counts and
// round-trip percentiles, the jitter and the process's RSS, in the rig's one
// soak-summary form (rt::SoakLines, xvert/rt/soak_lines.hpp: every line
// flushed, a lost one counted and said once).
//
// Threads: the uplink thread only. Not real-time safe (formats strings,
// reads /proc): it runs between exchanges, a few times a minute.
#pragma once

#include <cstdint>
#include <string>

#include "xvert/hil/link_monitor.hpp"
#include "xvert/hil/server.hpp"
#include "xvert/rt/latency_histogram.hpp"
#include "xvert/rt/soak_lines.hpp"

namespace xvert::hil {

// The whole run's figures at the moment of a summary.
struct SoakTotals {
  LinkCounters link;
  rt::LatencySummary rtt;
  double jitter_ns = 0.0;
  std::uint64_t frames_taken = 0, frames_missed = 0, commands_published = 0, log_rows = 0, log_dropped = 0,
                log_rotations = 0;
};

class SoakSummary {
 public:
  SoakSummary(const ServerOptions& o, std::int64_t start_ns);
  SoakSummary(const SoakSummary&) = delete;
  SoakSummary& operator=(const SoakSummary&) = delete;

  // Opens summary_jsonl_path (when summaries are on and it is given).
  // False, with the reason, when it cannot.
  bool Open(std::string* error);
  void Close();

  bool enabled() const { return period_ns_ > 0; }
  std::int64_t next_due_ns() const { return enabled() ? next_ns_ : INT64_MAX; }
  // True when one is due at now_ns; the grid moves on.
  bool Due(std::int64_t now_ns);

  // A frame's first reply's round trip, for the window.
  void RecordRtt(std::int64_t rtt_ns) { rtt_window_.Record(rtt_ns); }
  // Writes one, at now_ns, of the totals then; starts the next window.
  void Write(bool final_window, std::int64_t now_ns, const SoakTotals& t);
  std::uint64_t written() const { return lines_.index(); }
  std::uint64_t lines_lost() const { return lines_.lines_lost(); }

 private:
  // The live line of summary `index` (after the JSON line: the memory it read).
  void PrintLine(bool final_window, std::uint64_t index, double window_s, const SoakTotals& t,
                 const rt::LatencySummary& w) const;

  const std::string jsonl_path_;
  const std::int64_t period_ns_;
  std::int64_t next_ns_;
  rt::SoakLines lines_{"hil_server"};
  SoakTotals previous_;                // at the previous summary
  rt::LatencyHistogram rtt_window_;
};

}  // namespace xvert::hil
