// Soak summaries (--summary-every-s): a text line on stderr and, with
// --summary-jsonl, a JSON line per window, with the window's and the run's
// counts and processing times and the RSS, in the rig's one soak-summary
// form (rt::SoakLines, xvert/rt/soak_lines.hpp: every line flushed, a lost
// one counted and said once). A window's counts are the differences of the
// run's counters since the previous Write; the processing-time window is the
// FC's own (EmulatedFc::ResetWindow after each Write). Write() does not
// allocate (the JSON lines' stdio buffer is given by Open).
#pragma once

#include <cstdint>
#include <string>

#include "emulated_fc.hpp"
#include "xvert/rt/soak_lines.hpp"

namespace xvert::emulator {

class SoakSummary {
 public:
  SoakSummary() = default;
  SoakSummary(const SoakSummary&) = delete;
  SoakSummary& operator=(const SoakSummary&) = delete;

  // The JSON lines go to path through buffer (fully buffered, flushed each
  // line); false when it cannot be opened.
  bool Open(const std::string& path, char* buffer, std::size_t size);
  void Close() { lines_.Close(); }
  // The run starts at t0_ns: the first window too.
  void Start(std::int64_t t0_ns) { lines_.Start(t0_ns); }
  // The window since the previous Write (or Start) ends now.
  void Write(const EmulatedFc& fc, bool final_window);
  std::uint64_t lines_lost() const { return lines_.lines_lost(); }

 private:
  rt::SoakLines lines_{"fc_emulator"};
  std::uint64_t datagrams_ = 0, replies_ = 0, dropped_ = 0, send_failed_ = 0;  // at the previous Write
};

}  // namespace xvert::emulator
