// candump's log file format (`candump -l`, read by canplayer, log2asc and
// log2long), for recording and replaying the CAN transport of the FC link.
// One frame per line:
//
//   (1699999999.123456) can0 123#DEADBEEF        classic, 11-bit id (3 hex digits)
//   (1699999999.123456) can0 12345678#0102       classic, 29-bit id (8 hex digits)
//   (1699999999.123456) can0 123##1DEADBEEF      CAN FD: "##", one hex flags nibble
//                                                (bit 0 BRS, bit 1 ESI), then the data
//
// The timestamp is CLOCK_REALTIME seconds with exactly 6 decimals. Data are
// uppercase hex byte pairs (the reader also takes lowercase and the '.'
// separators of cansend's syntax). can-utils' sprint_canframe / candump.c
// are the reference; PROTOCOL.md, "Logging and replay", has the details. Remote
// (RTR) and error frames are not part of the FC link: the reader rejects
// them with an error rather than inventing data.
//
// Not real-time: the writer formats into a stack buffer and calls fwrite;
// use it from a logging thread.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

#include "xvert/link/can_mapping.hpp"

namespace xvert::link {

// The flags nibble written for CAN FD frames: BRS (bit rate switch), which
// the FC link's FD variant uses.
inline constexpr std::uint8_t kCandumpFdFlagsBrs = 0x1u;

// Formats one log line (with its '\n') into buf; returns its length, or 0 if
// the frame is invalid (id out of range, len not a valid length for the
// variant, negative time, iface empty or containing whitespace) or the
// buffer too small. fd_flags is the nibble written for FD frames.
std::size_t FormatCandumpLine(const CanFrame& f, std::int64_t realtime_ns, std::string_view iface, char* buf,
                              std::size_t cap, std::uint8_t fd_flags = kCandumpFdFlagsBrs);

// Longest line FormatCandumpLine writes for an interface name of n chars.
constexpr std::size_t CandumpLineMax(std::size_t iface_len) { return 40 + iface_len + 3 + 128 + 2; }

class CandumpLogWriter {
 public:
  // file stays owned by the caller (not closed here). iface: at most 16
  // characters (IFNAMSIZ), no whitespace; otherwise every Write fails.
  CandumpLogWriter(std::FILE* file, std::string iface);

  // Writes one line; false if the frame is invalid (see FormatCandumpLine)
  // or the write failed. Frames are written in call order, not sorted.
  bool Write(const CanFrame& f, std::int64_t realtime_ns);
  std::uint64_t lines_written() const { return lines_written_; }

 private:
  std::FILE* file_;
  std::string iface_;
  std::uint64_t lines_written_ = 0;
};

// Parses one line (a trailing '\n' or "\r\n" is allowed, as is candump -x's
// trailing " R" / " T" direction marker). On failure returns false and sets
// *error to one line naming what is wrong; the outputs are then unspecified.
// realtime_ns is the stamp in ns (microsecond resolution). fd_flags, if not
// null, receives the FD flags nibble (0 for classic frames).
bool ParseCandumpLine(std::string_view line, CanFrame* frame, std::int64_t* realtime_ns, std::string* iface,
                      std::string* error, std::uint8_t* fd_flags = nullptr);

}  // namespace xvert::link
