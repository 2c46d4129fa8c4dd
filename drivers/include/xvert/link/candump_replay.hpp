// CandumpReplay: the frames of a candump log (`candump -l`, or the HIL
// server's --candump-log) in file order, with their timestamps, as a frame
// source for the same reassembly as the live CAN link (can_link.hpp).
//
// Blank lines and lines starting with '#' are skipped (comments in logs
// written by hand; candump itself writes neither). A malformed line is
// skipped and counted, and the first kMaxErrors are described in errors() as
// "NAME:LINE: reason"; reading goes on.
// Lines of other interfaces are skipped and counted when an interface is
// chosen.
//
// Not real-time: for offline replay and tests.
#pragma once

#include <cstdint>
#include <istream>
#include <string>
#include <vector>

#include "xvert/link/can_mapping.hpp"

namespace xvert::link {

class CandumpReplay {
 public:
  static constexpr std::size_t kMaxErrors = 20;

  struct Entry {
    CanFrame frame;
    std::int64_t realtime_ns = 0;  // the log's stamp (CLOCK_REALTIME of the recorder, us resolution)
    std::string iface;
    std::uint64_t line = 0;        // 1-based line number
  };

  // in stays owned by the caller. name is used in error lines. iface: only
  // this interface's lines ("" = every interface).
  CandumpReplay(std::istream& in, std::string name, std::string iface = "");

  // The next frame; false at the end of the input.
  bool Next(Entry* e);

  std::uint64_t lines() const { return lines_; }
  std::uint64_t frames() const { return frames_; }
  std::uint64_t bad_lines() const { return bad_lines_; }
  std::uint64_t other_iface() const { return other_iface_; }
  // Timestamps that go back in time (a log merged from several sources, or
  // a stepped clock): counted; the frames are still replayed in file order.
  std::uint64_t time_steps_back() const { return time_back_; }
  const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::istream& in_;
  std::string name_, iface_;
  std::string line_buf_;
  std::uint64_t lines_ = 0, frames_ = 0, bad_lines_ = 0, other_iface_ = 0, time_back_ = 0;
  std::int64_t last_ns_ = 0;
  std::vector<std::string> errors_;
};

}  // namespace xvert::link
