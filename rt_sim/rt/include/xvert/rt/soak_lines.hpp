// The soak summaries' JSON Lines file, one writer for every process of the
// rig (rt_sim, hil_server, the FC emulator). Each summary is one object on
// one line:
//
//   {"process": P, "type": "summary", "index": i, "final": b, "unix_s": ..,
//    "elapsed_s": .., "window_s": .., "rss_kib": .., "hwm_kib": .., <head>,
//    "window": {<count>: <since the previous summary>, .., <dist>: {..}},
//    "total": {<count>: <since the start>, .., <total-only>, <dist>: {..}}
//    <, tail>}
//
// The process gives its counters cumulative (SoakCount, an array of n for a
// histogram's bins); the window's are their differences since the previous
// Write, kept here by position, so a process passes the same counters in the
// same order every time. Distributions come as each process measures them
// (SoakDistribution: the window's and the run's), in the project's one JSON
// form (latency_json.hpp). Other lines (rt_sim's per-repetition metrics) go
// through Put.
//
// No silent loss: every line is flushed; one that does not reach the kernel
// whole is counted (lines_lost) and said once on stderr. A torn line is
// possible only on a failed flush; the project's readers skip a line that
// does not parse and count it.
//
// Real-time: Write formats into a buffer held here and allocates nothing
// (with a caller's stdio buffer given to Open, the file's writes neither);
// it reads /proc (rt::ReadProcessMemory) and writes a file, so it belongs on
// a thread that may block, between exchanges. Threads: one at a time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>

#include "xvert/rt/latency_histogram.hpp"
#include "xvert/rt/process_memory.hpp"

namespace xvert::rt {

// A counter (n = 1) or an array of n counters, cumulative since the start.
struct SoakCount {
  const char* name;
  const std::uint64_t* values;
  int n = 1;
};

// A distribution: the window's and the whole run's.
struct SoakDistribution {
  const char* name;
  LatencySummary window, total;
};

// A number of the head (or of "total" only): printed as %.17g, so integers
// up to 2^53 print exactly.
struct SoakNumber {
  const char* name;
  double value;
};

class SoakLines {
 public:
  static constexpr int kMaxCounters = 64;        // counters in all, an array's elements each one
  static constexpr std::size_t kLineBytes = 16384;

  // process: the "process" member, and the tag of the live line.
  explicit SoakLines(const char* process) : process_(process) {}
  SoakLines(const SoakLines&) = delete;
  SoakLines& operator=(const SoakLines&) = delete;
  ~SoakLines() { Close(); }

  // Opens path for writing (an empty path: no file, and true); with buffer,
  // the file's stdio buffer (fully buffered, flushed each line). False with
  // *error set when it cannot be opened.
  bool Open(const std::string& path, std::string* error, char* buffer = nullptr, std::size_t size = 0);
  void Close();
  bool is_open() const { return file_ != nullptr; }

  // The run, and the first window, begin at now_ns.
  void Start(std::int64_t now_ns) { t0_ns_ = last_ns_ = now_ns; }

  // Writes summary index() at now_ns (the file comment), reads the process's
  // memory (memory() after), starts the next window. tail: further members
  // of the object, preformatted ("\"k\": v, ..."), or null. False when the
  // counters exceed kMaxCounters or the line kLineBytes (nothing written).
  bool Write(bool final_window, std::int64_t now_ns, std::span<const SoakCount> counts,
             std::span<const SoakDistribution> dists, std::span<const SoakNumber> head = {},
             std::span<const SoakNumber> total_only = {}, const char* tail = nullptr);
  // One whole line, '\n' included, when the file is open.
  void Put(const char* line, std::size_t length);

  // Summaries written (the next one's index).
  std::uint64_t index() const { return index_; }
  // Seconds from the window's start (the previous Write, or Start) to now_ns.
  double window_s(std::int64_t now_ns) const { return static_cast<double>(now_ns - last_ns_) * 1e-9; }
  const ProcessMemory& memory() const { return memory_; }
  std::uint64_t lines_lost() const { return lines_lost_; }

 private:
  // Appends to line_ at used_; false once it would not fit.
  bool Append(const char* format, ...) __attribute__((format(printf, 2, 3)));
  bool AppendCounts(std::span<const SoakCount> counts, bool window);

  const char* process_;
  std::FILE* file_ = nullptr;
  std::int64_t t0_ns_ = 0, last_ns_ = 0;
  std::uint64_t index_ = 0, lines_lost_ = 0;
  ProcessMemory memory_{};
  std::uint64_t previous_[kMaxCounters] = {};
  char line_[kLineBytes];
  std::size_t used_ = 0;
};

}  // namespace xvert::rt
