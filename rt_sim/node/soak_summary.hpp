// Soak summaries (RtLoop::Config::summary_period_steps > 0), written by the
// publisher thread. Per window: a text line on stderr and, when a path is
// given (NodeOptions::summary_jsonl_path), a JSON line with the window's
// counts (the difference of two cumulative snapshots) and distributions
// beside the whole run's, the process's memory and the repetitions so far;
// per repetition of a repeating maneuver, a line with its tracking metrics.
//
// The JSON lines are the rig's one soak-summary form, written by
// rt::SoakLines (xvert/rt/soak_lines.hpp): flushed each, a line that did not
// reach the kernel whole counted lost and said once, live.
#pragma once

#include <cstdint>
#include <string>

#include "node.hpp"
#include "xvert/rt/soak_lines.hpp"

namespace xvert::sim::node {

class SoakSummary {
 public:
  SoakSummary() = default;
  SoakSummary(const SoakSummary&) = delete;
  SoakSummary& operator=(const SoakSummary&) = delete;

  // Opens the JSON lines file when summaries are on and a path is given.
  // False with *error set when it cannot be opened.
  bool Open(const NodeOptions& o, std::string* error);
  void Start();  // the first window begins now
  // The window that `st` (a snapshot with summary = true) closes; `frames`
  // published and commands `taken` so far.
  void Write(const LoopStatsPod& st, bool final_window, std::uint64_t frames, std::uint64_t taken,
             const RepetitionStats& reps);
  void WriteRepetition(std::uint64_t rep, bool valid, const TrackingMetrics& m, bool touched);
  void Close();
  // Closes the file; the lines lost into *r.
  void Finish(NodeResult* r);

 private:
  // The live line of summary `index`, after Write (the memory it read).
  void PrintLine(const LoopStatsPod& st, bool final_window, std::uint64_t frames, const RepetitionStats& reps,
                 std::uint64_t index, double window_s) const;

  rt::SoakLines lines_{"rt_sim"};
  LoopStatsPod prev_;
  std::uint64_t prev_frames_ = 0;
};

}  // namespace xvert::sim::node
