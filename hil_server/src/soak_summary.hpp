// Soak summaries (ServerOptions::summary_every_s; 0: none): every period,
// on the grid from the start (windows of equal length; after a stall the
// grid skips ahead), and once more at the end (final). Each is a text line
// on stderr and, with summary_jsonl_path, a JSON line there, with the
// window's (since the previous summary) and the whole run's counts and
// round-trip percentiles, the jitter and the process's RSS.
//
// Threads: the uplink thread only. Not real-time safe (formats strings,
// reads /proc): it runs between exchanges, a few times a minute.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "xvert/hil/link_monitor.hpp"
#include "xvert/hil/server.hpp"
#include "xvert/rt/latency_histogram.hpp"
#include "xvert/rt/process_memory.hpp"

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
  ~SoakSummary() { Close(); }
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
  std::uint64_t written() const { return written_; }

 private:
  void WriteJson(bool final_window, std::int64_t now_ns, const SoakTotals& t, const rt::LatencySummary& w,
                 const rt::ProcessMemory& mem);

  const std::string jsonl_path_;
  const std::int64_t period_ns_;
  const std::int64_t start_ns_;
  std::FILE* jsonl_ = nullptr;
  std::int64_t next_ns_, last_ns_;
  SoakTotals previous_;                // at the previous summary
  rt::LatencyHistogram rtt_window_;
  std::uint64_t written_ = 0;
};

}  // namespace xvert::hil
