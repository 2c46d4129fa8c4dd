// Soak summaries (RtLoop::Config::summary_period_steps > 0), written by the
// publisher thread. Per window: a text line on stderr and, when a path is
// given (NodeOptions::summary_jsonl_path), a JSON line with the window's
// counts (the difference of two cumulative snapshots) and distributions
// beside the whole run's, the process's memory and the repetitions so far;
// per repetition of a repeating maneuver, a line with its tracking metrics.
//
// Each JSON line is flushed; a line that did not reach the kernel whole is
// counted lost (said once, live). A torn line is possible only on a failed
// flush; the project's readers skip a line that does not parse and count it.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "node.hpp"
#include "xvert/rt/process_memory.hpp"

namespace xvert::sim::node {

class SoakSummary {
 public:
  SoakSummary() = default;
  SoakSummary(const SoakSummary&) = delete;
  SoakSummary& operator=(const SoakSummary&) = delete;
  ~SoakSummary() { Close(); }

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
  // The window's counts as JSON members: those of c less those of p.
  static std::string Counts(const LoopStatsPod& c, const LoopStatsPod& p, std::uint64_t frames, std::uint64_t taken);
  void PrintLine(const LoopStatsPod& st, bool final_window, std::uint64_t frames, const RepetitionStats& reps,
                 std::int64_t now_ns, const rt::ProcessMemory& mem) const;
  std::string JsonLine(const LoopStatsPod& st, bool final_window, std::uint64_t frames, std::uint64_t taken,
                       const RepetitionStats& reps, std::int64_t now_ns, const rt::ProcessMemory& mem) const;
  void Put(const std::string& line);

  std::FILE* jsonl_ = nullptr;
  std::uint64_t index_ = 0;
  std::int64_t t0_ns_ = 0;
  std::int64_t last_ns_ = 0;
  LoopStatsPod prev_;
  std::uint64_t prev_frames_ = 0, prev_taken_ = 0;
  std::uint64_t lines_lost_ = 0;
};

}  // namespace xvert::sim::node
