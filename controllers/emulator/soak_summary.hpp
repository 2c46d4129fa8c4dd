// Soak summaries (--summary-every-s): a text line on stderr and, with
// --summary-jsonl, a JSON line per window, with the window's and the run's
// counts and processing times and the RSS. A window's counts are the
// differences of the run's counters since the previous Write; the
// processing-time window is the FC's own (EmulatedFc::ResetWindow after
// each Write). Formats into stack buffers: Write() does not allocate (the
// JSON lines' stdio buffer is given by Open).
#pragma once

#include <cstdint>
#include <cstdio>

#include "emulated_fc.hpp"

namespace xvert::emulator {

class SoakSummary {
 public:
  SoakSummary() = default;
  SoakSummary(const SoakSummary&) = delete;
  SoakSummary& operator=(const SoakSummary&) = delete;
  ~SoakSummary() { Close(); }

  // The JSON lines go to path through buffer (fully buffered, flushed each
  // line); false when it cannot be opened.
  bool Open(const char* path, char* buffer, std::size_t size);
  void Close();
  // The run starts at t0_ns: the first window too.
  void Start(std::int64_t t0_ns) { t0_ns_ = last_ns_ = t0_ns; }
  // The window since the previous Write (or Start) ends now.
  void Write(const EmulatedFc& fc, bool final_window);

 private:
  // The JSON line's "window" and "total" objects, after its head.
  void WriteJsonCounts(const EmulatedFc::Stats& s, const rt::LatencySummary& w, const rt::LatencySummary& a);

  std::FILE* jsonl_ = nullptr;
  std::uint64_t index_ = 0;
  std::int64_t t0_ns_ = 0, last_ns_ = 0;
  std::uint64_t datagrams_ = 0, valid_ = 0, replies_ = 0, dropped_ = 0, send_failed_ = 0, boots_ = 0;
};

}  // namespace xvert::emulator
